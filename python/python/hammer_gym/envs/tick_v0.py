"""``hammer_gym/FR3Hammer-v0``: an extra joint-7 torque every 1 kHz control tick around impact."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from hammer_gym._core import TickEnvCore
from hammer_gym.envs._options import (
    SHARED_KEYS,
    check_no_reset_options,
    check_seed,
    check_unknown,
    draw_episode_seed,
    expand_shared_doc,
    task_options,
)
from hammer_gym.envs._render import SceneRender
from hammer_gym.envs._tick_options import TICK_KEYS

__all__ = ["TICK_KEYS", "FR3HammerEnv", "observation_bounds", "post_joint_count"]

ObsType = npt.NDArray[np.float32]
ActType = npt.NDArray[np.float32]

# Bounds of the observation entries (generous, finite), in the order of the table below.
_HIGH = np.array(
    [2 * np.pi] * 7 + [20.0] * 7 + [1000.0] * 7 + [1000.0] * 7 + [12.0, 2.0, 1.0e5, 12.0],
    dtype=np.float32,
)
_LOW = -_HIGH
_LOW[30] = 0.0  # the target is positive
_PRIV_HIGH = np.array([1.0e6, 10.0, 1.0, 90.0], dtype=np.float32)
_PRIV_LOW = np.array([-1.0e6, 0.0, -1.0, -90.0], dtype=np.float32)


def observation_bounds(privileged: bool, post_joints: int = 0) -> tuple[ObsType, ObsType]:
    """(low, high) of the observation Box, with ``post_joints`` joints acting after the switch
    (two entries each: the command and the extra torque, +-87 N m, joints 1-4's limit)."""
    post = np.full(2 * post_joints, 87.0, dtype=np.float32)
    low, high = [_LOW, -post], [_HIGH, post]
    if privileged:
        low.append(_PRIV_LOW)
        high.append(_PRIV_HIGH)
    return np.concatenate(low), np.concatenate(high)


def post_joint_count(action_joints: Sequence[int]) -> int:
    """The acting joints but 7 (those acting after the switch)."""
    return sum(1 for j in action_joints if j != 7)


class FR3HammerEnv(SceneRender, gym.Env[ObsType, ActType]):
    r"""One strike of a Franka FR3 with a hammer on a load cell, shaped tick by tick.

    ## Description

    The paper's controller (Ueda and Kikuuwe; preset B by default: the planned strike, the
    M2 -> M3 switch on the joint-7 external-torque estimate and the lift-up of Eq. 25, no pulse)
    swings the hammer onto the load cell in the Experiment 2 setting (``exp2``, geared joints,
    strike in -z at 0.65 m/s). In a window around the planned impact ``T_h`` the agent adds a
    torque on joint 7 every control tick (1 kHz): from ``window_before_s`` (40 ms) before ``T_h``
    through the contact until it has settled. This is the environment for learning the *shape*
    of the pre-impact pulse (the paper's Eq. 14 is one such shape, tried by
    ``FR3HammerPulse-v0``). ``reset`` simulates the approach (positioning, backswing and strike
    up to the window's start, GIL released) or, when nothing is drawn per episode (no
    randomization, sensor noise or target range), clones the cached state at the window's start
    (bit-identical).

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the extra joint-7 torque ``a * tau7_max_Nm`` (N m, without
    gravity, default +-12 N m), added to the controller's command. The sum goes through the
    robot's torque interface like any command: clipped to joint 7's 12 N m limit and rate
    limited to 1 N m per tick (libfranka's limiter). Actions outside [-1, 1] are clipped.

    With ``action_joints`` (default ``(7,)``) the action has one entry per acting joint, in
    that order: joint 7 as above over the whole window, every other joint ``a * post_tau_max_Nm``
    (default +-8.7 N m, a tenth of joints 1-4's limit) from the M2 -> M3 switch on, on top of
    Eq. (25)'s lift-up, through the same interface (``FR3HammerClosedLoop-v0``: ``(2, 4, 7)``).

    ## Observation Space

    ``Box((32,), float32)``, ``(36,)`` with ``privileged_obs``. By default only what the real
    robot knows at the tick: its joint measurements, its command, the plan's clock and the task.

    | Num | Observation | Min | Max | Frame | Type (Unit) |
    |-----|-------------|-----|-----|-------|-------------|
    | 0-6 | measured joint angles ``q`` (noisy with ``sensor_noise``) | -2 pi | 2 pi | joint | rad |
    | 7-13 | measured joint velocities ``qd`` | -20 | 20 | joint | rad/s |
    | 14-20 | measured torque minus gravity ``tau_J - g(q)``, last tick | -1e3 | 1e3 | joint | N m |
    | 21-27 | external-torque estimate ``tau_ext_hat_filtered`` | -1e3 | 1e3 | joint | N m |
    | 28 | joint-7 command after the torque interface (no gravity) | -12 | 12 | joint | N m |
    | 29 | time to the planned impact ``T_h - t`` | -2 | 2 | - | s |
    | 30 | the target: peak force (N) or impulse (N s) | 0 | 1e5 | load-cell normal | N or N s |
    | 31 | the agent's last extra joint-7 torque | -12 | 12 | joint | N m |
    | 32+ | per acting joint j but 7: ``tau_cmd{j}``, ``extra_tau{j}`` | -87 | 87 | joint | N m |
    | 32 | true load-cell force at the tick's end (privileged) | -1e6 | 1e6 | load-cell normal | N |
    | 33 | load-cell stiffness scale (privileged) | 0 | 10 | - | dimensionless |
    | 34 | load-cell height offset (privileged) | -1 | 1 | world z | m |
    | 35 | load-cell inclination offset (privileged) | -90 | 90 | about world x | deg |

    With ``action_joints`` other than 7 alone, two entries per acting joint j but 7 follow entry
    31 (the privileged ones move back by as many): its command after the torque interface and
    the agent's last extra torque on it (zero before the switch). Joint entries are in FR3 joint
    order 1-7; "joint" frames are the joint coordinates, the world
    frame is the FR3 base frame (z up).

    ## Rewards

    Per step ``r = reward_tau + reward_target`` (``reward_force`` or ``reward_impulse`` in
    ``info``), with ``P_j`` the running peak of ``|tau_J,j - g_j(q)|`` over M2 and M3:

    .. math::

        r_\tau = -w_\tau \sum_{j \in J} \frac{P_j(t) - P_j(t - 1\,\text{ms})}{\tau_{\max,j}},
        \qquad
        r_{\text{target}} = -w_{\text{target}} \frac{|X - X^*|}{X^*}
        \text{ in the last step, else } 0

    (``J = reward_joints``, each term times its ``reward_joint_weights`` entry (default 1);
    ``P_j`` over the reaction window instead, first contact + 50 ms, with
    ``peak_window="reaction"``; ``tau_max`` the FR3 torque limits 87/87/87/87/12/12/12 N m; ``X``
    the peak force or the delivered impulse, ``X^*`` the target; with ``target_band`` b > 0 the
    target term is ``-w_target max(0, |X - X^*| / X^* - b)``, ``FR3HammerPulseHeld-v0``'s
    band). Over an episode the torque terms sum to the growth of the peaks during the window:
    the return equals the one-step objective of ``FR3HammerPulse-v0`` up to the peaks reached
    before the window (a constant of the approach). The terms are in ``info`` and sum to the
    reward exactly.

    ## Starting State

    The approach with the controller alone, up to ``T_h - window_before_s``. With ``randomize``
    the actual load cell differs from the planned one per episode (height, inclination,
    stiffness; the plan does not know it); with ``sensor_noise`` the controller and the
    observation read noisy ``q``, ``qd``. All of it is drawn from ``reset(seed=...)``: seeding
    starts a stream of episode seeds, each later ``reset()`` takes the next one.

    ## Episode End

    ``terminated`` once the contact has settled: the delivered impulse is final (5 ms after the
    first contact tick) and ``settle_ticks`` (3) consecutive ticks were quiet (no fine physics
    steps, no load on the cell), or at ``T_h + max_after_s`` (0.1 s) at the latest (the task's
    horizon; the time to ``T_h`` is observed). The default episode is about 70 steps, at most
    ``max_steps`` (140). The env never truncates, and the registration sets no ``TimeLimit``.

    ## Info

    Every step: ``reward_tau``, ``reward_force`` (or ``reward_impulse``), ``tau7_extra_Nm``,
    ``t_s`` (time of the next tick); with ``action_joints`` other than ``(7,)`` also
    ``extra_tau_Nm`` (7 floats: the extra torques applied, zero on a joint before it acts).
    The last step adds the episode's figures ``peak_tau_Nm`` (7 floats, N m, over M2 and M3),
    ``peak_tau_reaction_Nm`` (over the reaction window, first contact + 50 ms),
    ``peak_force_N``, ``impulse_Ns``, ``contact_time_s``, ``t_switch_s`` (None
    if absent), ``episode_steps`` and ``physics_steps`` (the strike's physics work: ``flight``,
    ``coarse``, ``fine``, ``contact`` steps and ``fine_ticks``, approach included). ``reset``
    returns the episode's draw: ``seed`` (a ``numpy.uint64``: the episode seed is a full
    unsigned 64-bit number, which the int64 arrays Gymnasium's vector environments build for a
    Python int cannot hold; ``int(info["seed"])`` is the Python int, e.g. for ``json``),
    ``target_force_N`` (or ``target_impulse_Ns``), ``height_offset_m``, ``stiffness_scale``,
    ``inclination_offset_deg``, ``t_s``. Every value
    is a bool, int, float, numpy scalar, None, list or dict of them, so ``SyncVectorEnv`` and
    ``AsyncVectorEnv`` (and RLlib's env runners, which use them) collect the infos.

    ## Errors

    ``reset(seed=...)`` takes None or an int in [0, 2**64) (``TypeError`` for another type,
    ``ValueError`` out of range, naming ``seed``), and no ``options`` (``ValueError``). An
    action must hold one finite real number (a complex, bool or string action is a
    ``TypeError``). A step before ``reset`` or after ``terminated`` is a ``RuntimeError``.
    Options of the wrong type (a bool or complex for a float, a float such as 7.9 for a joint)
    are a ``TypeError``, values out of range a ``ValueError``, naming the option.

    ## Arguments

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    {shared}
    | ``window_before_s`` | float | 0.04 | the window starts this long before ``T_h`` (s) |
    | ``max_after_s`` | float | 0.1 | the episode ends this long after ``T_h`` at the latest (s) |
    | ``settle_ticks`` | int | 3 | quiet ticks after the contact that end the episode |
    | ``tau7_max_Nm`` | float | 12.0 | action +-1 maps to +-this joint-7 torque (N m, <= 12) |
    | ``action_joints`` | tuple[int, ...] | (7,) | joints acted on; all but 7 from the switch |
    | ``post_tau_max_Nm`` | float | 8.7 | action +-1: +-this on acting joints but 7 (N m) |
    | ``peak_window`` | str | "m2m3" | peaks ``reward_tau`` counts: "m2m3" or "reaction" |
    | ``reward_joint_weights`` | 7 floats | (1.0,) * 7 | per-joint weights of ``reward_tau`` |
    | ``target_band`` | float | 0.0 | free band of the target term (relative, <= 0.5) |
    | ``preset`` | str | "B" | the controller preset of ``configs/controllers.toml`` |
    | ``render_mode`` | str | None | None or ``"rgb_array"`` (320 x 240 side view) |

    ## Version History

    Every version, in place (their defaults keep the spaces, reward and dynamics bit for bit):
    the options ``action_joints``, ``post_tau_max_Nm``, ``peak_window``,
    ``reward_joint_weights`` and ``target_band`` (the closed loop after contact,
    ``FR3HammerClosedLoop-v0``'s), the final info ``peak_tau_reaction_Nm``.
    Both versions, changed in place (the dynamics, spaces and rewards are bit-identical, so no
    new version): ``info["seed"]`` is a ``numpy.uint64`` of the same value (was a Python int,
    which overflowed Gymnasium's vector environments); inputs that were silently misread are
    errors (a complex action, ``reward_joints=(7.9,)``, ``target_force_N=True``, a
    ``height_offset_m`` above 0.05 m, a ``seed`` outside [0, 2**64)). -v1 had not been
    released when it changed; v2 did not exist.

    {model_versions}
    - v0: initial version; the hammer rigid on link 7 on the stiff sensor (``model="stiff"``,
      ``configs/stiff``), which this class keeps as its default: ``hammer_gym/FR3Hammer-v0``
      keeps the earlier dynamics.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}  # noqa: RUF012 (Env's)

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
        window_before_s: float = 0.04,
        max_after_s: float = 0.1,
        settle_ticks: int = 3,
        tau7_max_Nm: float = 12.0,
        action_joints: Sequence[int] = (7,),
        post_tau_max_Nm: float = 8.7,
        peak_window: str = "m2m3",
        reward_joint_weights: Sequence[float] = (1.0,) * 7,
        target_band: float = 0.0,
        preset: str = "B",
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        check_unknown("FR3Hammer-v0", unknown, [*SHARED_KEYS, *TICK_KEYS, "preset", "render_mode"])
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
        options.update(
            window_before_s=window_before_s,
            max_after_s=max_after_s,
            settle_ticks=settle_ticks,
            tau7_max_Nm=tau7_max_Nm,
            action_joints=action_joints,
            post_tau_max_Nm=post_tau_max_Nm,
            peak_window=peak_window,
            reward_joint_weights=reward_joint_weights,
            target_band=target_band,
            preset=preset,
        )
        self._options = options
        self._core = TickEnvCore(options)
        low, high = observation_bounds(privileged_obs, post_joint_count(self._core.action_joints))
        self.observation_space = spaces.Box(low=low, high=high, dtype=np.float32)
        shape = (self._core.action_dim,)
        self.action_space = spaces.Box(low=-1.0, high=1.0, shape=shape, dtype=np.float32)

    @property
    def options(self) -> dict[str, Any]:
        """The options dict given to the core (a copy)."""
        return dict(self._options)

    @property
    def obs_names(self) -> list[str]:
        """Names of the observation entries, in order."""
        return self._core.obs_names

    @property
    def max_steps(self) -> int:
        """Most steps an episode can take (the window up to ``T_h + max_after_s``)."""
        return self._core.max_steps

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        seed = check_seed(seed)
        check_no_reset_options(options, "make")
        super().reset(seed=seed)
        if seed is not None:
            self._core.seed(seed)
        elif not self._core.seeded:
            self._core.seed(draw_episode_seed(self.np_random))
        obs = self._core.reset()
        info = self._core.episode()
        return obs, dict(info) if info is not None else {}

    def step(self, action: ActType) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, info = self._core.step(action)
        return obs, float(reward), bool(terminated), False, info

    def export_pulse(self, path: str | os.PathLike[str], name: str = "learned") -> Path:
        """Writes the extra joint-7 torques of the current (or just finished) episode as a
        controller preset: ``preset`` (this environment's) with ``pulse = { kind = "table",
        t0, dt, values }`` holding them, in a ``controllers.toml`` with the one table ``name``,
        written atomically. ``hammer compare PATH --presets B,P1`` then runs it open loop against
        the analytic pulses on the experiment's trials; on this episode's own load cell and seed
        it reproduces the episode bit for bit. Returns the path.

        Raises:
            RuntimeError: no episode yet, or one without a step.
            OSError: the file could not be written.
        """
        self._core.write_pulse_preset(path, name)
        return Path(path)


FR3HammerEnv.__doc__ = expand_shared_doc(FR3HammerEnv.__doc__)
