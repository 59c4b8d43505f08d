"""``hammer_gym/FR3HammerPulseAdapt-v2``: one pulse per target, chosen after a probe strike."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from hammer_gym._core import ForceLoop, PulseEnvCore
from hammer_gym.envs._options import begin_episode, check_unknown
from hammer_gym.envs._render import SceneRender
from hammer_gym.envs.pulse_held import (
    PARAM_HIGH,
    PARAM_LOW,
    SPEED_RATIO,
    BandPenalty,
    _residual,
    check_actions,
)

__all__ = [
    "DISTRIBUTION",
    "FORCE_LOOP_STRIKES",
    "OBS_NAMES",
    "FR3HammerPulseAdaptEnv",
    "hold_force",
    "probe_obs",
]

ObsType = npt.NDArray[np.float32]
ActType = npt.NDArray[np.float32]

# The task distribution's defaults (issue 12's varying targets): the load cell's stiffness over
# a factor of 10 (its damping with the square root, the damping ratio kept), its height +-1 cm
# and its tilt +-15 deg about the planned (|tilt| 0-15 deg), the target force U(900, 1500) N.
DISTRIBUTION: dict[str, Any] = {
    "stiffness_scale_range": (0.3, 3.0),
    "height_offset_m": 0.01,
    "inclination_deg": 15.0,
    "target_force_range_N": (900.0, 1500.0),
}

# The observation: what the robot knows before its strike (scaled to order 1).
OBS_NAMES = (
    "target_force_kN",  # the target F* (kN)
    "probe_force_ratio",  # the probe's peak load-cell force / F*
    "probe_duration_ms",  # the probe's 5 ms impulse / its peak force (ms): the contact's width
    "probe_tau2",  # the probe's peak |tau_J - g| of joints 2, 4, 7 (N m) / 10
    "probe_tau4",
    "probe_tau7",
    "start_speed_ratio",  # the start speed / the plan's (= F* / the probe's force)
    "probe_contact_ms",  # the probe's first contact, ms after the plan's impact time T_h (v2)
)
_OBS_HIGH = np.array([10.0, 10.0, 100.0, 100.0, 100.0, 100.0, 10.0, 100.0], dtype=np.float32)


def probe_obs(
    target: npt.ArrayLike,
    force: npt.ArrayLike,
    impulse: npt.ArrayLike,
    peak_tau: npt.ArrayLike,
    contact_ms: npt.ArrayLike | None = None,
) -> npt.NDArray[np.float32]:
    """The observations (N, 8) of probes with peak forces ``force`` (N,), 5 ms impulses
    ``impulse`` (N,), peaks ``peak_tau`` (N, 7) and first contacts ``contact_ms`` (N,) ms after
    the plan's ``T_h`` at targets ``target`` (N,); (N, 7) without ``contact_ms`` (v0, v1). A
    probe without contact (force 0) reads as ratio 0, start ratio 1 and contact 0."""
    f = np.asarray(force, dtype=np.float64)
    t = np.asarray(target, dtype=np.float64)
    tau = np.asarray(peak_tau, dtype=np.float64)
    hit = f > 0.0
    safe = np.where(hit, f, 1.0)
    columns = [
        t / 1000.0,
        f / t,
        np.where(hit, 1000.0 * np.asarray(impulse, dtype=np.float64) / safe, 0.0),
        tau[:, 1] / 10.0,
        tau[:, 3] / 10.0,
        tau[:, 6] / 10.0,
        np.where(hit, t / safe, 1.0),
    ]
    if contact_ms is not None:
        columns.append(np.where(hit, np.asarray(contact_ms, dtype=np.float64), 0.0))
    high = _OBS_HIGH[: len(columns)]
    obs = np.stack(columns, axis=1)
    clipped: npt.NDArray[np.float32] = np.clip(obs, -high, high).astype(np.float32)
    return clipped


# The most strikes the robot's force loop spends on one target (v2's default action).
FORCE_LOOP_STRIKES: int = ForceLoop.ROBOT_STRIKES


def hold_force(
    strike: Callable[[npt.NDArray[np.float64]], npt.ArrayLike],
    start_speeds: npt.ArrayLike,
    targets: npt.ArrayLike,
    tolerance: float,
    max_strikes: int = FORCE_LOOP_STRIKES,
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """The robot's force loop on N targets at once (the Rust loop of
    :class:`hammer_gym._core.ForceLoop`, the rule ``hammer tune``'s draws use with their own
    constants): ``strike(speeds)`` strikes every target at its face speed (N,) m/s with the pulse
    held fixed and returns the peak forces (N,) N. The first strike at ``start_speeds``; then
    secant steps on each target's own strikes (the first step scaling the speed by target /
    force, each within a factor 1.5, in [0.05, 2] m/s; a miss 25 % faster) until the force is
    within ``tolerance`` of the target, at most ``max_strikes`` strikes. A target that is done is
    struck on with the others but no longer counts, so N targets struck together give what each
    struck alone gives. Returns, per target, the index of the strike nearest the target (the
    episode's strike), the strikes it spent, and the speed of each strike (max_strikes, N)."""
    speeds = np.asarray(start_speeds, dtype=np.float64)
    loop = ForceLoop(
        speeds.tolist(), np.asarray(targets, dtype=np.float64).tolist(), tolerance, max_strikes
    )
    while not loop.done:
        forces = np.asarray(strike(np.asarray(loop.speeds(), dtype=np.float64)), dtype=np.float64)
        loop.observe(forces.tolist())
    return (
        np.asarray(loop.chosen(), dtype=np.int64),
        np.asarray(loop.strikes(), dtype=np.int64),
        np.asarray(loop.tried(), dtype=np.float64).reshape(max_strikes, len(speeds)),
    )


class FR3HammerPulseAdaptEnv(SceneRender, BandPenalty, gym.Env[ObsType, ActType]):
    r"""One strike of the FR3 on a drawn target at a drawn force, after a probe strike.

    ## Description

    The paper's controller (experiment ``exp2``'s plan, the fitted model) on a task
    distribution (``DISTRIBUTION``): each episode draws the load cell's stiffness (a scale in
    [0.3, 3], a factor of 10), its height (+-1 cm) and its tilt (+-15 deg) against the planned
    plate, which the plan does not know, and the target peak force (U(900, 1500) N), which the
    policy is given. Before the policy's strike the robot strikes the target once with P1 at the
    plan's speed (the *probe*); the policy sees what the robot can know of it, then picks the
    pulse (Eq. 14) and the lift-up (Eq. 25); the robot's force loop sets the strike speed that
    delivers the target with them (below), so that every policy is judged at equal force.

    The policy sees only what the robot could know: the target force, and from the probe the
    load-cell force peak, its 5 ms impulse and the time of its first contact (the setup's load
    cell, as in the paper, and what a robot holding a force needs) and the robot's own
    joint-torque peaks ``|tau_J - g|`` of joints 2, 4 and 7 (its torque sensors). Never the
    stiffness, height or tilt themselves. The plan does not know the draw either: a plate 1 cm
    low meets the face ~20 ms after the planned impact ``T_h`` (at 0.5 m/s), and the pulse,
    timed against ``T_h``, then comes early unless the policy moves it.

    ## Action Space

    ``Box(-1, 1, (5,), float32)``: a residual on ``center`` (default P1's values) over ``hammer
    tune``'s box (``FR3HammerPulseHeld-v2``'s table: 0 is the centre, -1 and +1 the bounds;
    ``center`` may be the best fixed pulse of ``python -m hammer_gym.adapt``, so that a fresh
    policy starts there and learns what to change per target).

    **The force loop** (``force_loop=True``, v2): the robot strikes the target with the chosen
    pulse at the *start speed* (the plan's speed scaled by target / the probe's force, the rule
    ``hammer tune`` starts from), then at secant steps of the speed on its own strikes until the
    peak force is within ``band / 2`` (0.5 %) of the target, at most ``FORCE_LOOP_STRIKES`` (4)
    strikes (:func:`hold_force`; the baselines of ``python -m hammer_gym.adapt`` are struck the
    same way). The episode's strike is the one nearest the target. Each strike is replanned at
    its speed (from rest). ``force_loop=False`` (v0, v1): ``Box(-1, 1, (6,))``, action 5 the
    speed itself as a ratio in [0.8, 1.2] to the start speed (0: the start speed), one strike:
    the policy holds the force itself.

    ## Observation Space

    ``Box((8,), float32)`` (``OBS_NAMES``): target (kN), probe force / target, probe contact
    width (5 ms impulse / peak, ms), the probe's joint-2, 4 and 7 peaks / 10 N m, start speed /
    plan speed, the probe's first contact (ms after ``T_h``; the probe strikes at the plan's
    speed). ``(7,)`` in v0 and v1 (no contact time).

    ## Rewards

    As ``FR3HammerPulseHeld-v2``'s band: ``r = -sum_j peak_j / tau_max_j - lambda max(0, e -
    b)`` with ``e = |F - F*| / F*``, ``b = band`` (0.01) and ``lambda = target_weight`` (10), of
    the episode's strike (with the force loop the band term is zero but where 4 strikes did not
    reach the band).

    ## Starting State, Episode End

    One step: the probe runs at ``reset``, the policy's strike (the force loop's strikes) at
    ``step`` (``terminated=True``, ``truncated=False``). Episode ``seed`` draws the target as
    ``FR3HammerPulse``'s ``randomize`` and ``target_force_range_N`` do: the same seed, the same
    draw, for every controller (``python -m hammer_gym.adapt`` compares on them).

    ## Info

    At reset: the draw (``seed``, ``stiffness_scale``, ``height_offset_m``,
    ``inclination_offset_deg``, ``target_force_N``) and the probe's figures (``probe_*``).
    After the step: ``FR3HammerPulseHeld-v2``'s keys of the episode's strike, the draw, and
    ``strikes`` (the force loop's).

    ## Arguments

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``stiffness_scale_range`` | (float, float) | (0.3, 3.0) | the cell stiffness scale |
    | ``height_offset_m`` | float | 0.01 | half-width of the plate height offset (m) |
    | ``inclination_deg`` | float | 15 | half-width of the plate tilt offset (deg) |
    | ``target_force_range_N`` | (float, float) | (900, 1500) | the target force (N) |
    | ``center`` | 5 floats | None (P1) | the residual's centre (alpha, gamma, T_margin, |
    | | | | beta, zeta) |
    | ``band``, ``target_weight`` | float | 0.01, 10 | the band penalty |
    | ``reward_joints``, ``tau_weight`` | | (7,), 1 | the torque term |
    | ``model``, ``config_dir``, ``experiment`` | | "fitted", None, "exp2" | the model |
    | ``observe_contact_time`` | bool | True | the probe's contact time in the observation |
    | ``replan_resets_plate`` | bool | False | v0/v1's bug (below), for their ids |
    | ``force_loop`` | bool | True | the speed set by the force loop (False: in the action) |

    ## Version History

    - v2: the draw's plate height and tilt reach the strikes. In v0 and v1 every strike (probe
      and policy's: each is replanned at its own speed) met the *planned* plate: the
      replanning put the load cell back at the target, so only the stiffness and the target
      force varied (``replan_resets_plate=True`` keeps that for their ids). The probe's contact
      time joins the observation (``observe_contact_time``), the one signal of the height. The
      speed leaves the action: the robot's force loop sets it (``force_loop``), so that the
      reward ranks pulses at equal force (v1's policies spent their budget holding the force:
      measured in ``docs/python.md``).
    - v1: on the model fitted with joint 4's own gear friction (``model="fitted"``, the CLI's
      default since 2026-12-18). Spaces, reward and distribution unchanged.
    - v0: initial version (``model="fitted_v2"`` since v1 was registered).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}  # noqa: RUF012

    def __init__(
        self,
        stiffness_scale_range: tuple[float, float] = DISTRIBUTION["stiffness_scale_range"],
        height_offset_m: float = DISTRIBUTION["height_offset_m"],
        inclination_deg: float = DISTRIBUTION["inclination_deg"],
        target_force_range_N: tuple[float, float] = DISTRIBUTION["target_force_range_N"],
        center: Sequence[float] | None = None,
        band: float = 0.01,
        target_weight: float = 10.0,
        tau_weight: float = 1.0,
        reward_joints: tuple[int, ...] = (7,),
        experiment: str = "exp2",
        model: str = "fitted",
        config_dir: str | os.PathLike[str] | None = None,
        observe_contact_time: bool = True,
        replan_resets_plate: bool = False,
        force_loop: bool = True,
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        known = [
            "stiffness_scale_range", "height_offset_m", "inclination_deg",
            "target_force_range_N", "center", "band", "target_weight", "tau_weight",
            "reward_joints", "experiment", "model", "config_dir", "observe_contact_time",
            "replan_resets_plate", "force_loop", "render_mode",
        ]  # fmt: skip
        check_unknown("FR3HammerPulseAdapt", unknown, known)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', found {render_mode!r}")
        for name, flag in (
            ("observe_contact_time", observe_contact_time),
            ("replan_resets_plate", replan_resets_plate),
            ("force_loop", force_loop),
        ):
            if not isinstance(flag, (bool, np.bool_)):
                raise TypeError(f"{name}: expected a bool, found {flag!r}")
        self.observe_contact_time = bool(observe_contact_time)
        self.force_loop = bool(force_loop)
        self._init_band(band, target_weight)
        self.render_mode = render_mode
        self._options: dict[str, Any] = {
            "randomize": True,
            "stiffness_scale_range": tuple(stiffness_scale_range),
            "height_offset_m": height_offset_m,
            "inclination_deg": inclination_deg,
            "target_force_range_N": tuple(target_force_range_N),
            "reward_joints": tuple(reward_joints),
            "tau_weight": tau_weight,
            "target_weight": 0.0,  # the force term is this class's
            "preset": "P1",
            "experiment": experiment,
            "model": model,
            "replan_resets_plate": bool(replan_resets_plate),
        }
        if config_dir is not None:
            self._options["config_dir"] = os.fspath(config_dir)
        self._core = PulseEnvCore(self._options)
        # The probe is always P1; the residual's centre is P1 unless given.
        self.probe_values = np.asarray(self._core.base_values, dtype=np.float64)
        self.center = self.probe_values.copy()
        if center is not None:
            c = np.asarray(center, dtype=np.float64)
            if c.shape != (5,) or not np.all(np.isfinite(c)):
                raise ValueError(
                    f"center: expected 5 finite values (alpha, gamma, T_margin, beta, zeta), "
                    f"found {center!r}"
                )
            if np.any(c < PARAM_LOW) or np.any(c > PARAM_HIGH):
                raise ValueError(
                    f"center: expected values within hammer tune's bounds {PARAM_LOW.tolist()} "
                    f"- {PARAM_HIGH.tolist()}, found {c.tolist()}"
                )
            self.center = c
        self.plan_speed_m_s = float(self._core.base_speed_m_s)
        self.planned_impact_s = float(self._core.planned_impact_s)
        self.action_shape: tuple[int] = (5,) if self.force_loop else (6,)
        self.obs_names = OBS_NAMES if self.observe_contact_time else OBS_NAMES[:7]
        high = _OBS_HIGH[: len(self.obs_names)]
        self.observation_space = spaces.Box(low=-high, high=high, dtype=np.float32)
        self.action_space = spaces.Box(
            low=-1.0, high=1.0, shape=self.action_shape, dtype=np.float32
        )
        self._episode: dict[str, Any] | None = None
        self._ended = False

    def values_and_speeds(
        self, actions: npt.NDArray[np.float64], start_speeds: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Physical (alpha, gamma, t_margin, beta, zeta) (N, 5) and face speeds (N,) m/s of
        actions (N, 6) at start speeds (N,); with the force loop, actions (N, 5) and the start
        speeds (the loop's first strike)."""
        values = _residual(actions[:, :5], self.center, PARAM_LOW, PARAM_HIGH)
        start = np.asarray(start_speeds, dtype=np.float64)
        if self.force_loop:
            return values, start.copy()
        ratio = _residual(actions[:, 5], 1.0, SPEED_RATIO[0], SPEED_RATIO[1])
        return values, start * ratio

    def probe_obs(
        self,
        target: npt.ArrayLike,
        force: npt.ArrayLike,
        impulse: npt.ArrayLike,
        peak_tau: npt.ArrayLike,
        contact_time_s: npt.ArrayLike,
    ) -> npt.NDArray[np.float32]:
        """This version's observations (N, 8 or 7) of probes (:func:`probe_obs`) whose first
        contacts came at ``contact_time_s`` (N,) from the trial's start."""
        contact_ms = 1000.0 * (np.asarray(contact_time_s, dtype=np.float64) - self.planned_impact_s)
        return probe_obs(
            target, force, impulse, peak_tau, contact_ms if self.observe_contact_time else None
        )

    def start_speeds(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float64]:
        """The start speeds (m/s) of observations (N, 7): the plan's scaled by F* / probe."""
        ratio = np.asarray(obs, dtype=np.float64)[:, 6]
        return self.plan_speed_m_s * ratio

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        episode_seed = begin_episode(self, seed, options)
        self._core.reset(episode_seed)
        _, _, _, probe = self._core.strike(self.probe_values)
        self._core.reset(episode_seed)
        episode = self._core.episode()
        assert episode is not None  # reset above
        draw = dict(episode)
        obs = self.probe_obs(
            [draw["target_force_N"]],
            [probe["peak_force_N"]],
            [probe["impulse_Ns"]],
            [probe["peak_tau_Nm"]],
            [np.nan if probe["contact_time_s"] is None else probe["contact_time_s"]],
        )[0]
        self._obs = obs
        info = draw | {
            "probe_peak_force_N": float(probe["peak_force_N"]),
            "probe_impulse_Ns": float(probe["impulse_Ns"]),
            "probe_contact_time_s": probe["contact_time_s"],
            "probe_peak_tau_Nm": list(probe["peak_tau_Nm"]),
        }
        self._episode = info
        self._ended = False
        return obs.copy(), info

    def step(self, action: Any) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise RuntimeError("step() called before reset(): call reset() first")
        if self._ended:
            raise RuntimeError(
                "step() called after the episode ended (terminated=True; an episode is one "
                "strike): call reset()"
            )
        a = check_actions(action, self.action_shape)
        values, speeds = self.values_and_speeds(a[None, :], self.start_speeds(self._obs[None, :]))
        target = float(self._episode["target_force_N"])
        seed = int(self._episode["seed"])
        infos: list[dict[str, Any]] = []

        def strike(v: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
            self._core.reset(seed)
            infos.append(self._core.strike(values[0], float(v[0]))[3])
            return np.array([infos[-1]["peak_force_N"]])

        if self.force_loop:
            chosen, strikes, _ = hold_force(strike, speeds, [target], self.band / 2.0)
            info = infos[int(chosen[0])]
            info["strikes"] = int(strikes[0])
        else:
            strike(speeds)
            info = infos[0]
        self._ended = True
        reward_force, err, in_band = self.force_terms(info["peak_force_N"], target)
        info["reward_force"] = float(reward_force)
        info["force_error"] = float(err)
        info["in_band"] = bool(in_band)
        return self._obs.copy(), float(info["reward_tau"] + reward_force), True, False, info
