"""The keyword arguments both environments share, collected into the cores' options dict.

The Rust core checks every value (range, type) and names the option in its error; this module
only maps the Python arguments onto the dict's keys, refuses unknown keyword arguments and
checks the seeds given to ``reset`` (before Gymnasium's ``Env.reset`` sees them).
"""

from __future__ import annotations

import operator
import os
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = [
    "MODEL_VERSIONS_DOC",
    "SEED_RANGE",
    "SHARED_DOC",
    "SHARED_KEYS",
    "begin_episode",
    "check_seed",
    "check_unknown",
    "draw_episode_seed",
    "expand_shared_doc",
    "seed_int",
    "task_options",
]

# The seeds reset accepts (the Rust cores take an unsigned 64-bit seed).
SEED_RANGE = "an int in [0, 2**64)"

SHARED_KEYS = (
    "target_force_N",
    "target_impulse_Ns",
    "target_force_range_N",
    "target_impulse_range_Ns",
    "strike_speed_m_s",
    "reward_joints",
    "tau_weight",
    "target_weight",
    "randomize",
    "height_offset_m",
    "inclination_deg",
    "stiffness_scale_range",
    "sensor_noise",
    "privileged_obs",
    "replan_resets_plate",
    "experiment",
    "config_dir",
    "model",
)

# The rows of the shared arguments for the envs' "Arguments" tables.
SHARED_DOC = """\
| ``target_force_N`` | float | 1200.0 | target peak load-cell force (N), the default |
| ``target_impulse_Ns`` | float | None | target impulse instead (N s, 5 ms from contact) |
| ``target_force_range_N`` | (float, float) | None | per-episode target force ``U(lo, hi)`` (N) |
| ``target_impulse_range_Ns`` | (float, float) | None | per-episode impulse ``U(lo, hi)`` (N s) |
| ``strike_speed_m_s`` | float | None | planned tip speed at impact (m/s); None: exp2's 0.65 |
| ``reward_joints`` | sequence of int | (7,) | 1-based joints counted in the torque term |
| ``tau_weight`` | float | 1.0 | ``w_tau`` |
| ``target_weight`` | float | 1.0 | ``w_target`` |
| ``randomize`` | bool | False | randomize the load cell per episode (the next three) |
| ``height_offset_m`` | float | 0.002 | half-width of the plate height offset (m, z; <= 0.05) |
| ``inclination_deg`` | float | 2.0 | half-width of the plate tilt offset (deg, about x) |
| ``stiffness_scale_range`` | (float, float) | (0.8, 1.25) | range of the cell stiffness scale |
| ``sensor_noise`` | bool | False | noise on the measured q (2e-5 rad), qd (1e-3 rad/s) |
| ``privileged_obs`` | bool | False | append privileged entries to the observation |
| ``replan_resets_plate`` | bool | False | a strike at its own speed meets the planned plate |
| ``experiment`` | str | "exp2" | the setting: ``"exp1"``-``"exp3"`` or an experiment file |
| ``config_dir`` | str or path | None | configs overriding the embedded ones file by file |
| ``model`` | str | "stiff" (v0), "fitted_v1", "fitted_v2", "fitted" (v3) | the embedded model |"""


def task_options(
    *,
    target_force_N: float | None,
    target_impulse_Ns: float | None,
    target_force_range_N: tuple[float, float] | None,
    target_impulse_range_Ns: tuple[float, float] | None,
    strike_speed_m_s: float | None,
    reward_joints: Sequence[int],
    tau_weight: float,
    target_weight: float,
    randomize: bool,
    height_offset_m: float,
    inclination_deg: float,
    stiffness_scale_range: tuple[float, float],
    sensor_noise: bool,
    privileged_obs: bool,
    experiment: str = "exp2",
    config_dir: str | os.PathLike[str] | None = None,
    model: str | None = None,
) -> dict[str, Any]:
    """The options dict of the shared arguments (None entries are left out)."""
    d: dict[str, Any] = {
        "target_force_N": target_force_N,
        "target_impulse_Ns": target_impulse_Ns,
        "target_force_range_N": target_force_range_N,
        "target_impulse_range_Ns": target_impulse_range_Ns,
        "strike_speed_m_s": strike_speed_m_s,
        "reward_joints": reward_joints,
        "tau_weight": tau_weight,
        "target_weight": target_weight,
        "randomize": randomize,
        "height_offset_m": height_offset_m,
        "inclination_deg": inclination_deg,
        "stiffness_scale_range": tuple(stiffness_scale_range),
        "sensor_noise": sensor_noise,
        "privileged_obs": privileged_obs,
        "experiment": experiment,
        "config_dir": None if config_dir is None else os.fspath(config_dir),
        "model": model,
    }
    return {k: v for k, v in d.items() if v is not None}


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """`seed` as a Python int, or None: None or an int (or numpy integer) in [0, 2**64).

    Raises:
        TypeError: not an integer (a bool or a float such as 1.5 included), naming `name`.
        ValueError: an integer outside [0, 2**64), naming `name` and the range.
    """
    return None if seed is None else seed_int(seed, name)


def seed_int(seed: Any, name: str = "seed") -> int:
    """`seed` as a Python int in [0, 2**64) (None is a TypeError); see :func:`check_seed`."""
    found = f"{type(seed).__name__} {seed!r}"
    if isinstance(seed, (bool, np.bool_)):
        raise TypeError(f"{name}: expected {SEED_RANGE}, found {found}")
    try:
        value = operator.index(seed)
    except TypeError:
        raise TypeError(f"{name}: expected {SEED_RANGE}, found {found}") from None
    if not 0 <= value < 2**64:
        raise ValueError(f"{name}: expected {SEED_RANGE}, found {value}")
    return value


def sub_env_seeds(seed: int | Sequence[int], num_envs: int) -> list[int]:
    """The seeds of a batch's `num_envs` sub-environments: `seed + i` for an int `seed`, else
    the sequence's own, each checked by :func:`seed_int`.

    Raises:
        TypeError, ValueError: a seed that is not an int in [0, 2**64), or a sequence whose
            length is not `num_envs`.
    """
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        base = seed_int(seed)
        return [seed_int(base + i, f"seed + {i}") for i in range(num_envs)]
    if isinstance(seed, (str, bytes)) or not isinstance(seed, (Sequence, np.ndarray)):
        raise TypeError(
            f"seed: expected {SEED_RANGE} or a sequence of {num_envs} of them, found "
            f"{type(seed).__name__} {seed!r}"
        )
    seeds = [seed_int(s, f"seed[{i}]") for i, s in enumerate(seed)]
    if len(seeds) != num_envs:
        raise ValueError(f"seed: expected an int or {num_envs} ints, found {len(seeds)} ints")
    return seeds


def check_no_reset_options(options: dict[str, Any] | None, maker: str = "make_vec") -> None:
    """Raises ValueError for reset options: an environment's options are keywords of `maker`
    (`make` for a single one, `make_vec` for a batch)."""
    if options:
        raise ValueError(
            f"reset options: expected none (options are keyword arguments of {maker}), "
            f"found {sorted(options)}"
        )


def draw_episode_seed(rng: np.random.Generator) -> int:
    """The next episode seed of the seeded stream ``rng``, in [0, 2**63 - 1): how a single
    environment and each sub-environment of a batch draw their episodes, so that they agree."""
    return int(rng.integers(0, 2**63 - 1))


def begin_episode(env: gym.Env[Any, Any], seed: Any, options: dict[str, Any] | None) -> int:
    """The start of a one-strike environment's ``reset``: checks ``seed`` and ``options`` (none
    are accepted), seeds ``env.np_random`` as ``gymnasium.Env.reset`` does, and returns the
    episode's seed (:func:`draw_episode_seed`)."""
    seed = check_seed(seed)
    check_no_reset_options(options, "make")
    gym.Env.reset(env, seed=seed)
    return draw_episode_seed(env.np_random)


def check_unknown(env: str, unknown: dict[str, Any], known: Sequence[str]) -> None:
    """Raises TypeError naming unknown keyword arguments and the accepted ones."""
    if unknown:
        raise TypeError(
            f"{env}: unknown option(s) {sorted(unknown)}: expected keyword arguments among "
            f"{sorted(known)}"
        )


# The version-history entries both environments share (the models of -v3, -v2 and -v1).
MODEL_VERSIONS_DOC = """\
- v3: the dynamics of the model fitted with joint 4's gear friction as its own parameter and
  Exp 1's B at joint 4 among the fitted targets (``model="fitted"``, the embedded default of
  the CLI since 2026-12-18): joint 4's mesh friction 0.116, the other joints' 0.020, the grip
  303 N m/rad and 2.03 N m s/rad, joint 7's sensor at 7,820 N m/rad, the strike posture
  (``docs/calibration.md``). Spaces and reward unchanged.
- v2: the dynamics of the refitted model (``model="fitted_v2"``, ``configs/fitted_v2``, the
  default until 2026-12-18): the grip integrated by the trapezoidal rule in flight and the
  flight stepped finely for 20 ms after every contact, where the pulse's effect converges (it
  was overstated by about 2.5 points), and the parameters fitted again on that step (grip 330
  N m/rad and 0.259 N m s/rad, joint 7's sensor at 8,760 N m/rad, the strike posture;
  ``docs/calibration.md``). Spaces and reward unchanged.
- v1: the dynamics of the model first fitted to the paper (``model="fitted_v1"``,
  ``configs/fitted_v1``): the hammer held in the gripper as an eighth coordinate, joint 7's
  sensor at 8,940 N m/rad, the fitted strike posture and the 1 N m M3 trigger, on the
  first-order flight step. Spaces and reward as v0."""

_PLACEHOLDERS = {"{shared}": SHARED_DOC, "{model_versions}": MODEL_VERSIONS_DOC}


def expand_shared_doc(doc: str | None) -> str:
    """`doc` with its ``{shared}`` line replaced by the shared arguments' table rows and its
    ``{model_versions}`` line by the shared version-history entries, at the line's indent."""
    text = doc or ""
    for line in text.splitlines():
        rows = _PLACEHOLDERS.get(line.strip())
        if rows is not None:
            indent = line[: len(line) - len(line.lstrip())]
            text = text.replace(line, "\n".join(indent + row for row in rows.splitlines()), 1)
    return text
