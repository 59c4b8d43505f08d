"""Short training with Stable-Baselines3 PPO on each environment: it changes the policy, the same
seed trains the same policy, and the trained policy evaluates to finite returns on seeded
held-out episodes.

Not a learning-quality test (the benchmarks carry those figures): a few thousand steps check that
the spaces, dtypes, autoreset and infos are what SB3 expects, on the single environments (through
DummyVecEnv) and on the native batch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest

import hammer_gym  # noqa: F401 (registers the environments)


@pytest.fixture(autouse=True)
def _one_torch_thread() -> None:
    import torch

    torch.set_num_threads(1)


def _ppo(env: Any, steps: int, n_steps: int, log_dir: Path) -> Any:
    """A PPO model trained for ``steps`` (seed 0), after checking that learning changed it."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure

    model = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=64, n_epochs=1, seed=0, device="cpu")
    # SB3's default logger makes a directory in the system temp folder per run; keep it in pytest's.
    model.set_logger(configure(str(log_dir), []))
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=steps)
    assert model.num_timesteps >= steps
    after = list(model.policy.parameters())
    assert any(not bool((a == b).all()) for a, b in zip(after, before, strict=True)), (
        "training left the policy"
    )
    return model


def _evaluate(model: Any, env_id: str, seeds: range) -> list[float]:
    """The deterministic policy's return on fresh episodes with the given seeds."""
    env = gymnasium.make(env_id)
    returns = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    env.close()
    return returns


def test_ppo_on_fr3_hammer_is_seeded_and_evaluates(tmp_path: Path) -> None:
    env_id = "hammer_gym/FR3Hammer-v1"
    model = _ppo(gymnasium.make(env_id), 2048, 512, tmp_path / "a")
    again = _ppo(gymnasium.make(env_id), 2048, 512, tmp_path / "b")
    for p, q in zip(model.policy.parameters(), again.policy.parameters(), strict=True):
        assert bool((p == q).all()), "the same seed trains the same policy"
    returns = _evaluate(model, env_id, range(100, 103))
    assert all(np.isfinite(r) and r <= 0.0 for r in returns), returns
    assert returns == _evaluate(again, env_id, range(100, 103))


def test_ppo_on_the_native_batch(tmp_path: Path) -> None:
    from hammer_gym.sb3 import HammerVecEnv

    model = _ppo(HammerVecEnv(4), 4096, 256, tmp_path)
    returns = _evaluate(model, "hammer_gym/FR3Hammer-v0", range(100, 102))
    assert all(np.isfinite(r) for r in returns), returns


def test_ppo_on_fr3_hammer_pulse(tmp_path: Path) -> None:
    # One step is a whole strike (~40 ms): 1,024 steps keep the test under a minute.
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env("hammer_gym/FR3HammerPulse-v0", n_envs=2, seed=0)
    model = _ppo(env, 1024, 256, tmp_path)
    obs = env.reset()
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
    returns = _evaluate(model, "hammer_gym/FR3HammerPulse-v0", range(100, 102))
    assert all(np.isfinite(r) for r in returns), returns
