"""The environments of a training run: each ``--env``'s options from the flags, the native batch
it trains on, the single env it is evaluated on, and the evaluation of its episodes."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from hammer_gym._args import read_bytes
from hammer_gym.train.defaults import EVAL_WEIGHT
from hammer_gym.train.evaluation import evaluate, evaluate_pulse


def env_options(args: argparse.Namespace, d: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments of ``args.env``'s environment from the flags ``args`` and the
    settings ``d``."""
    config_dir = None if args.config_dir is None else os.fspath(args.config_dir)
    if args.env == "closedloop":
        return _held_options(args, d, config_dir, target_band=args.band)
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
            "center": None if args.center is None else center(args.center),
        }
    return _held_options(
        args,
        d,
        config_dir,
        constraint=args.constraint,
        band=args.band,
        speed_action=args.speed_action,
    )


def _held_options(
    args: argparse.Namespace, d: dict[str, Any], config_dir: str | None, **own: Any
) -> dict[str, Any]:
    """The keyword arguments of an environment holding the base preset's force (``pulse``,
    ``closedloop``): the preset, setting and force weight, the env's ``own``, the randomization
    and configs, and ``--target-force`` if given (else the env resolves the preset's own)."""
    options: dict[str, Any] = {
        "preset": d["preset"],
        "experiment": args.experiment,
        "target_weight": d["target_weight"],
        **own,
        "randomize": args.randomize,
        "config_dir": config_dir,
    }
    if args.target_force is not None:
        options["target_force_N"] = args.target_force
    return options


def center(path: Path) -> list[float]:
    """The pulse and lift-up values (alpha, gamma, t_margin, beta, zeta) of the one preset in
    the ``controllers.toml`` file ``path``; ValueError naming the file otherwise."""
    import tomllib

    try:
        presets = tomllib.loads(read_bytes(path, "presets").decode())
    except (OSError, ValueError) as e:  # TOMLDecodeError, UnicodeDecodeError, not a file
        raise ValueError(f"--center {path}: expected a controllers.toml preset file: {e}") from e
    if len(presets) != 1:
        raise ValueError(f"--center {path}: expected one preset table, found {sorted(presets)}")
    (p,) = presets.values()
    keys = ("alpha", "gamma", "t_margin", "beta", "zeta")
    missing = [k for k in keys if not isinstance(p.get(k), (int, float))]
    if missing:
        raise ValueError(f"--center {path}: expected numbers for {missing} in the preset")
    return [float(p[k]) for k in keys]


def make_envs(
    args: argparse.Namespace, d: dict[str, Any], options: dict[str, Any]
) -> tuple[Any, Any, Any, str]:
    """The batch to train on, the env to evaluate on, its evaluation and the env's id for
    ``args.env`` with ``options`` (updated with the resolved target force where it was unset)
    and the settings ``d``."""
    from hammer_gym.sb3 import (
        ClosedLoopVecEnv,
        HammerVecEnv,
        PulseAdaptVecEnv,
        PulseHeldVecEnv,
    )

    if args.env == "closedloop":
        from hammer_gym.envs.closed_loop_v0 import (
            FR3HammerClosedLoopEnv,
            closed_loop_options,
        )

        # Fix the target to the resolved one (B's own force if unset) for every env after.
        options.update(closed_loop_options(options))
        venv: Any = ClosedLoopVecEnv(d["num_envs"], **options)
        eval_kwargs: dict[str, Any] = options | {"sensor_noise": True}
        eval_env: Any = FR3HammerClosedLoopEnv(**eval_kwargs)
        run_eval: Any = evaluate
        env_id = "hammer_gym/FR3HammerClosedLoop-v0"
    elif args.env == "adapt":
        from hammer_gym.envs.pulse_adapt import FR3HammerPulseAdaptEnv

        venv = PulseAdaptVecEnv(d["num_envs"], **options)
        eval_kwargs = options | {"target_weight": EVAL_WEIGHT}
        eval_env = FR3HammerPulseAdaptEnv(**eval_kwargs)
        run_eval = evaluate_pulse
        env_id = "hammer_gym/FR3HammerPulseAdapt-v2"
    elif args.env == "pulse":
        from hammer_gym.envs.pulse_held import FR3HammerPulseHeldEnv

        venv = PulseHeldVecEnv(d["num_envs"], **options)
        # Fix the target to the resolved one (P1's force if unset) for every env after.
        options["target_force_N"] = venv.single.target_force_N
        eval_kwargs = options | {
            "constraint": "band",
            "target_weight": EVAL_WEIGHT,
            "sensor_noise": True,
        }
        eval_env = FR3HammerPulseHeldEnv(**eval_kwargs)
        run_eval = evaluate_pulse
        env_id = "hammer_gym/FR3HammerPulseHeld-v2"
    else:
        from hammer_gym.envs import FR3HammerEnv

        venv = HammerVecEnv(d["num_envs"], **options)
        eval_kwargs = options | {"sensor_noise": True}
        eval_env = FR3HammerEnv(**eval_kwargs)
        run_eval = evaluate
        env_id = "hammer_gym/FR3Hammer-v3"
    return venv, eval_env, run_eval, env_id
