"""``python -m hammer_gym.train``: learn a joint-7 pulse with PPO on ``FR3Hammer-v0`` and export it.

Stable-Baselines3's PPO trains on the native batch (:class:`hammer_gym.sb3.HammerVecEnv`, Rust,
GIL released). Every ``--eval-every`` steps the deterministic policy runs one evaluation episode
(seed ``--eval-seed``) on a single ``FR3Hammer-v0``; the best so far is kept on disk, each file
written atomically:

- ``OUT/model.zip``: the latest checkpoint (``--resume`` continues from it);
- ``OUT/best_model.zip``: the policy of the best evaluation (highest episode return);
- ``OUT/learned.toml``: that evaluation's extra torques as controller preset ``learned`` (the
  environment's preset plus a table pulse, :meth:`FR3HammerEnv.export_pulse`), for
  ``hammer compare OUT/learned.toml --presets B,P1``;
- ``OUT/report.json``: the options, the preset alone (zero extra torque) and the best
  evaluation (return, peak torques, force, impulse), the evaluation history and, at the end,
  ``comparison``: the learned pulse open loop on the experiment's trials beside the preset and P1
  (:func:`hammer_gym.experiment`; traces and figure in ``OUT/compare``), whose table is printed.

Interrupted (Ctrl-C), it saves the checkpoint and keeps the best so far. The same seed gives the
same run (one torch thread, CPU); a resumed run continues from the checkpoint but not bit for
bit (SB3 does not save the random state of its rollout).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hammer_gym._core import HammerError, experiment
from hammer_gym.envs import FR3HammerEnv

__all__ = ["evaluate", "main"]


def _write_json(path: Path, value: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(value, indent=2) + "\n")
    os.replace(tmp, path)


def _save_model(model: Any, path: Path) -> None:
    tmp = path.with_name(path.stem + ".tmp.zip")
    model.save(tmp)
    os.replace(tmp, path)


def evaluate(env: FR3HammerEnv, policy: Any | None, seed: int) -> tuple[float, dict[str, Any]]:
    """Runs one episode of ``env`` (seed ``seed``) with ``policy.predict(obs,
    deterministic=True)``, or with zero extra torque if ``policy`` is None; returns the episode
    return and the final info (peaks, force, impulse)."""
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        if policy is None:
            action = np.zeros(1, dtype=np.float32)
        else:
            action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            return total, info


def _figures(ret: float, info: dict[str, Any]) -> dict[str, Any]:
    return {
        "return": ret,
        "peak_tau_Nm": [float(v) for v in info["peak_tau_Nm"]],
        "peak_force_N": float(info["peak_force_N"]),
        "impulse_Ns": float(info["impulse_Ns"]),
    }


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m hammer_gym.train",
        description="PPO on hammer_gym/FR3Hammer-v0; exports the learned joint-7 pulse as a "
        "controller preset for `hammer compare`.",
    )
    p.add_argument("--steps", type=int, default=100_000, help="environment steps in all")
    p.add_argument("--out", type=Path, default=Path("out/train"), help="output directory")
    p.add_argument("--seed", type=int, default=0, help="seed of PPO and the environments")
    p.add_argument("--num-envs", type=int, default=8, help="sub-environments of the batch")
    p.add_argument("--n-steps", type=int, default=256, help="PPO rollout steps per env")
    p.add_argument("--eval-every", type=int, default=8192, help="steps between evaluations")
    p.add_argument("--eval-seed", type=int, default=0, help="seed of the evaluation episode")
    p.add_argument("--preset", default="B", help="controller preset the pulse is added to")
    p.add_argument("--experiment", default="exp2", help="the setting (exp1, exp2, exp3, a .toml)")
    p.add_argument("--target-force", type=float, default=1200.0, help="target peak force, N")
    p.add_argument(
        "--target-weight",
        type=float,
        default=1.0,
        help="weight of the force term of the reward (the env's target_weight)",
    )
    p.add_argument("--config-dir", type=Path, default=None, help="configs overriding defaults")
    p.add_argument("--randomize", action="store_true", help="randomize the load cell")
    p.add_argument(
        "--log-std-init", type=float, default=0.0, help="initial log std of the Gaussian policy"
    )
    p.add_argument("--resume", action="store_true", help="continue from OUT/model.zip")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.logger import configure

        from hammer_gym.sb3 import HammerVecEnv
    except ImportError as e:
        print(f"hammer_gym.train needs stable-baselines3 (pip install stable-baselines3): {e}")
        return 2
    for name in ("steps", "num_envs", "n_steps", "eval_every"):
        value = getattr(args, name)
        if value <= 0:
            print(f"--{name.replace('_', '-')}: expected a positive integer, found {value}")
            return 2
    out: Path = args.out
    report_path, model_path = out / "report.json", out / "model.zip"
    if args.resume and not model_path.exists():
        print(f"--resume: expected a checkpoint at {model_path}, found none")
        return 2
    torch.set_num_threads(1)
    options: dict[str, Any] = {
        "preset": args.preset,
        "experiment": args.experiment,
        "target_force_N": args.target_force,
        "target_weight": args.target_weight,
        "randomize": args.randomize,
        "config_dir": None if args.config_dir is None else os.fspath(args.config_dir),
    }
    try:
        venv = HammerVecEnv(args.num_envs, **options)
        eval_env = FR3HammerEnv(**options)
    except (ValueError, FileNotFoundError, HammerError) as e:
        # A bad option or config: the environment's own message names it; nothing is written.
        print(f"hammer_gym.train: {e}")
        return 2
    out.mkdir(parents=True, exist_ok=True)
    venv.seed(args.seed)
    baseline = _figures(*evaluate(eval_env, None, args.eval_seed))

    report: dict[str, Any] = {
        "env": "hammer_gym/FR3Hammer-v0",
        "options": options,
        "seed": args.seed,
        "eval_seed": args.eval_seed,
        "baseline": baseline,
        "best": None,
        "history": [],
        "timesteps": 0,
        "wall_s": 0.0,
    }
    if args.resume:
        model = PPO.load(model_path, env=venv, device="cpu")
        if report_path.exists():
            report = json.loads(report_path.read_text())
            # Only evaluations up to the checkpoint (a report is never ahead of it; see
            # checkpoint() for one behind it).
            report["history"] = [
                h for h in report["history"] if h["timesteps"] <= model.num_timesteps
            ]
    else:
        model = PPO(
            "MlpPolicy",
            venv,
            n_steps=args.n_steps,
            batch_size=min(256, args.n_steps * args.num_envs),
            seed=args.seed,
            device="cpu",
            policy_kwargs={"log_std_init": args.log_std_init},
        )
    model.set_logger(configure(str(out / "logs"), ["csv"]))
    start = time.perf_counter()
    wall0 = float(report["wall_s"])

    def checkpoint(timesteps: int) -> None:
        ret, info = evaluate(eval_env, model, args.eval_seed)
        figures = _figures(ret, info) | {"timesteps": timesteps}
        # The checkpoint first, the report last: a run killed in between leaves a report
        # behind the checkpoint, and --resume redoes this evaluation (deterministic) before
        # training on, so the best files and the report always agree.
        _save_model(model, model_path)
        report["history"].append(figures)
        best = report["best"]
        if best is None or ret > best["return"]:
            report["best"] = figures
            _save_model(model, out / "best_model.zip")
            eval_env.export_pulse(out / "learned.toml")
        report["timesteps"] = timesteps
        report["wall_s"] = wall0 + time.perf_counter() - start
        _write_json(report_path, report)
        b = report["best"]
        print(
            f"[{timesteps:>8}/{args.steps}] return {ret:+.4f}, joint 7 "
            f"{figures['peak_tau_Nm'][6]:.2f} N m, force {figures['peak_force_N']:.1f} N | best "
            f"{b['return']:+.4f} at {b['timesteps']} | preset alone {baseline['return']:+.4f}, "
            f"{baseline['peak_tau_Nm'][6]:.2f} N m, {baseline['peak_force_N']:.1f} N",
            file=sys.stderr,
            flush=True,
        )

    class Evaluations(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next = (model.num_timesteps // args.eval_every + 1) * args.eval_every

        def _on_rollout_start(self) -> None:
            # After each PPO update: the policy evaluated is the one just trained.
            if self.num_timesteps >= self.next:
                checkpoint(self.num_timesteps)
                self.next = (self.num_timesteps // args.eval_every + 1) * args.eval_every

        def _on_step(self) -> bool:
            return True

    if args.resume and report["timesteps"] != model.num_timesteps:
        checkpoint(model.num_timesteps)
    remaining = args.steps - model.num_timesteps
    try:
        if remaining > 0:
            model.learn(remaining, callback=Evaluations(), reset_num_timesteps=False)
    except KeyboardInterrupt:
        checkpoint(model.num_timesteps)
        print(f"interrupted: checkpoint and best so far in {out}", file=sys.stderr)
        return 130
    checkpoint(model.num_timesteps)
    # The best policy's pulse, open loop, on the experiment's trials beside the preset and P1.
    presets = list(dict.fromkeys([args.preset, "P1"]))
    comparison = experiment(
        args.experiment,
        presets=presets,
        controllers=[out / "learned.toml"],
        config_dir=args.config_dir,
        out=out / "compare",
    )
    report["comparison"] = {k: v for k, v in comparison.items() if k != "table"}
    _write_json(report_path, report)
    print(comparison["table"], end="")
    b = report["best"]
    print(
        f"best: return {b['return']:+.4f} at {b['timesteps']} steps, joint 7 "
        f"{b['peak_tau_Nm'][6]:.2f} N m (preset {args.preset} alone "
        f"{baseline['peak_tau_Nm'][6]:.2f}), force {b['peak_force_N']:.1f} N; wrote "
        f"{out / 'learned.toml'}, {report_path} and {out / 'compare'} "
        f"({args.experiment}'s trials, above)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
