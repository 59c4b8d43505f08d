"""``hammer_gym/FR3HammerPulseHeld-v2``: the paper's pulse and lift-up at a held force."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from hammer_gym._core import PulseEnvCore
from hammer_gym.envs._options import begin_episode, check_unknown
from hammer_gym.envs._render import SceneRender
from hammer_gym.envs.pulse_v0 import _OBS_HIGH

__all__ = [
    "CONSTRAINTS",
    "PARAM_HIGH",
    "PARAM_LOW",
    "BandPenalty",
    "FR3HammerPulseHeldEnv",
    "check_actions",
]

ObsType = npt.NDArray[np.float32]
ActType = npt.NDArray[np.float32]

# The bounds of `configs/tune.toml` (those `hammer tune` searches): alpha N m, gamma 1/s,
# t_margin s, beta N, zeta 1/s, and the speed ratio.
PARAM_LOW = np.array([0.0, 100.0, -0.008, 0.0, 20.0], dtype=np.float64)
PARAM_HIGH = np.array([12.0, 1000.0, 0.008, 80.0, 300.0], dtype=np.float64)
SPEED_RATIO = (0.8, 1.2)
CONSTRAINTS = ("band", "lagrangian", "soft")


def check_actions(actions: Any, shape: tuple[int, ...]) -> npt.NDArray[np.float64]:
    """``actions`` as a finite float64 array of ``shape``, or a Python exception saying what was
    expected and what was found (``TypeError`` for a complex, bool, string or object array)."""
    what = f"an array of shape {shape} of finite real numbers"
    try:
        arr = np.asarray(actions)
    except (TypeError, ValueError) as e:
        raise TypeError(f"action: expected {what}, found {type(actions).__name__}: {e}") from None
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"action: expected {what}, found dtype {arr.dtype} ({actions!r})")
    if arr.shape != shape:
        raise ValueError(f"action: expected {what}, found shape {arr.shape}")
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"action: expected {what}, found {arr[tuple(bad)]} at index {tuple(bad)}")
    return arr


class BandPenalty:
    """The force held in a band: ``r_force = -multiplier max(0, |e| - band)`` with the relative
    error ``e = (F - F*) / F*`` (free within the band, an exact penalty outside it). Shared by
    ``FR3HammerPulseHeld-v2`` and ``FR3HammerPulseAdapt-v2``; the multiplier is the penalty
    weight, or the Lagrangian's that the trainer adapts (:meth:`set_multiplier`)."""

    band: float
    multiplier: float

    def _init_band(self, band: Any, target_weight: Any) -> None:
        """Checks ``band`` (a relative half-width in [0, 1)) and ``target_weight`` (>= 0), both
        finite floats (TypeError, ValueError otherwise), and sets them."""
        for name, v in (("band", band), ("target_weight", target_weight)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise TypeError(f"{name}: expected a finite float, found {v!r}")
        if not 0.0 <= band < 1.0:
            raise ValueError(f"band: expected a relative half-width in [0, 1), found {band}")
        if target_weight < 0:
            raise ValueError(f"target_weight: expected a weight >= 0, found {target_weight}")
        self.band = float(band)
        self.multiplier = float(target_weight)

    def force_terms(self, force: Any, target: Any) -> tuple[Any, Any, Any]:
        """(reward_force, force_error, in_band) of peak forces ``force`` at ``target``."""
        err = (np.asarray(force) - target) / target
        over = np.maximum(0.0, np.abs(err) - self.band)
        return -self.multiplier * over, err, np.abs(err) <= self.band

    def set_multiplier(self, value: float) -> None:
        """Sets the penalty's multiplier (the Lagrangian's, adapted by the trainer)."""
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"multiplier: expected a finite value >= 0, found {value}")
        self.multiplier = float(value)


def _residual(u: npt.NDArray[np.float64], center: Any, lo: Any, hi: Any) -> Any:
    """Piecewise-linear map of u in [-1, 1] (clipped): -1 to lo, 0 to center, +1 to hi."""
    u = np.clip(u, -1.0, 1.0)
    return np.where(u < 0.0, center + u * (center - lo), center + u * (hi - center))


class FR3HammerPulseHeldEnv(SceneRender, BandPenalty, gym.Env[ObsType, ActType]):
    r"""One strike of the FR3 with the hammer on the load cell at a held force, one decision.

    ## Description

    As ``FR3HammerPulse-v3`` (the paper's controller, experiment ``exp2``, the fitted model):
    before the strike the agent picks the pulse of Eq. (14) and the lift-up of Eq. (25), and
    ``step`` runs the whole strike. Two things differ, so that the delivered force is a
    constraint the user sets and not a quantity the agent trades for torque:

    - **The strike is planned at the target's speed**: the *start speed*, the plan's face speed
      scaled by target / the base preset's delivered force (one strike of the base preset at
      construction), as ``hammer tune`` starts. By default (``speed_action=False``) every strike
      runs at it (planned once: strikes start from the cached M2 trial) and the band penalty
      holds the force. With ``speed_action=True`` the speed is the action's sixth entry, a ratio
      in [0.8, 1.2] to the start speed, as in ``hammer tune``: a pulse that softens the hit can
      be paid for with speed (each strike then runs from rest, about 1.6x the cost).
    - **The action is a residual on the base preset** (P1): action 0 is P1's parameters and
      speed ratio 1, -1 and +1 the bounds of ``configs/tune.toml`` (the box ``hammer tune``
      searches), linearly on each side. A fresh policy starts at the analytic pulse.

    ## Action Space

    ``Box(-1, 1, (5,), float32)`` (``(6,)`` with ``speed_action=True``), clipped to [-1, 1]:

    | Num | Action | at -1 | at 0 | at +1 | Unit |
    |-----|--------|-------|------|-------|------|
    | 0 | ``alpha``: peak of the joint-7 pulse | 0 | P1: 10 | 12 | N m |
    | 1 | ``gamma``: sharpness of the pulse | 100 | P1: 420 | 1000 | 1/s |
    | 2 | ``T_margin``: the pulse peaks this long before ``T_h`` | -0.008 | P1: 0.002 | 0.008 | s |
    | 3 | ``beta``: peak lift-up force | 0 | P1: 60 | 80 | N |
    | 4 | ``zeta``: decay of the lift-up force | 20 | P1: 100 | 300 | 1/s |
    | 5 | strike speed / start speed (``speed_action=True`` only) | 0.8 | 1 | 1.2 | - |

    A wrong action (shape, NaN, inf) is a ``ValueError``, a complex, bool or string one a
    ``TypeError``, each saying what was expected and what was found.

    ## Observation Space

    As ``FR3HammerPulse-v1``: ``Box((13,), float32)``: the planned impact state of joints 2, 4,
    7, the target (observed), the planned tip velocity.

    ## Rewards

    With ``e = |F - F*| / F*`` the relative error of the peak force and ``b = band`` (default
    0.01: the +-1 % in which ``hammer tune``'s penalty is free, half its 2 % tolerance):

    .. math::

        r = -w_\tau \sum_{j \in J} \frac{\max_t |\tau_{J,j} - g_j|}{\tau_{\max,j}}
            - \lambda \max(0, e - b)

    - ``constraint="band"`` (default): ``lambda = target_weight`` (default 10), an exact
      penalty: outside the band a percent of force costs 0.1, about ten times what a percent
      of joint-7 torque gains, so the optimum holds the band.
    - ``constraint="lagrangian"``: ``lambda`` is the multiplier ``env.multiplier`` (initially
      ``target_weight``), which the trainer adapts by dual ascent on the band violation
      (``python -m hammer_gym.train``; ``set_multiplier``).
    - ``constraint="soft"``: ``b = 0`` and ``lambda = target_weight``: ``-v1``'s reward.

    ``info["reward_tau"]`` and ``info["reward_force"]`` are the two terms; they sum to the
    reward exactly. ``info["force_error"]`` is ``(F - F*) / F*``, ``info["in_band"]`` whether
    ``e <= b``.

    ## Starting State, Episode End

    As ``FR3HammerPulse-v1``: one step, ``terminated=True``, ``truncated=False``.

    ## Info

    ``FR3HammerPulse-v1``'s keys plus ``speed_m_s`` (the face speed struck), ``force_error``,
    ``in_band`` and ``multiplier``.

    ## Arguments

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``target_force_N`` | float | None | the held peak force (N); None: the base preset's |
    | ``speed_action`` | bool | False | the strike speed is the action's sixth entry |
    | ``constraint`` | str | "band" | "band", "lagrangian" or "soft" (above) |
    | ``band`` | float | 0.01 | free half-width of the relative force error |
    | ``target_weight`` | float | 10 | the penalty weight (the multiplier's start) |
    | ``preset`` | str | "P1" | the preset the residual is centred on |
    | ``model``, ``config_dir``, ``experiment`` | | | as ``FR3HammerPulse-v1`` |
    | ``reward_joints``, ``tau_weight``, ``sensor_noise`` | | | as ``FR3HammerPulse-v1`` |
    | ``randomize`` and its ranges | | | as ``FR3HammerPulse-v1`` |
    | ``replan_resets_plate`` | bool | False | v0/v1's bug (below), for their ids |

    ``target_force_N=None`` holds the base preset's own force (P1's, 1306.7 N on the default
    model: equal force to P1).

    ## Version History

    - v2: with ``randomize`` and ``speed_action``, the drawn plate's height and tilt reach the
      strike. In v0 and v1 a strike at its own speed was replanned with the load cell put back
      at the planned target, so only the stiffness varied (``replan_resets_plate=True`` keeps
      that for their ids). Without both options every strike is v1's, bit for bit (a test).
    - v1: on the model fitted with joint 4's own gear friction (``model="fitted"``, the CLI's
      default since 2026-12-18; ``FR3HammerPulse-v3``'s). Spaces, reward and defaults unchanged.
    - v0: initial version (``model="fitted_v2"`` since v1 was registered): the force held as a
      constraint, the strike planned at the target's speed, the action a residual on P1 over
      ``hammer tune``'s bounds (``T_margin`` may be negative), the band penalty (optionally the
      speed in the action, a Lagrangian multiplier); the default target P1's own force; on the
      model the CLI embedded then. The defaults were chosen against the alternatives measured in
      ``docs/python.md`` ("Equal force, learnable"). A new id rather than a new ``FR3HammerPulse``:
      the spaces, the reward and the default target differ from ``FR3HammerPulse``'s.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}  # noqa: RUF012

    def __init__(
        self,
        target_force_N: float | None = None,
        speed_action: bool = False,
        constraint: str = "band",
        band: float = 0.01,
        target_weight: float = 10.0,
        tau_weight: float = 1.0,
        reward_joints: Sequence[int] = (7,),
        preset: str = "P1",
        experiment: str = "exp2",
        model: str = "fitted",
        config_dir: str | os.PathLike[str] | None = None,
        sensor_noise: bool = False,
        randomize: bool = False,
        height_offset_m: float = 0.002,
        inclination_deg: float = 2.0,
        stiffness_scale_range: tuple[float, float] = (0.8, 1.25),
        replan_resets_plate: bool = False,
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        known = [
            "target_force_N", "speed_action", "constraint", "band", "target_weight",
            "tau_weight", "reward_joints", "preset", "experiment", "model", "config_dir",
            "sensor_noise", "randomize", "height_offset_m", "inclination_deg",
            "stiffness_scale_range", "replan_resets_plate", "render_mode",
        ]  # fmt: skip
        check_unknown("FR3HammerPulseHeld", unknown, known)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', found {render_mode!r}")
        if constraint not in CONSTRAINTS:
            raise ValueError(f"constraint: expected one of {CONSTRAINTS}, found {constraint!r}")
        if not isinstance(speed_action, (bool, np.bool_)):
            raise TypeError(f"speed_action: expected a bool, found {speed_action!r}")
        self._init_band(band, target_weight)
        self.render_mode = render_mode
        self.constraint = constraint
        if constraint == "soft":
            self.band = 0.0
        self.speed_action = bool(speed_action)
        options: dict[str, Any] = {
            "target_force_N": 1200.0 if target_force_N is None else target_force_N,
            "reward_joints": tuple(reward_joints),
            "tau_weight": tau_weight,
            "target_weight": 0.0,  # the force term is this class's
            "preset": preset,
            "experiment": experiment,
            "model": model,
            "config_dir": None if config_dir is None else os.fspath(config_dir),
            "sensor_noise": sensor_noise,
            "randomize": randomize,
            "height_offset_m": height_offset_m,
            "inclination_deg": inclination_deg,
            "stiffness_scale_range": stiffness_scale_range,
            "replan_resets_plate": replan_resets_plate,
        }
        # The base preset at the plan's speed (no noise, no randomization: cached) gives the
        # force the start speed is scaled by.
        probe = PulseEnvCore(options | {"sensor_noise": False, "randomize": False})
        self.base_speed_m_s = float(probe.base_speed_m_s)
        self.center = np.asarray(probe.base_values, dtype=np.float64)
        probe.reset(0)
        _, _, _, base_info = probe.strike(self.center)
        self.base_force_N = float(base_info["peak_force_N"])
        # Default: the base preset's own force (equal force to P1).
        self.target_force_N = self.base_force_N if target_force_N is None else float(target_force_N)
        self.start_speed_m_s = self.base_speed_m_s * (self.target_force_N / self.base_force_N)
        options["target_force_N"] = self.target_force_N
        if not self.speed_action:
            options["strike_speed_m_s"] = self.start_speed_m_s
        self._options = options
        self._probe = probe  # at the plan's own speed: writes preset files with their speed
        self._core = PulseEnvCore(options)
        dim = 6 if self.speed_action else 5
        self.action_shape: tuple[int] = (dim,)
        self.observation_space = spaces.Box(low=-_OBS_HIGH, high=_OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(low=-1.0, high=1.0, shape=(dim,), dtype=np.float32)

    # The physical values and speeds of a batch of actions (N, dim).
    def values_and_speeds(
        self, actions: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64] | None]:
        """Physical (alpha, gamma, t_margin, beta, zeta) (N, 5) and face speeds (N,) m/s of
        actions (N, 6), or None for the speeds with ``speed_action=False``."""
        values = _residual(actions[:, :5], self.center, PARAM_LOW, PARAM_HIGH)
        if not self.speed_action:
            return values, None
        ratio = _residual(actions[:, 5], 1.0, SPEED_RATIO[0], SPEED_RATIO[1])
        return values, self.start_speed_m_s * ratio

    def params_to_action(self, values: npt.ArrayLike, speed_m_s: float | None = None) -> ActType:
        """The action of physical values (alpha, gamma, t_margin, beta, zeta) and a speed."""
        v = np.asarray(values, dtype=np.float64)
        lo = np.where(v < self.center, self.center - PARAM_LOW, 1.0)
        hi = np.where(v >= self.center, PARAM_HIGH - self.center, 1.0)
        u = np.where(v < self.center, (v - self.center) / lo, (v - self.center) / hi)
        if self.speed_action:
            r = (speed_m_s or self.start_speed_m_s) / self.start_speed_m_s
            s = (r - 1.0) / (1.0 - SPEED_RATIO[0]) if r < 1 else (r - 1.0) / (SPEED_RATIO[1] - 1.0)
            u = np.append(u, s)
        return u.astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        episode_seed = begin_episode(self, seed, options)
        obs = self._core.reset(episode_seed)
        info = self._core.episode()
        return obs, dict(info) if info is not None else {}

    def strike(self, values: Any, speed_m_s: float | None) -> tuple[ObsType, float, dict[str, Any]]:
        """Runs the episode's strike with physical values and a speed; (obs, reward, info)."""
        obs, _, _, info = self._core.strike(np.asarray(values, dtype=np.float64), speed_m_s)
        reward_force, err, in_band = self.force_terms(info["peak_force_N"], self.target_force_N)
        info["reward_force"] = float(reward_force)
        info["force_error"] = float(err)
        info["in_band"] = bool(in_band)
        info["multiplier"] = self.multiplier
        return obs, float(info["reward_tau"] + info["reward_force"]), info

    def step(self, action: Any) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        a = check_actions(action, self.action_shape)
        values, speeds = self.values_and_speeds(a[None, :])
        speed = None if speeds is None else float(speeds[0])
        obs, reward, info = self.strike(values[0], speed)
        return obs, reward, True, False, info

    def preset_file(self, action: npt.ArrayLike, name: str = "learned", comment: str = "") -> str:
        """The controller of ``action`` as a ``controllers.toml`` with preset ``[name]`` (its
        speed included), for ``hammer compare``."""
        a = check_actions(action, self.action_shape)
        values, speeds = self.values_and_speeds(a[None, :])
        speed = self.start_speed_m_s if speeds is None else float(speeds[0])
        return self._probe.preset_file(values[0], speed, name, comment)
