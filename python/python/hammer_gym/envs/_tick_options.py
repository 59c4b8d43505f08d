"""The options of the tick environments, below both ``FR3Hammer-v3``'s vector env and
``FR3HammerClosedLoop-v0``: the tick environment's own keyword arguments, its core's options
dict of keyword arguments, and the closed loop's defaults with its target resolved (the base
preset's own force)."""

from __future__ import annotations

from typing import Any

import numpy as np

# The keyword arguments only the tick environments take (besides the shared ones): the one list,
# the cores' (python/src/options.rs).
from hammer_gym._core import TICK_KEYS, TickEnvCore
from hammer_gym.envs._options import SHARED_KEYS, check_unknown, task_options

__all__ = ["CLOSED_LOOP_DEFAULTS", "TICK_KEYS", "base_force", "closed_loop_options", "tick_options"]


def tick_options(**kwargs: Any) -> tuple[dict[str, Any], bool]:
    """The core's options dict of ``FR3Hammer-v0`` keyword arguments, and ``privileged_obs``."""
    unknown = {k: v for k, v in kwargs.items() if k not in (*SHARED_KEYS, *TICK_KEYS, "preset")}
    check_unknown("FR3Hammer-v0", unknown, [*SHARED_KEYS, *TICK_KEYS, "preset"])
    shared: dict[str, Any] = {
        "target_force_N": None,
        "target_impulse_Ns": None,
        "target_force_range_N": None,
        "target_impulse_range_Ns": None,
        "strike_speed_m_s": None,
        "reward_joints": (7,),
        "tau_weight": 1.0,
        "target_weight": 1.0,
        "randomize": False,
        "height_offset_m": 0.002,
        "inclination_deg": 2.0,
        "stiffness_scale_range": (0.8, 1.25),
        "sensor_noise": False,
        "privileged_obs": False,
        "experiment": "exp2",
        "config_dir": None,
        "model": "stiff",
    }
    shared.update({k: v for k, v in kwargs.items() if k in SHARED_KEYS})
    options = task_options(**shared)
    options.update({k: v for k, v in kwargs.items() if k in (*TICK_KEYS, "preset")})
    return options, bool(shared["privileged_obs"])


# The keyword arguments FR3HammerClosedLoop-v0 sets beside FR3Hammer-v3's (a keyword argument
# overrides each): joints 2, 4, 7 acted on, the reaction-window peaks of joints 4 and 7 in the
# reward with equal weight per N m (joint 4's term x 87/12), the force held in a +-1 % band with
# an exact penalty of weight 10 outside it (FR3HammerPulseHeld-v2's formulation).
CLOSED_LOOP_DEFAULTS: dict[str, Any] = {
    "model": "fitted",
    "action_joints": (2, 4, 7),
    "peak_window": "reaction",
    "reward_joints": (4, 7),
    "reward_joint_weights": (1.0, 1.0, 1.0, 87.0 / 12.0, 1.0, 1.0, 1.0),
    "target_weight": 10.0,
    "target_band": 0.01,
}

_TARGET_KEYS = (
    "target_force_N",
    "target_impulse_Ns",
    "target_force_range_N",
    "target_impulse_range_Ns",
)


def base_force(options: dict[str, Any]) -> float:
    """The peak force (N) of the base preset alone (zero actions) on the nominal load cell,
    without sensor noise, in the setting of the core options ``options``."""
    probe = {
        k: v
        for k, v in options.items()
        if k not in (*_TARGET_KEYS, "randomize", "sensor_noise", "privileged_obs")
    }
    core = TickEnvCore(probe)
    core.seed(0)
    core.reset()
    zero = np.zeros(core.action_dim, dtype=np.float32)
    while True:
        _, _, terminated, info = core.step(zero)
        if terminated:
            return float(info["peak_force_N"])


def closed_loop_options(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` over :data:`CLOSED_LOOP_DEFAULTS`, the target resolved: without a target
    keyword, ``target_force_N`` is the base preset's own force (:func:`base_force`)."""
    options = CLOSED_LOOP_DEFAULTS | kwargs
    if all(options.get(k) is None for k in _TARGET_KEYS):
        core_options, _ = tick_options(**options)
        options["target_force_N"] = base_force(core_options)
    return options
