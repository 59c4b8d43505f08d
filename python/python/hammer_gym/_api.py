"""The binding's functions as :mod:`hammer_gym` exports them: each argument checked first
(:mod:`hammer_gym._args`), so that a bad one is named in the ``name: expected ..., found ...``
form before the binding converts it (``trials=-1`` was ``OverflowError: can't convert negative
int to unsigned``, ``presets='B'`` the presets ``'B'``). The signatures and docstrings are the
binding's own (``inspect.signature`` and ``help`` see them through ``functools.wraps``)."""

from __future__ import annotations

from typing import Any

from hammer_gym import _core
from hammer_gym._args import checked, count, flag, names, number, optional, path, paths, real
from hammer_gym.envs._options import check_seed

__all__ = ["calibrate", "experiment", "export_mjcf", "simulate", "strike_plan", "tune"]

# Generous bounds: a typo or a sign slip, not a long run, is refused.
MAX_TRIALS = 100_000
MAX_BUDGET = 10_000_000
MAX_REFINE_ITERATIONS = 100_000


def _seed(name: str, value: Any) -> int | None:
    return check_seed(value, name)


def _name(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name}: expected a name (str), found {type(value).__name__} {value!r}")
    return value


def _joints(name: str, value: Any) -> dict[int, float]:
    if not isinstance(value, dict):
        raise TypeError(
            f"{name}: expected a dict of joint (int in [1, 7]) to weight (float), found "
            f"{type(value).__name__} {value!r}"
        )
    return {count(f"{name} key", j, 1, 7): real(f"{name}[{j}]", w, 0.0) for j, w in value.items()}


_dir = optional(path)
_model = optional(_name)

export_mjcf = checked(_core.export_mjcf, config_dir=_dir, model=_model)
strike_plan = checked(_core.strike_plan, config_dir=_dir, model=_model)
simulate = checked(_core.simulate, config_dir=_dir, fine_dt=optional(number))
tune = checked(
    _core.tune,
    target_force=optional(real),
    target_impulse=optional(real),
    budget=optional(count, 1, MAX_BUDGET),
    seed=_seed,
    out=optional(path),
    joints=optional(_joints),
    config_dir=_dir,
    refine_iterations=optional(count, 0, MAX_REFINE_ITERATIONS),
    resume=flag,
)
calibrate = checked(
    _core.calibrate,
    file=path,
    config_dir=_dir,
    budget=optional(count, 1, MAX_BUDGET),
    out=optional(path),
    resume=flag,
)
experiment = checked(
    _core.experiment,
    name=_name,
    presets=optional(names),
    controllers=optional(paths),
    config_dir=_dir,
    trials=optional(count, 1, MAX_TRIALS),
    seed=_seed,
    out=optional(path),
    ablate=flag,
    franka_logs=flag,
)
