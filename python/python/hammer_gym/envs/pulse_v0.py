"""``hammer_gym/FR3HammerPulse-v0``: choose the paper's controller parameters for one strike."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from hammer_gym._core import PulseEnvCore
from hammer_gym.envs._options import (
    SHARED_KEYS,
    begin_episode,
    check_unknown,
    expand_shared_doc,
    task_options,
)
from hammer_gym.envs._render import SceneRender

__all__ = ["FR3HammerPulseEnv"]

ObsType = npt.NDArray[np.float32]
ActType = npt.NDArray[np.float32]

# Bounds of the observation entries (generous, finite): q_t (rad), qd_t (rad/s), target force (N),
# v_t (m/s, rad/s), and the privileged height offset (m) and stiffness scale.
_OBS_HIGH = np.array([2 * np.pi] * 3 + [10.0] * 3 + [1.0e5] + [10.0] * 6, dtype=np.float32)
_PRIV_LOW = np.array([-1.0, 0.0, -90.0], dtype=np.float32)
_PRIV_HIGH = np.array([1.0, 10.0, 90.0], dtype=np.float32)


class FR3HammerPulseEnv(SceneRender, gym.Env[ObsType, ActType]):
    r"""One strike of a Franka FR3 with a hammer on a load cell, one decision per episode.

    ## Description

    The paper's controller (Ueda and Kikuuwe; ``hammer_env::controller``) swings the hammer from
    a planned initial posture through the planned impact state ``(q_t, qd_t)`` onto the load
    cell: M1 positioning, M2 the strike along the quintic plan with a feedforward pulse on joint
    7 (Eq. 14), M3 after contact the lift-up force (Eq. 25). The plan, timing and target are those
    of experiment ``exp2`` (``configs/experiments/exp2.toml``, geared joints) and the other
    controller settings are those of preset P1. Before the strike the agent chooses the five
    parameters of the pulse and the lift-up; ``step`` then runs the whole strike (1.15 s of
    simulated time at 1 kHz, about 40 ms of wall time, GIL released) and the episode ends. The
    aim is to deliver a target peak force with a small joint-torque peak at the counted joints
    (default joint 7), the peak of ``|tau_J - g(q)|`` over M2 and M3 measured by the joint torque
    sensors.

    ## Action Space

    ``Box(-1, 1, (5,), float32)``. Each entry is clipped to [-1, 1] and mapped affinely onto its
    bounds (-1 to the lower, +1 to the upper bound).

    | Num | Action | Min | Max | Type (Unit) |
    |-----|--------|-----|-----|-------------|
    | 0 | ``alpha``: peak of the joint-7 pulse (Eq. 14) | 0 | 12 | torque (N m) |
    | 1 | ``gamma``: sharpness of the pulse (Eq. 14) | 100 | 1000 | rate (1/s) |
    | 2 | ``T_margin``: the pulse peaks this long before ``T_h`` | 0 | 0.008 | time (s) |
    | 3 | ``beta``: peak lift-up force at the face (Eq. 25) | 0 | 80 | force (N) |
    | 4 | ``zeta``: decay of the lift-up force (Eq. 25) | 20 | 300 | rate (1/s) |

    The preset P1 is ``(10, 420, 0.002, 60, 100)``.

    ## Observation Space

    ``Box((13,), float32)`` (``(16,)`` with ``privileged_obs``): what the real robot knows before
    the strike: the planned impact state of joints 2, 4, 7 (FR3 joint coordinates), the target and
    the planned tip velocity in the world (FR3 base) frame. Only the target varies between
    episodes (with a target range), and the load cell with ``privileged_obs``.

    | Num | Observation | Min | Max | Frame | Type (Unit) |
    |-----|-------------|-----|-----|-------|-------------|
    | 0-2 | planned impact angle ``q_t`` of joints 2, 4, 7 | -2 pi | 2 pi | joint | angle (rad) |
    | 3-5 | planned impact velocity ``qd_t`` of joints 2, 4, 7 | -10 | 10 | joint | rad/s |
    | 6 | the target: peak force (N) or impulse (N s) | -1e5 | 1e5 | load cell normal | N or N s |
    | 7-9 | planned tip velocity ``v_t`` (linear) | -10 | 10 | world | m/s |
    | 10-12 | planned tip velocity ``v_t`` (angular) | -10 | 10 | world | rad/s |
    | 13 | load-cell height offset (privileged only) | -1 | 1 | world z | length (m) |
    | 14 | load-cell stiffness scale (privileged only) | 0 | 10 | - | dimensionless |
    | 15 | load-cell inclination offset (privileged only) | -90 | 90 | about x | angle (deg) |

    ## Rewards

    .. math::

        r = -w_\tau \sum_{j \in J} \frac{\max_t |\tau_{J,j} - g_j(q)|}{\tau_{\max,j}}
            - w_{\text{target}} \frac{|X - X^*|}{X^*}

    with ``J = reward_joints``, ``tau_max`` the FR3 torque limits (87 N m for joints 1-4, 12 N m
    for 5-7), the maximum over M2 and M3, ``X`` the peak force (or, with an impulse target, the
    delivered impulse) and ``X^*`` the target. ``info["reward_tau"]`` and
    ``info["reward_force"]`` (``reward_impulse``) are the two terms with their signs; they sum to
    the reward exactly.

    ## Starting State

    The arm rests at the planned initial posture ``q_ini``. With ``randomize`` the actual load
    cell differs from the planned one per episode: its height by ``U(-2, 2)`` mm, its
    inclination by ``U(-2, 2)`` deg and its spring stiffness by a factor ``U(0.8, 1.25)``
    (damping ratio kept). With ``sensor_noise`` the controller reads q and qd with the Gaussian
    noise of the experiment file (2e-5 rad, 1e-3 rad/s). With a target range the target is drawn
    per episode (and observed). All of it is drawn from ``reset(seed=...)``.

    ## Episode End

    Every episode is one step: ``terminated`` is True after the strike and ``truncated`` is
    False (the strike's end is a true terminal state: nothing follows it to bootstrap from).
    The registration sets no ``max_episode_steps``, so ``gymnasium.make`` adds no
    ``TimeLimit`` that would mark the step truncated too. A further ``step`` raises
    ``RuntimeError`` until ``reset``.

    ## Info

    ``reward_tau``, ``reward_force`` (or ``reward_impulse``); ``peak_tau_Nm`` (list of 7, N m),
    ``peak_force_N``, ``impulse_Ns`` (load-cell impulse over 5 ms from the first contact tick),
    ``contact_time_s`` and ``t_switch_s`` (None if absent); the physical parameters
    ``alpha_Nm``, ``gamma_per_s``, ``t_margin_s``, ``beta_N``, ``zeta_per_s``; the episode's
    ``seed`` (an int in [0, 2**63), drawn from ``np_random``), ``target_force_N`` (or
    ``target_impulse_Ns``), ``height_offset_m``, ``stiffness_scale``,
    ``inclination_offset_deg``. ``reset`` returns the episode's draw (the last five). Every
    value fits the arrays Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv`` build.

    ## Errors

    ``reset(seed=...)`` takes None or an int in [0, 2**64) (``TypeError`` for another type,
    ``ValueError`` out of range, naming ``seed``), and no ``options`` (``ValueError``, as
    ``FR3Hammer-v0``). An action must hold five finite real numbers (a complex, bool or
    string action is a ``TypeError``). A step before ``reset`` or after the strike is a
    ``RuntimeError``. Options of the wrong type are a ``TypeError``, values out of range a
    ``ValueError``, naming the option.

    ## Arguments

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    {shared}
    | ``preset`` | str | "P1" | the preset of ``configs/controllers.toml`` the rest comes from |
    | ``render_mode`` | str | None | None or ``"rgb_array"`` (the planned impact posture) |

    ## Version History

    Both versions, changed in place (the strike, spaces and rewards are bit-identical, so no
    new version): the registration has no ``max_episode_steps=1`` any more, so through
    ``gymnasium.make`` the strike's end is ``terminated=True, truncated=False`` (was both
    True: a learner bootstrapping on ``truncated`` bootstrapped past the terminal state;
    SB3's ``TimeLimit.truncated`` was and is False); a second ``step`` raises (re-simulated
    the strike), ``reset(options=...)`` raises (ignored them); inputs that were silently
    misread are errors (a complex action, ``reward_joints=(7.9,)``, ``target_force_N=True``,
    a ``height_offset_m`` above 0.05 m, a ``seed`` outside [0, 2**64)). -v1 had not been
    released when it changed; v2 did not exist.

    {model_versions}
    - v0: initial version; the hammer rigid on link 7 on the stiff sensor (``model="stiff"``,
      ``configs/stiff``), which this class keeps as its default.
      ``hammer_gym/FR3HammerPulse-v0`` keeps the earlier dynamics.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}  # noqa: RUF012 (an instance variable of Env)

    def __init__(
        self,
        target_force_N: float | None = None,
        target_impulse_Ns: float | None = None,
        target_force_range_N: tuple[float, float] | None = None,
        target_impulse_range_Ns: tuple[float, float] | None = None,
        strike_speed_m_s: float | None = None,
        reward_joints: Sequence[int] = (7,),
        tau_weight: float = 1.0,
        target_weight: float = 1.0,
        randomize: bool = False,
        height_offset_m: float = 0.002,
        inclination_deg: float = 2.0,
        stiffness_scale_range: tuple[float, float] = (0.8, 1.25),
        sensor_noise: bool = False,
        privileged_obs: bool = False,
        experiment: str = "exp2",
        config_dir: str | os.PathLike[str] | None = None,
        model: str = "stiff",
        preset: str = "P1",
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        check_unknown("FR3HammerPulse-v0", unknown, [*SHARED_KEYS, "preset", "render_mode"])
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', found {render_mode!r}")
        self.render_mode = render_mode
        options = task_options(
            target_force_N=target_force_N,
            target_impulse_Ns=target_impulse_Ns,
            target_force_range_N=target_force_range_N,
            target_impulse_range_Ns=target_impulse_range_Ns,
            strike_speed_m_s=strike_speed_m_s,
            reward_joints=reward_joints,
            tau_weight=tau_weight,
            target_weight=target_weight,
            randomize=randomize,
            height_offset_m=height_offset_m,
            inclination_deg=inclination_deg,
            stiffness_scale_range=stiffness_scale_range,
            sensor_noise=sensor_noise,
            privileged_obs=privileged_obs,
            experiment=experiment,
            config_dir=config_dir,
            model=model,
        )
        options["preset"] = preset
        self._core = PulseEnvCore(options)
        high = _OBS_HIGH
        low = -_OBS_HIGH
        if privileged_obs:
            low = np.concatenate([low, _PRIV_LOW])
            high = np.concatenate([high, _PRIV_HIGH])
        self.observation_space = spaces.Box(low=low, high=high, dtype=np.float32)
        self.action_space = spaces.Box(low=-1.0, high=1.0, shape=(5,), dtype=np.float32)

    @property
    def param_low(self) -> npt.NDArray[np.float64]:
        """Lower bounds of (alpha N m, gamma 1/s, T_margin s, beta N, zeta 1/s)."""
        return self._core.param_low

    @property
    def param_high(self) -> npt.NDArray[np.float64]:
        """Upper bounds of (alpha N m, gamma 1/s, T_margin s, beta N, zeta 1/s)."""
        return self._core.param_high

    def params_to_action(self, params: npt.ArrayLike) -> ActType:
        """The action of physical parameters (alpha, gamma, T_margin, beta, zeta), SI units."""
        p = np.asarray(params, dtype=np.float64)
        lo, hi = self.param_low, self.param_high
        return (2.0 * (p - lo) / (hi - lo) - 1.0).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        episode_seed = begin_episode(self, seed, options)
        obs = self._core.reset(episode_seed)
        info = self._core.episode()
        return obs, dict(info) if info is not None else {}

    def step(self, action: ActType) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, info = self._core.step(action)
        return obs, float(reward), bool(terminated), False, info


FR3HammerPulseEnv.__doc__ = expand_shared_doc(FR3HammerPulseEnv.__doc__)
