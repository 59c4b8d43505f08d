"""Environment steps per second from Python: hammer_gym's environments beside MuJoCo's Pusher-v5.

Run by ``scripts/bench.sh`` in ``.venv-bench`` (hammer_gym's wheel, gymnasium, mujoco), so that
all figures come from one run on one machine. Every environment is made with ``gymnasium.make``
(or ``make_vec``) and stepped with random actions from its action space (sampled up front, seed
0), resets included: steps/s = environment steps (summed over the sub-environments) per
wall-clock second. Prints a markdown table.

    python scripts/bench_env.py [--seconds 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import hammer_gym

gym.register_envs(hammer_gym)


def _single(env_id: str, seconds: float, **kwargs: Any) -> tuple[float, float]:
    """(steps/s, resets per 1000 steps) of one environment, resets included."""
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(4096)]
    env.reset(seed=0)
    steps = resets = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(64):
            _, _, terminated, truncated, _ = env.step(actions[steps % len(actions)])
            steps += 1
            if terminated or truncated:
                env.reset()
                resets += 1
    wall = time.perf_counter() - start
    env.close()
    return steps / wall, 1000.0 * resets / steps


def _vector(env_id: str, n: int, seconds: float, **kwargs: Any) -> float:
    """Steps/s (summed over the sub-environments) of ``make_vec(env_id, n)``."""
    env = gym.make_vec(env_id, num_envs=n, **kwargs)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(512)]
    env.reset(seed=0)
    calls = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(16):
            env.step(actions[calls % len(actions)])
            calls += 1
    wall = time.perf_counter() - start
    env.close()
    return n * calls / wall


def _reset_and_window(seconds: float) -> tuple[float, float, float, float]:
    """FR3Hammer-v0's reset time (ms), its steps/s within the window (resets excluded), steps
    and finely stepped ticks per episode."""
    env = gym.make("hammer_gym/FR3Hammer-v0").unwrapped
    zero = np.zeros(1, dtype=np.float32)
    reset_s = step_s = 0.0
    steps = 0
    episodes = 0
    fine_ticks = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        t0 = time.perf_counter()
        env.reset(seed=episodes)
        t1 = time.perf_counter()
        done = False
        while not done:
            _, _, done, _, info = env.step(zero)
            steps += 1
        fine_ticks += info["physics_steps"]["fine_ticks"]
        t2 = time.perf_counter()
        reset_s += t1 - t0
        step_s += t2 - t1
        episodes += 1
    return 1e3 * reset_s / episodes, steps / step_s, steps / episodes, fine_ticks / episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="wall time per figure (s)")
    args = parser.parse_args()
    t = args.seconds
    rows: list[tuple[str, str, Callable[[], str]]] = []

    def single(env_id: str, label: str, **kw: Any) -> None:
        def run() -> str:
            sps, resets = _single(env_id, t, **kw)
            return f"{sps:,.0f} | {resets:.1f}"

        rows.append((label, "1 (gymnasium.make)", run))

    def vector(env_id: str, label: str, n: int, **kw: Any) -> None:
        rows.append((label, f"{n} (make_vec, {kw.get('vectorization_mode', 'native')})",
                     lambda: f"{_vector(env_id, n, t, **kw):,.0f} | -"))  # fmt: skip

    for v in ("v3", "v0"):  # v3: the fitted (gripped) default; v0: the rigid hammer
        single(f"hammer_gym/FR3Hammer-{v}", f"FR3Hammer-{v}")
        for n in (1, 2, 8):
            vector(f"hammer_gym/FR3Hammer-{v}", f"FR3Hammer-{v}", n)
        single(f"hammer_gym/FR3HammerPulse-{v}", f"FR3HammerPulse-{v} (a step = a strike)")
        for n in (2, 8):
            vector(f"hammer_gym/FR3HammerPulse-{v}", f"FR3HammerPulse-{v} (a step = a strike)", n)
    single("Pusher-v5", "MuJoCo Pusher-v5")
    for n in (1, 2, 8):
        vector("Pusher-v5", "MuJoCo Pusher-v5", n, vectorization_mode="sync")

    print(
        f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, gymnasium {gym.__version__}, "
        f"{args.seconds:g} s per figure"
    )
    print()
    print("| environment | envs | steps/s | resets per 1000 steps |")
    print("|---|---|---|---|")
    for label, envs, run in rows:
        print(f"| {label} | {envs} | {run()} |", flush=True)
    reset_ms, window, length, fine = _reset_and_window(t)
    print()
    print(
        f"FR3Hammer-v0 alone (zero actions): reset {reset_ms:.2f} ms (a clone of the cached "
        f"window start), {window:,.0f} steps/s within the window (resets excluded), "
        f"{length:.0f} steps and {fine:.0f} finely stepped ticks per episode"
    )


if __name__ == "__main__":
    main()
