"""The command ``python -m hammer_gym.train``: its flags, and the run (defaults resolved, the
environments built, the learner trained with its evaluations and checkpoints, the closing
comparison)."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hammer_gym import _resume
from hammer_gym._args import cli_int, cli_real
from hammer_gym._core import HammerError, experiment
from hammer_gym._output import OutputLock, write_json, write_text
from hammer_gym.train.algorithms import learner, new_model
from hammer_gym.train.checkpoints import checkpoint, load_model, restore, save_model
from hammer_gym.train.defaults import DEFAULTS
from hammer_gym.train.environments import env_options, make_envs
from hammer_gym.train.evaluation import closed_loop_comparison, closed_loop_table, figures


def parser() -> argparse.ArgumentParser:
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
    p.add_argument(
        "--seed", type=cli_int(0, 2**32 - 1), default=0, help="seed of the learner and the envs"
    )
    p.add_argument("--num-envs", type=int, default=None, help="sub-environments of the batch")
    p.add_argument("--n-steps", type=int, default=None, help="PPO rollout steps per env")
    p.add_argument("--batch-size", type=int, default=None, help="minibatch size")
    p.add_argument("--learning-starts", type=int, default=None, help="SAC: random steps first")
    p.add_argument("--eval-every", type=int, default=None, help="steps between evaluations")
    p.add_argument("--eval-episodes", type=int, default=None, help="held-out strikes per eval")
    p.add_argument(
        "--eval-seed",
        type=cli_int(0, 2**32 - 1),
        default=10_000,
        help="seed of the first held-out one",
    )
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
        type=cli_real(0.0, 0.5),
        default=0.01,
        help="pulse, closedloop: the force's free relative half-width (closedloop: 0 is the "
        "tick env's -w |F - F*| / F*)",
    )
    p.add_argument(
        "--lagrange-lr",
        type=cli_real(0.0, 1e6),
        default=200.0,
        help="lagrangian: dual ascent step per rollout",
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
    p.add_argument(
        "--log-std-init", type=cli_real(-20.0, 5.0), default=None, help="initial log std (PPO)"
    )
    p.add_argument(
        "--learning-rate",
        type=cli_real(0.0, 1.0, open_lo=True),
        default=None,
        help="the learner's (SB3's default)",
    )
    p.add_argument("--progress-bar", action="store_true", help="SB3's progress bar (tqdm, rich)")
    p.add_argument("--resume", action="store_true", help="continue from OUT/model.zip")
    return p


# The flags that act only with some environments or learners (None: all), and the constraint
# they need: given with another, they would be ignored without a word.
_SCOPED: dict[str, tuple[set[str] | None, set[str] | None, str | None]] = {
    "constraint": ({"pulse"}, None, None),
    "lagrange_lr": ({"pulse"}, None, "lagrangian"),
    "speed_action": ({"pulse"}, None, None),
    "band": ({"pulse", "closedloop"}, None, None),
    "center": ({"adapt"}, None, None),
    "preset": ({"pulse", "tick", "closedloop"}, None, None),
    "log_std_init": (None, {"ppo"}, None),
    "learning_starts": (None, {"sac"}, None),
}


def _foreign_flag(p: argparse.ArgumentParser, args: argparse.Namespace) -> str | None:
    """The first flag given (a value other than its default) that ``args.env``, ``args.algo``
    or ``args.constraint`` does not use, said as an error; None if every flag applies."""
    defaults = {a.dest: a.default for a in p._actions}
    for dest, (envs, algos, constraint) in _SCOPED.items():
        if getattr(args, dest) == defaults[dest]:
            continue
        flag = "--" + dest.replace("_", "-")
        if envs is not None and args.env not in envs:
            return f"{flag}: only with --env {' or '.join(sorted(envs))}, found --env {args.env}"
        if algos is not None and args.algo not in algos:
            only = " or ".join(sorted(algos))
            return f"{flag}: only with --algo {only}, found --algo {args.algo}"
        if constraint is not None and args.constraint != constraint:
            return (
                f"{flag}: only with --constraint {constraint}, found --constraint {args.constraint}"
            )
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit status (130 if interrupted)."""
    p = parser()
    args = p.parse_args(argv)
    foreign = _foreign_flag(p, args)
    if foreign is not None:
        print(f"hammer_gym.train: {foreign}")
        return 2
    try:
        return _train(args)
    except OSError as e:
        # A full disk (ENOSPC) or an unwritable file mid-run: one line, no traceback; the last
        # checkpoint stays (written atomically).
        print(f"hammer_gym.train: {e}", file=sys.stderr)
        return 2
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
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.logger import configure

        importlib.import_module("hammer_gym.sb3")  # the batches of make_envs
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
    if args.algo == "ppo" and d["steps"] < d["n_steps"] * d["num_envs"]:
        rollout = d["n_steps"] * d["num_envs"]
        print(
            f"--steps: expected at least one PPO rollout (--n-steps x --num-envs = {rollout}), "
            f"found {d['steps']}"
        )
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
        options = env_options(args, d)
    except ValueError as e:
        print(f"hammer_gym.train: {e}")
        return 2
    pulse = args.env == "pulse"
    adapt = args.env == "adapt"
    closed = args.env == "closedloop"
    try:
        venv, eval_env, run_eval, env_id = make_envs(args, d, options)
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
        return figures(runs[::-1])

    algo = learner(args.algo)
    model: Any
    # The closed loop's defaults set a learning rate; the other environments take SB3's.
    learning_rate = d.get("learning_rate", args.learning_rate)
    lr = {} if learning_rate is None else {"learning_rate": learning_rate}
    log_rows = None
    if state is not None:
        report: dict[str, Any] = state["trainer"]["report"]
        report["settings"] = d
        try:
            model = load_model(algo, args.algo, venv, out, state)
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
        model = new_model(algo, args, d, venv, lr)
    rollout = d["n_steps"] * d["num_envs"]  # PPO's steps per rollout
    every = d["eval_every"]
    # The step of the next evaluation (a mutable cell: the callback moves it, checkpoints keep it).
    next_eval = [(model.num_timesteps // every + 1) * every]
    if state is not None:
        # Everything restored and checked before anything is written (a refused resume leaves
        # the directory as it was).
        try:
            next_eval[0] = restore(model, args.algo, venv, state, report)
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
        saved[0] = True
        report["wall_s"] = wall0 + time.perf_counter() - start
        checkpoint(model, args.algo, venv, out, run, report, next_eval[0], rollout)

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
            save_model(model, out / "best_model.zip")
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
