"""``python -m hammer_gym.train``: learn a strike with PPO or SAC and export it as a preset.

Four environments (``--env``), each with its own defaults:

- ``pulse`` (default): ``FR3HammerPulseHeld-v2``, one strike per step at a held force: the pulse
  and the lift-up as a residual on P1, the strike planned at the target's speed (``--speed-action``:
  the speed as a sixth action), the force held in a +-1 % band (``--constraint``: ``band``,
  ``lagrangian`` or ``soft``). Target: P1's own force unless ``--target-force``. The native
  batch (:class:`hammer_gym.sb3.PulseHeldVecEnv`).
- ``adapt``: ``FR3HammerPulseAdapt-v2``, one strike on a drawn target (stiffness x10, height,
  tilt, target force) after a probe strike: the policy adapts the pulse and lift-up to what
  the probe shows, the robot's force loop sets the speed that delivers the target
  (:class:`hammer_gym.sb3.PulseAdaptVecEnv`). No single preset can stand for it: ``python -m
  hammer_gym.adapt --learned OUT/best_model.zip`` compares it with B, P1, the best fixed pulse
  and per-draw tuned pulses on seeded draws.
- ``tick``: ``FR3Hammer-v3``, an extra joint-7 torque every 1 kHz tick on top of preset B
  (:class:`hammer_gym.sb3.HammerVecEnv`), the learned torques exported as a table pulse.
- ``closedloop``: ``FR3HammerClosedLoop-v0``, extra torques on joints 2, 4 (from the contact
  on, on top of Eq. 25) and 7 every tick, the reaction peaks of joints 4 and 7 in the reward,
  at B's own force (:class:`hammer_gym.sb3.ClosedLoopVecEnv`). A closed loop is no preset:
  no ``learned.toml``; the report's ``comparison`` is B (zero actions) against the best policy
  on the held-out strikes (joints 4 and 7 over the reaction window and over M2 and M3, force),
  printed as a table. Its defaults (400k steps, learning rate 1e-4, log std -2.5) are the
  quieter learner that held the force best among those tried (``docs/python.md``).

``--algo ppo`` or ``sac`` (Stable-Baselines3, one torch thread, CPU). Every ``--eval-every``
steps the deterministic policy is evaluated on ``--eval-episodes`` held-out strikes (seeds
``--eval-seed + k``, with the experiment's sensor noise: they differ as Experiment 2's trials
do); the score is the mean return, for the pulse env under the band reward with weight 10
whatever ``--constraint`` trains with (one yardstick for every formulation). Files, each
written atomically:

- ``OUT/model.zip``: the latest checkpoint, with its resume state inside (``--resume``
  continues from it; SAC's replay buffer beside it, ``OUT/replay.pkl``);
- ``OUT/best_model.zip``: the policy of the best evaluation;
- ``OUT/learned.toml``: that policy's controller as preset ``learned`` (for ``hammer compare``
  and ``python -m hammer_gym.compare``);
- ``OUT/report.json``: options, the preset alone, the best evaluation, the history (also the
  multiplier of ``lagrangian``) and, at the end, ``comparison``: the learned preset on the
  experiment's seeded trials beside B and P1 (:func:`hammer_gym.experiment`, traces in
  ``OUT/compare``), whose table is printed;
- ``OUT/logs``: SB3's CSV log (``progress.csv``) and, if tensorboard is installed, its events.

SB3's progress bar shows with ``--progress-bar`` (needs ``tqdm`` and ``rich``). The same seed
gives the same run, bit for bit, and so does a run stopped anywhere and resumed:

- checkpoints are taken at rollout boundaries only (PPO: after an update; SAC: after a step's
  update), at every evaluation and when interrupted, where the whole state can be saved:
  ``model.zip`` holds SB3's model and, as its entry ``hammer_resume.json``, what SB3 does not
  save (torch's, numpy's and Python's random states, the action space's, the last observations,
  the logger's pending values, the native batch's seed streams and episodes in progress, the
  report, the next evaluation's step; :mod:`hammer_gym._resume`), one file replaced atomically;
- interrupted (Ctrl-C, SIGINT) during training, it finishes the rollout, checkpoints there and
  exits with 130 (a second Ctrl-C stops at once, the last checkpoint kept); killed (SIGKILL), the
  last checkpoint is on disk;
- ``--resume`` restores all of it (the tick batch replays each episode in progress from its seed
  and actions, the one-strike batches restart theirs from their seeds; the restored observations
  must equal the checkpoint's bit for bit) and trains on: the run ends with the uninterrupted
  run's report (but ``wall_s``), models, ``learned.toml``, comparison and log table (but its
  wall-clock columns). A checkpoint without its state, torn, or of another run (every setting
  but ``--steps`` must be the same) is refused, naming the file and what differs. ``--steps``
  may be raised to train on: the run then equals the uninterrupted one of the new count if the
  first ended on a scheduled evaluation (a multiple of ``--eval-every``); otherwise its history
  keeps the first run's closing evaluation.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hammer_gym import _resume
from hammer_gym._core import HammerError, experiment
from hammer_gym._output import OutputLock, write_json, write_text, write_with

__all__ = [
    "DEFAULTS",
    "closed_loop_comparison",
    "closed_loop_table",
    "evaluate",
    "evaluate_pulse",
    "main",
]

# Defaults per environment (a flag left unset takes its environment's).
DEFAULTS: dict[str, dict[str, Any]] = {
    "pulse": {
        "steps": 49152,
        "num_envs": 8,
        "n_steps": 32,
        "batch_size": 64,
        "eval_every": 512,
        "eval_episodes": 5,
        "preset": "P1",
        "target_weight": 10.0,
        "log_std_init": -1.0,
        "learning_starts": 256,
    },
    "adapt": {
        "steps": 40960,
        "num_envs": 8,
        "n_steps": 64,
        "batch_size": 128,
        "eval_every": 4096,
        "eval_episodes": 16,
        "preset": "P1",
        "target_weight": 10.0,
        "log_std_init": -1.0,
        "learning_starts": 256,
    },
    "tick": {
        "steps": 100_000,
        "num_envs": 8,
        "n_steps": 256,
        "batch_size": 256,
        "eval_every": 8192,
        "eval_episodes": 3,
        "preset": "B",
        "target_weight": 1.0,
        "log_std_init": 0.0,
        "learning_starts": 1000,
    },
    "closedloop": {
        "steps": 400_000,
        "num_envs": 8,
        "n_steps": 256,
        "batch_size": 256,
        "eval_every": 16384,
        "eval_episodes": 5,
        "preset": "B",
        "target_weight": 10.0,
        "log_std_init": -2.5,
        "learning_rate": 1e-4,
        "learning_starts": 1000,
    },
}
EVAL_WEIGHT = 10.0  # the band reward's weight of every pulse evaluation


def _save_model(model: Any, path: Path) -> None:
    write_with(path, model.save)


def evaluate(env: Any, policy: Any | None, seed: int) -> tuple[float, dict[str, Any]]:
    """One episode of the tick env ``env`` (seed ``seed``) with ``policy.predict(obs,
    deterministic=True)``, or with zero extra torque if ``policy`` is None; returns the episode
    return and the final info (peaks, force, impulse)."""
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        if policy is None:
            action = np.zeros(env.action_space.shape, dtype=np.float32)
        else:
            action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            return total, info


def evaluate_pulse(env: Any, policy: Any | None, seed: int) -> tuple[float, dict[str, Any]]:
    """One strike of the pulse env ``env`` (seed ``seed``) with the deterministic policy, or the
    base preset (action 0) if ``policy`` is None; returns (reward, info) with ``info["action"]``."""
    obs, _ = env.reset(seed=seed)
    if policy is None:
        action = np.zeros(env.action_space.shape, dtype=np.float32)
    else:
        action, _ = policy.predict(obs, deterministic=True)
    _, reward, _, _, info = env.step(action)
    info["action"] = [float(a) for a in np.asarray(action).ravel()]
    return float(reward), info


def _figures(runs: list[tuple[float, dict[str, Any]]]) -> dict[str, Any]:
    """The mean figures of the evaluation strikes (and each strike's)."""
    rets = [r for r, _ in runs]
    tau = np.array([i["peak_tau_Nm"] for _, i in runs], dtype=np.float64)
    force = np.array([float(i["peak_force_N"]) for _, i in runs])
    out: dict[str, Any] = {
        "return": float(np.mean(rets)),
        "returns": rets,
        "peak_tau_Nm": tau.mean(axis=0).tolist(),
        "peak_force_N": float(force.mean()),
        "impulse_Ns": float(np.mean([float(i["impulse_Ns"]) for _, i in runs])),
    }
    if "peak_tau_reaction_Nm" in runs[0][1]:
        reaction = np.array([i["peak_tau_reaction_Nm"] for _, i in runs], dtype=np.float64)
        out["peak_tau_reaction_Nm"] = reaction.mean(axis=0).tolist()
        out["peak_force_N_each"] = force.tolist()
    first = runs[0][1]
    if "action" in first:
        out["action"] = first["action"]
        out["speed_m_s"] = float(first["speed_m_s"])
        out["force_error"] = [float(i["force_error"]) for _, i in runs]
    return out


def closed_loop_comparison(baseline: dict[str, Any], best: dict[str, Any]) -> dict[str, Any]:
    """B (zero actions) against the best closed-loop policy on the held-out strikes: the mean
    peaks of joints 4 and 7 over the reaction window and over M2 and M3 (N m), the mean force
    (N), each relative to B's, and whether the force is within 2 % of B's."""

    def row(f: dict[str, Any]) -> dict[str, Any]:
        return {
            "tau4_reaction_Nm": f["peak_tau_reaction_Nm"][3],
            "tau7_reaction_Nm": f["peak_tau_reaction_Nm"][6],
            "tau4_m2m3_Nm": f["peak_tau_Nm"][3],
            "tau7_m2m3_Nm": f["peak_tau_Nm"][6],
            "peak_force_N": f["peak_force_N"],
            "return": f["return"],
        }

    rows = {"B": row(baseline), "learned": row(best)}
    for k in ("tau4_reaction_Nm", "tau7_reaction_Nm", "tau4_m2m3_Nm", "tau7_m2m3_Nm"):
        rows["learned"][f"{k}_vs_B"] = rows["learned"][k] / rows["B"][k] - 1.0
    force_vs_b = rows["learned"]["peak_force_N"] / rows["B"]["peak_force_N"] - 1.0
    rows["learned"]["peak_force_N_vs_B"] = force_vs_b
    rows["learned"]["force_within_2pct"] = abs(force_vs_b) <= 0.02
    rows["learned"]["timesteps"] = best["timesteps"]
    return rows


def closed_loop_table(c: dict[str, Any]) -> str:
    """The comparison of :func:`closed_loop_comparison` as a text table."""
    keys = ("tau4_reaction_Nm", "tau7_reaction_Nm", "tau4_m2m3_Nm", "tau7_m2m3_Nm")
    head = "ctrl     | tau4 react | tau7 react | tau4 M2+M3 | tau7 M2+M3 | force N\n"
    lines = [head]
    for name in ("B", "learned"):
        r = c[name]
        cells = []
        for k in keys:
            rel = f" ({100 * r[k + '_vs_B']:+.1f} %)" if name != "B" else ""
            cells.append(f"{r[k]:.2f}{rel}")
        force = f"{r['peak_force_N']:.1f}"
        if name != "B":
            force += f" ({100 * r['peak_force_N_vs_B']:+.2f} %)"
        lines.append(f"{name:<8} | " + " | ".join(cells) + f" | {force}\n")
    return "".join(lines)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m hammer_gym.train",
        description="PPO or SAC on FR3HammerPulseHeld-v2 (--env pulse, default: the strike at a "
        "held force) or FR3Hammer-v3 (--env tick); exports the learned controller as a preset "
        "for `hammer compare`. Unset flags take their environment's defaults "
        f"(pulse: {DEFAULTS['pulse']}; tick: {DEFAULTS['tick']}).",
    )
    p.add_argument(
        "--env",
        choices=["pulse", "adapt", "tick", "closedloop"],
        default="pulse",
        help="the environment",
    )
    p.add_argument("--algo", choices=["ppo", "sac"], default="ppo", help="the learner")
    p.add_argument("--steps", type=int, default=None, help="environment steps in all")
    p.add_argument("--out", type=Path, default=Path("out/train"), help="output directory")
    p.add_argument("--seed", type=int, default=0, help="seed of the learner and the envs")
    p.add_argument("--num-envs", type=int, default=None, help="sub-environments of the batch")
    p.add_argument("--n-steps", type=int, default=None, help="PPO rollout steps per env")
    p.add_argument("--batch-size", type=int, default=None, help="minibatch size")
    p.add_argument("--learning-starts", type=int, default=None, help="SAC: random steps first")
    p.add_argument("--eval-every", type=int, default=None, help="steps between evaluations")
    p.add_argument("--eval-episodes", type=int, default=None, help="held-out strikes per eval")
    p.add_argument("--eval-seed", type=int, default=10_000, help="seed of the first held-out one")
    p.add_argument("--preset", default=None, help="the preset (pulse: centre; tick: base)")
    p.add_argument("--experiment", default="exp2", help="the setting (exp1, exp2, exp3, a .toml)")
    p.add_argument(
        "--target-force",
        type=float,
        default=None,
        help="target peak force, N (pulse: P1's own force in the setting; tick: 1200)",
    )
    p.add_argument("--target-weight", type=float, default=None, help="the force term's weight")
    p.add_argument(
        "--constraint",
        choices=["band", "lagrangian", "soft"],
        default="band",
        help="pulse: how the force is held (FR3HammerPulseHeld-v2's constraint)",
    )
    p.add_argument(
        "--band",
        type=float,
        default=0.01,
        help="pulse, closedloop: the force's free relative half-width (closedloop: 0 is the "
        "tick env's -w |F - F*| / F*)",
    )
    p.add_argument(
        "--lagrange-lr", type=float, default=200.0, help="lagrangian: dual ascent step per rollout"
    )
    p.add_argument(
        "--speed-action",
        action="store_true",
        help="pulse: the strike speed as a sixth action (default: fixed at the target's speed)",
    )
    p.add_argument(
        "--center",
        type=Path,
        default=None,
        help="adapt: centre the residual on this preset file's pulse (adapt's fixed.toml)",
    )
    p.add_argument("--config-dir", type=Path, default=None, help="configs overriding defaults")
    p.add_argument("--randomize", action="store_true", help="randomize the load cell")
    p.add_argument("--log-std-init", type=float, default=None, help="initial log std (PPO)")
    p.add_argument(
        "--learning-rate", type=float, default=None, help="the learner's (SB3's default)"
    )
    p.add_argument("--progress-bar", action="store_true", help="SB3's progress bar (tqdm, rich)")
    p.add_argument("--resume", action="store_true", help="continue from OUT/model.zip")
    return p


def _env_options(args: argparse.Namespace, d: dict[str, Any]) -> dict[str, Any]:
    config_dir = None if args.config_dir is None else os.fspath(args.config_dir)
    if args.env == "closedloop":
        closed: dict[str, Any] = {
            "preset": d["preset"],
            "experiment": args.experiment,
            "target_weight": d["target_weight"],
            "target_band": args.band,
            "randomize": args.randomize,
            "config_dir": config_dir,
        }
        if args.target_force is not None:
            closed["target_force_N"] = args.target_force
        return closed
    if args.env == "tick":
        return {
            "preset": d["preset"],
            "experiment": args.experiment,
            "target_force_N": 1200.0 if args.target_force is None else args.target_force,
            "target_weight": d["target_weight"],
            "randomize": args.randomize,
            "model": "fitted",
            "config_dir": config_dir,
        }
    if args.env == "adapt":
        return {
            "experiment": args.experiment,
            "target_weight": d["target_weight"],
            "band": args.band,
            "config_dir": config_dir,
            "center": None if args.center is None else _center(args.center),
        }
    options: dict[str, Any] = {
        "preset": d["preset"],
        "experiment": args.experiment,
        "target_weight": d["target_weight"],
        "constraint": args.constraint,
        "band": args.band,
        "speed_action": args.speed_action,
        "randomize": args.randomize,
        "config_dir": config_dir,
    }
    if args.target_force is not None:
        options["target_force_N"] = args.target_force
    return options


def _center(path: Path) -> list[float]:
    """The pulse and lift-up values (alpha, gamma, t_margin, beta, zeta) of the one preset in
    the ``controllers.toml`` file ``path``; ValueError naming the file otherwise."""
    import tomllib

    try:
        presets = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ValueError(f"--center {path}: expected a controllers.toml preset file: {e}") from e
    if len(presets) != 1:
        raise ValueError(f"--center {path}: expected one preset table, found {sorted(presets)}")
    (p,) = presets.values()
    keys = ("alpha", "gamma", "t_margin", "beta", "zeta")
    missing = [k for k in keys if not isinstance(p.get(k), (int, float))]
    if missing:
        raise ValueError(f"--center {path}: expected numbers for {missing} in the preset")
    return [float(p[k]) for k in keys]


def main(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit status (130 if interrupted)."""
    args = _parser().parse_args(argv)
    try:
        return _train(args)
    except KeyboardInterrupt:
        # Outside the training (the baseline, the final comparison): what is on disk stays.
        print(
            f"interrupted: --resume continues from the last checkpoint in {args.out}, if any",
            file=sys.stderr,
        )
        return 130


def _train(args: argparse.Namespace) -> int:
    """The command on the parsed ``args``."""
    try:
        import torch
        from stable_baselines3 import PPO, SAC
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.logger import configure

        from hammer_gym.sb3 import (
            ClosedLoopVecEnv,
            HammerVecEnv,
            PulseAdaptVecEnv,
            PulseHeldVecEnv,
        )
    except ImportError as e:
        print(f"hammer_gym.train needs stable-baselines3 (pip install stable-baselines3): {e}")
        return 2
    d = dict(DEFAULTS[args.env])
    for key in d:
        value = getattr(args, key, None)
        if value is not None:
            d[key] = value
    for name in ("steps", "num_envs", "n_steps", "batch_size", "eval_every", "eval_episodes"):
        if d[name] <= 0:
            print(f"--{name.replace('_', '-')}: expected a positive integer, found {d[name]}")
            return 2
    if d["learning_starts"] < 0:
        print(f"--learning-starts: expected an integer >= 0, found {d['learning_starts']}")
        return 2
    if args.progress_bar and not all(importlib.util.find_spec(m) for m in ("tqdm", "rich")):
        print("--progress-bar: expected tqdm and rich installed (pip install tqdm rich)")
        return 2
    out: Path = args.out
    report_path, model_path = out / "report.json", out / "model.zip"
    if args.resume and not model_path.exists():
        print(f"--resume: expected a checkpoint at {model_path}, found none")
        return 2
    torch.set_num_threads(1)
    if args.center is not None and args.env != "adapt":
        print("--center: only with --env adapt (the pulse env centres on --preset)")
        return 2
    try:
        options = _env_options(args, d)
    except ValueError as e:
        print(f"hammer_gym.train: {e}")
        return 2
    pulse = args.env == "pulse"
    adapt = args.env == "adapt"
    closed = args.env == "closedloop"
    try:
        if closed:
            from hammer_gym.envs.closed_loop_v0 import (
                FR3HammerClosedLoopEnv,
                closed_loop_options,
            )

            # Fix the target to the resolved one (B's own force if unset) for every env after.
            options.update(closed_loop_options(options))
            venv: Any = ClosedLoopVecEnv(d["num_envs"], **options)
            eval_env: Any = FR3HammerClosedLoopEnv(**(options | {"sensor_noise": True}))
            run_eval = evaluate
            env_id = "hammer_gym/FR3HammerClosedLoop-v0"
        elif adapt:
            from hammer_gym.envs.pulse_adapt import FR3HammerPulseAdaptEnv

            venv = PulseAdaptVecEnv(d["num_envs"], **options)
            eval_env = FR3HammerPulseAdaptEnv(**(options | {"target_weight": EVAL_WEIGHT}))
            run_eval = evaluate_pulse
            env_id = "hammer_gym/FR3HammerPulseAdapt-v2"
        elif pulse:
            from hammer_gym.envs.pulse_held import FR3HammerPulseHeldEnv

            venv = PulseHeldVecEnv(d["num_envs"], **options)
            # Fix the target to the resolved one (P1's force if unset) for every env after.
            options["target_force_N"] = venv.single.target_force_N
            eval_options = options | {
                "constraint": "band",
                "target_weight": EVAL_WEIGHT,
                "sensor_noise": True,
            }
            eval_env = FR3HammerPulseHeldEnv(**eval_options)
            run_eval = evaluate_pulse
            env_id = "hammer_gym/FR3HammerPulseHeld-v2"
        else:
            from hammer_gym.envs import FR3HammerEnv

            venv = HammerVecEnv(d["num_envs"], **options)
            eval_env = FR3HammerEnv(**(options | {"sensor_noise": True}))
            run_eval = evaluate
            env_id = "hammer_gym/FR3Hammer-v3"
    except (ValueError, TypeError, FileNotFoundError, HammerError) as e:
        # A bad option or config: the environment's own message names it; nothing is written.
        print(f"hammer_gym.train: {e}")
        return 2
    try:
        # Held until main returns: a second run into OUT is refused, as the CLI's --out is.
        lock = OutputLock(out)  # noqa: F841
    except (HammerError, OSError) as e:
        print(f"hammer_gym.train: {e}")
        return 2
    venv.seed(args.seed)
    eval_seeds = [args.eval_seed + k for k in range(d["eval_episodes"])]
    # The run's identity: a checkpoint of another is refused (every setting but --steps, which
    # a resume may raise to train on).
    run = {
        "env": env_id,
        "algo": args.algo,
        "seed": args.seed,
        "eval_seeds": eval_seeds,
        "options": options,
        "settings": {k: v for k, v in d.items() if k != "steps"},
        "learning_rate": args.learning_rate,
        "lagrange_lr": args.lagrange_lr,
    }
    state: dict[str, Any] | None = None
    if args.resume:
        try:
            state = _resume.read_state(model_path, run)
        except _resume.ResumeError as e:
            print(f"hammer_gym.train: --resume: {e}")
            return 2

    def run_evals(policy: Any | None) -> dict[str, Any]:
        # The first held-out strike last, so that the tick env's export is that episode's.
        runs = [run_eval(eval_env, policy, s) for s in reversed(eval_seeds)]
        return _figures(runs[::-1])

    algo: Any = _resume.with_iteration_offset(PPO) if args.algo == "ppo" else SAC
    model: Any
    # The closed loop's defaults set a learning rate; the other environments take SB3's.
    learning_rate = d.get("learning_rate", args.learning_rate)
    lr = {} if learning_rate is None else {"learning_rate": learning_rate}
    log_rows = None
    if state is not None:
        report: dict[str, Any] = state["trainer"]["report"]
        report["settings"] = d
        try:
            model = algo.load(model_path, env=venv, device="cpu")
            if args.algo == "sac":
                _resume.load_replay(model, out, state["trainer"].get("replay"), model_path)
        except _resume.ResumeError as e:
            print(f"hammer_gym.train: --resume: {e}")
            return 2
        except Exception as e:  # SB3's own errors (many kinds) on an archive it cannot load
            print(f"hammer_gym.train: --resume: {model_path}: expected an SB3 checkpoint: {e}")
            return 2
        log_rows = _resume.continue_csv_log(out / "logs" / "progress.csv", state["timesteps"])
    else:
        report = {
            "env": env_id,
            "algo": args.algo,
            "options": options,
            "settings": d,
            "seed": args.seed,
            "eval_seeds": eval_seeds,
            "baseline": run_evals(None),
            "best": None,
            "history": [],
            "timesteps": 0,
            "wall_s": 0.0,
            "multiplier": options["target_weight"],
        }
        if args.algo == "ppo":
            model = algo(
                "MlpPolicy",
                venv,
                n_steps=d["n_steps"],
                batch_size=min(d["batch_size"], d["n_steps"] * d["num_envs"]),
                seed=args.seed,
                device="cpu",
                policy_kwargs={"log_std_init": d["log_std_init"]},
                **lr,
            )
        else:
            model = SAC(
                "MlpPolicy",
                venv,
                learning_starts=d["learning_starts"],
                batch_size=d["batch_size"],
                seed=args.seed,
                device="cpu",
                **lr,
            )
    rollout = d["n_steps"] * d["num_envs"]  # PPO's steps per rollout
    every = d["eval_every"]
    # The step of the next evaluation (a mutable cell: the callback moves it, checkpoints keep it).
    next_eval = [(model.num_timesteps // every + 1) * every]
    if state is not None:
        # Everything restored and checked before anything is written (a refused resume leaves
        # the directory as it was).
        try:
            try:
                obs = venv.restore(state["env"])
            except ValueError as e:
                raise ValueError(f"env: {e}") from None
            _resume.restore_sb3(model, state["sb3"], obs)
            _resume.restore_rng(model, state["rng"])  # checked here, set again before learn
            if args.algo == "ppo":
                model.iteration_offset = int(state["sb3"]["iterations"])
            next_eval[0] = int(state["trainer"]["next_eval"])
            if model.num_timesteps != state["timesteps"]:
                raise ValueError(
                    f"timesteps: expected the model's ({model.num_timesteps}), found "
                    f"{state['timesteps']}"
                )
            for key, kind in [("baseline", dict), ("history", list), ("wall_s", float)]:
                if not isinstance(report.get(key), kind):
                    raise ValueError(f"trainer.report.{key}: expected a {kind.__name__}")
            float(report["multiplier"])
        except (KeyError, TypeError, ValueError, RuntimeError) as e:
            print(f"hammer_gym.train: --resume: {model_path}: {_resume.ENTRY}: {e}")
            return 2
    baseline = report["baseline"]
    formats = ["csv"]
    if importlib.util.find_spec("tensorboard") is not None:
        formats.append("tensorboard")
    model.set_logger(configure(str(out / "logs"), formats))
    if state is not None:
        _resume.restore_logger(model.logger, state["sb3"], log_rows)
    lagrangian = pulse and args.constraint == "lagrangian"
    if lagrangian:
        venv.set_multiplier(float(report["multiplier"]))
    start = time.perf_counter()
    wall0 = float(report["wall_s"])
    saved = [state is not None]  # whether a checkpoint of this run is on disk

    def export(policy: Any) -> None:
        if adapt or closed:
            # A policy of the draw or a closed loop, not one preset: python -m hammer_gym.adapt,
            # the closed loop's comparison below.
            return
        if pulse:
            action, _ = policy.predict(eval_env.reset(seed=eval_seeds[0])[0], deterministic=True)
            text = eval_env.preset_file(
                action, "learned", f"learned by python -m hammer_gym.train ({args.algo})"
            )
            write_text(out / "learned.toml", text)
        else:
            eval_env.export_pulse(out / "learned.toml")

    def save_checkpoint() -> None:
        # At a rollout boundary only (module docs): the model and its resume state in one file,
        # SAC's replay buffer beside it, then the report.
        timesteps = model.num_timesteps
        saved[0] = True
        report["timesteps"] = timesteps
        report["wall_s"] = wall0 + time.perf_counter() - start
        trainer: dict[str, Any] = {"report": report, "next_eval": next_eval[0]}
        if args.algo == "sac":
            trainer["replay"] = _resume.write_replay(model, out)
        iterations = timesteps // rollout if args.algo == "ppo" else 0
        _resume.write_checkpoint(
            model,
            model_path,
            {
                "run": run,
                "timesteps": timesteps,
                "rng": _resume.capture_rng(model),
                "sb3": _resume.capture_sb3(model, iterations),
                "env": venv.state(),
                "trainer": trainer,
            },
        )
        if args.algo == "sac":
            _resume.finish_replay(out)
        write_json(report_path, report)

    def evaluate_and_checkpoint() -> None:
        timesteps = model.num_timesteps
        figures = run_evals(model) | {"timesteps": timesteps}
        if lagrangian:
            figures["multiplier"] = float(report["multiplier"])
        # The best files first, the checkpoint after: a run killed in between resumes from the
        # checkpoint before, redoes this evaluation (deterministic) and writes them again alike.
        report["history"].append(figures)
        best = report["best"]
        if best is None or figures["return"] > best["return"]:
            report["best"] = figures
            _save_model(model, out / "best_model.zip")
            export(model)
        next_eval[0] = (timesteps // every + 1) * every
        save_checkpoint()
        b = report["best"]
        print(
            f"[{timesteps:>8}/{d['steps']}] return {figures['return']:+.4f}, joint 7 "
            f"{figures['peak_tau_Nm'][6]:.2f} N m, force {figures['peak_force_N']:.1f} N | best "
            f"{b['return']:+.4f} at {b['timesteps']} | preset alone {baseline['return']:+.4f}, "
            f"{baseline['peak_tau_Nm'][6]:.2f} N m, {baseline['peak_force_N']:.1f} N",
            file=sys.stderr,
            flush=True,
        )

    class Stopped(Exception):
        """Raised at the rollout boundary after a Ctrl-C, once checkpointed there."""

    interrupt = _resume.DeferredInterrupt(
        "interrupt: finishing the rollout to checkpoint it, then stopping (Ctrl-C again to "
        "stop now, from the last checkpoint)"
    )

    class Evaluations(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.errors: list[float] = []

        def _on_rollout_start(self) -> None:
            # A rollout boundary: PPO after an update (the policy evaluated is the one just
            # trained), SAC after a step's update. The only points checkpointed.
            due = self.num_timesteps >= next_eval[0]
            if due:
                evaluate_and_checkpoint()
            if interrupt.requested:
                if not due:
                    save_checkpoint()
                raise Stopped

        def _on_rollout_end(self) -> None:
            if lagrangian and self.errors:
                # Dual ascent on the mean band violation of the rollout's strikes.
                g = float(np.mean(np.abs(self.errors))) - args.band
                lam = max(0.0, float(report["multiplier"]) + args.lagrange_lr * g)
                report["multiplier"] = lam
                venv.set_multiplier(lam)
                self.errors = []

        def _on_step(self) -> bool:
            if lagrangian:
                self.errors.extend(float(i["force_error"]) for i in self.locals["infos"])
            return True

    remaining = d["steps"] - model.num_timesteps
    try:
        if remaining > 0 and state is not None:
            # The last thing before the first rollout: nothing may draw after it.
            _resume.restore_rng(model, state["rng"])
        with interrupt:
            if remaining > 0:
                model.learn(
                    remaining,
                    callback=Evaluations(),
                    reset_num_timesteps=False,
                    progress_bar=args.progress_bar,
                )
            # The closing evaluation, at the last rollout boundary.
            if not report["history"] or report["history"][-1]["timesteps"] != model.num_timesteps:
                evaluate_and_checkpoint()
            if interrupt.requested:
                raise Stopped  # before the comparison: --resume runs it
    except (Stopped, KeyboardInterrupt):
        if saved[0]:
            where = f"checkpoint at {report['timesteps']} steps and best so far in {out}"
            print(f"interrupted: {where} (--resume continues from it)", file=sys.stderr)
        else:
            print("interrupted before the first checkpoint: nothing to resume", file=sys.stderr)
        return 130
    b = report["best"]
    if adapt:
        report["wall_s"] = wall0 + time.perf_counter() - start
        write_json(report_path, report)
        print(
            f"best: return {b['return']:+.4f} at {b['timesteps']} steps, joint 7 "
            f"{b['peak_tau_Nm'][6]:.2f} N m (P1 at the start speed "
            f"{baseline['peak_tau_Nm'][6]:.2f}) over {len(eval_seeds)} held-out draws; wrote "
            f"{out / 'best_model.zip'} and {report_path}; compare it: python -m hammer_gym.adapt "
            f"--learned {out / 'best_model.zip'}"
        )
        return 0
    if closed:
        report["comparison"] = closed_loop_comparison(baseline, b)
        report["wall_s"] = wall0 + time.perf_counter() - start
        write_json(report_path, report)
        print(closed_loop_table(report["comparison"]), end="")
        print(
            f"best: return {b['return']:+.4f} at {b['timesteps']} steps over "
            f"{len(eval_seeds)} held-out strikes; wrote {out / 'best_model.zip'} and {report_path}"
        )
        return 0
    # The best policy's controller, on the experiment's seeded trials beside B and P1.
    presets = list(dict.fromkeys(["B", "P1", d["preset"]]))
    comparison = experiment(
        args.experiment,
        presets=presets,
        controllers=[out / "learned.toml"],
        config_dir=args.config_dir,
        out=out / "compare",
    )
    report["comparison"] = {k: v for k, v in comparison.items() if k != "table"}
    report["wall_s"] = wall0 + time.perf_counter() - start
    write_json(report_path, report)
    print(comparison["table"], end="")
    print(
        f"best: return {b['return']:+.4f} at {b['timesteps']} steps, joint 7 "
        f"{b['peak_tau_Nm'][6]:.2f} N m (preset {d['preset']} alone "
        f"{baseline['peak_tau_Nm'][6]:.2f}), force {b['peak_force_N']:.1f} N; wrote "
        f"{out / 'learned.toml'}, {report_path} and {out / 'compare'} "
        f"({args.experiment}'s trials, above)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
