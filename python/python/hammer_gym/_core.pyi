"""Stubs of the compiled module hammer_gym._core (hand-written; checked by mypy.stubtest)."""

import os
from collections.abc import Callable, Sequence
from typing import Any, Final, TypeAlias

import numpy as np
import numpy.typing as npt
from typing_extensions import Self, final

from hammer_gym._types import StrikeSummary, TuneReport

__all__ = [
    "DOF",
    "TICK_KEYS",
    "ConfigError",
    "DrawsCore",
    "ForceLoop",
    "HammerError",
    "PulseEnvCore",
    "PulseVecCore",
    "SimulationError",
    "TickEnvCore",
    "TickVecCore",
    "TuneObjective",
    "calibrate",
    "coriolis",
    "experiment",
    "export_mjcf",
    "forward_dynamics",
    "forward_kinematics",
    "gravity",
    "inverse_dynamics",
    "jacobian",
    "mass_matrix",
    "simulate",
    "strike_plan",
    "tune",
]

_Array: TypeAlias = npt.NDArray[np.float64]
_Array32: TypeAlias = npt.NDArray[np.float32]

DOF: Final[int]
"""Number of arm joints (7)."""
TICK_KEYS: Final[tuple[str, ...]]
"""The keyword arguments only the tick environments take (besides the shared ones)."""

class HammerError(Exception):
    """Base class of the errors raised by the hammer-gym simulator."""

class ConfigError(HammerError):
    """A configuration file could not be parsed or holds an invalid value."""

    file: str
    """The file (``<embedded>/configs/NAME.toml`` for a built-in default)."""
    key: str
    """The dotted key path, e.g. ``head.mass``."""
    detail: str
    """What was expected and what was found."""

class SimulationError(HammerError):
    """The simulation diverged or the request is infeasible."""

def forward_kinematics(q: npt.ArrayLike) -> tuple[_Array, _Array]:
    """Flange (link8) pose in the world frame: (position (3,) in m, rotation (3, 3))."""

def jacobian(q: npt.ArrayLike) -> _Array:
    """World-aligned flange Jacobian (6, 7), rows [v; w]."""

def gravity(q: npt.ArrayLike) -> _Array:
    """Gravity torque g(q) (7,), N m."""

def coriolis(q: npt.ArrayLike, qd: npt.ArrayLike) -> _Array:
    """Coriolis and centrifugal torques C(q, qd) qd (7,), N m."""

def mass_matrix(q: npt.ArrayLike) -> _Array:
    """Joint-space mass matrix M(q) (7, 7), kg m^2."""

def inverse_dynamics(q: npt.ArrayLike, qd: npt.ArrayLike, qdd: npt.ArrayLike) -> _Array:
    """Joint torques tau = M qdd + C qd + g (7,), N m."""

def forward_dynamics(q: npt.ArrayLike, qd: npt.ArrayLike, tau: npt.ArrayLike) -> _Array:
    """Joint accelerations qdd (7,), rad/s^2, computed by the rapier world."""

def export_mjcf(config_dir: str | os.PathLike[str] | None = None, model: str | None = None) -> str:
    """The FR3, hammer and load cell of the configs as a MuJoCo scene (MJCF XML)."""

def strike_plan(
    config_dir: str | os.PathLike[str] | None = None, model: str | None = None
) -> dict[str, Any]:
    """The PD strike of ``hammer simulate`` at its control ticks, with its torque interface."""

def simulate(
    config_dir: str | os.PathLike[str] | None = None, fine_dt: float | None = None
) -> StrikeSummary:
    """Run the simple PD strike and return its summary."""

def tune(
    target_force: float | None = None,
    target_impulse: float | None = None,
    budget: int | None = None,
    seed: int | None = None,
    out: str | os.PathLike[str] | None = None,
    joints: dict[int, float] | None = None,
    config_dir: str | os.PathLike[str] | None = None,
    refine_iterations: int | None = None,
    resume: bool = False,
    evaluate_population: Callable[[list[list[float]]], Sequence[float]] | None = None,
) -> TuneReport:
    """Tune the controller for a target impact (``hammer tune``); return the report."""

@final
class TuneObjective:
    """The objective of ``tune()``'s search, for a worker (``hammer_gym.cluster``)."""

    def __new__(
        cls,
        target_force: float | None = None,
        target_impulse: float | None = None,
        joints: dict[int, float] | None = None,
        config_dir: str | os.PathLike[str] | None = None,
    ) -> Self: ...
    def objectives(self, points: Sequence[Sequence[float]]) -> list[float]:
        """The objective at each point of the search's unit box, in order."""

def calibrate(
    file: str | os.PathLike[str],
    config_dir: str | os.PathLike[str] | None = None,
    budget: int | None = None,
    out: str | os.PathLike[str] | None = None,
    resume: bool = False,
) -> dict[str, Any]:
    """Fit config keys to experiment figures (``hammer calibrate``); return the report."""

def experiment(
    name: str = "exp2",
    presets: Sequence[str] | None = None,
    controllers: Sequence[str | os.PathLike[str]] | None = None,
    config_dir: str | os.PathLike[str] | None = None,
    trials: int | None = None,
    seed: int | None = None,
    out: str | os.PathLike[str] | None = None,
    ablate: bool = False,
    franka_logs: bool = False,
) -> dict[str, Any]:
    """Run an experiment or comparison (``hammer experiment``/``compare``); return the summary."""

@final
class ForceLoop:
    """The robot's force loop on N targets struck together (``hammer_env::task::ForceLoop``)."""

    ROBOT_STRIKES: Final[int]
    def __new__(
        cls,
        start_speeds: Sequence[float],
        targets: Sequence[float],
        tolerance: float,
        max_strikes: int = ...,
    ) -> Self: ...
    @property
    def done(self) -> bool:
        """Whether every target's loop is done."""
    def speeds(self) -> list[float]:
        """The speeds of the next round (N, m/s)."""
    def observe(self, figures: Sequence[float]) -> None:
        """Takes the figures (N) struck at ``speeds()`` (not > 0: a miss)."""
    def chosen(self) -> list[int]:
        """Per target, the index of the strike nearest its target (0 if none hit)."""
    def strikes(self) -> list[int]:
        """Per target, the strikes its loop spent."""
    def tried(self) -> list[list[float]]:
        """The speeds of each round (max_strikes rows of N; NaN for rounds not struck)."""

@final
class DrawsCore:
    """The draws of a task distribution, one tuning problem each (the varying-target
    comparison's baselines, ``hammer_gym.adapt``); every method strikes at each draw's target
    force (the speed iterated, within 0.5 %) with the GIL released."""

    def __new__(cls, options: dict[str, Any], seeds: Sequence[int]) -> Self: ...
    def episodes(self) -> list[dict[str, Any]]:
        """The draws (seed, stiffness_scale, height_offset_m, inclination_offset_deg,
        target_force_N)."""
    def at_target(self, values: Sequence[float]) -> dict[str, Any]:
        """Every draw struck with the five values: peak_tau_Nm (N, 7), peak_force_N, speed_m_s,
        objective, feasible."""
    def at_target_each(self, values: Sequence[Sequence[float]]) -> dict[str, Any]:
        """As ``at_target`` with one row of values per draw."""
    def tune_fixed(
        self,
        start: Sequence[float],
        budget: int,
        seed: int,
        progress: Callable[[int, int, float], object] | None = None,
        evaluate_population: Callable[[int | None, list[list[float]]], Sequence[float]]
        | None = None,
    ) -> dict[str, Any]:
        """The single best fixed pulse over the draws (CMA-ES): ``at_target``'s keys plus
        values (1, 5) and evaluations."""
    def tune_each(
        self,
        start: Sequence[float],
        budget: int,
        seed: int,
        progress: Callable[[int, int, float], object] | None = None,
        evaluate_population: Callable[[int | None, list[list[float]]], Sequence[float]]
        | None = None,
    ) -> dict[str, Any]:
        """A pulse tuned per draw: ``at_target``'s keys plus values (N, 5) and evaluations."""
    def objectives(self, draw: int | None, points: Sequence[Sequence[float]]) -> list[float]:
        """The objective at each point (the unit box of the five values) for ``draw`` (None:
        the mean over the draws), in order: a cluster task's body."""

@final
class PulseVecCore:
    """N strikes of the pulse task in parallel (Rust core of ``FR3HammerPulseVectorEnv``)."""

    def __new__(cls, num_envs: int, options: dict[str, Any] | None = None) -> Self: ...
    @property
    def num_envs(self) -> int:
        """Number of environments."""
    @property
    def obs_dim(self) -> int:
        """Length of one environment's observation."""
    @property
    def caches_m2_start(self) -> bool:
        """Whether strikes start from the cached trial at the start of M2 (a fixed task)."""
    def reset(self, seeds: Sequence[int]) -> _Array32:
        """Starts environment i's episode with ``seeds[i]``; returns the observations (N, D)."""
    def step(
        self, actions: npt.ArrayLike, next_seeds: Sequence[int] | None = None
    ) -> tuple[_Array32, _Array, _Array, _Array, _Array, npt.NDArray[np.uint64]]:
        """Strikes every environment (actions (N, 5)) with the GIL released, then starts the
        next episodes: (obs (N, D), rewards (3, N): reward, reward_tau, reward_target,
        peak_tau_Nm (N, 7), figures (3, N): peak_force_N, impulse_Ns, contact_time_s (NaN without
        contact), params (N, 5), seeds (N,))."""
    def strike(
        self,
        values: npt.ArrayLike,
        speeds_m_s: Sequence[float] | None = None,
        next_seeds: Sequence[int] | None = None,
    ) -> tuple[_Array32, _Array, _Array, _Array, _Array, npt.NDArray[np.uint64]]:
        """As ``step`` with physical values (N, 5) and face speeds (N,) m/s."""
    @property
    def base_speed_m_s(self) -> float:
        """The plan's face speed at impact (m/s)."""
    def __getnewargs__(self) -> tuple[int, dict[str, Any]]: ...

@final
class PulseEnvCore:
    """The one-decision strike task (Rust core of ``FR3HammerPulse-v0``)."""

    def __new__(cls, options: dict[str, Any] | None = None) -> Self: ...
    @property
    def obs_dim(self) -> int:
        """Length of the observation (13, or 16 with privileged entries)."""
    @property
    def param_names(self) -> list[str]:
        """Names of the decision variables, in the action's order."""
    @property
    def param_low(self) -> _Array:
        """Lower bounds of the decision variables (SI units)."""
    @property
    def param_high(self) -> _Array:
        """Upper bounds of the decision variables (SI units)."""
    def reset(self, seed: int) -> _Array32:
        """Starts episode ``seed`` (an int in [0, 2**64)) and returns its observation."""
    def episode(self) -> dict[str, Any] | None:
        """The episode drawn at the last reset, or None before the first reset."""
    def action_to_params(self, action: npt.ArrayLike) -> _Array:
        """The physical parameters of ``action`` (alpha, gamma, t_margin, beta, zeta)."""
    def step(self, action: npt.ArrayLike) -> tuple[_Array32, float, bool, dict[str, Any]]:
        """Runs the strike of ``action`` (5,): (obs, reward, terminated, info); once per reset."""
    @property
    def base_values(self) -> _Array:
        """The base preset's (alpha, gamma, t_margin, beta, zeta), SI units."""
    @property
    def base_speed_m_s(self) -> float:
        """The plan's face speed at impact (m/s)."""
    @property
    def planned_impact_s(self) -> float:
        """The plan's impact time ``T_h`` from the trial's start (s)."""
    def strike(
        self, values: npt.ArrayLike, speed_m_s: float | None = None
    ) -> tuple[_Array32, float, bool, dict[str, Any]]:
        """The strike of physical values (5,) at a face speed: (obs, reward, terminated, info)."""
    def preset_file(
        self,
        values: npt.ArrayLike,
        speed_m_s: float | None = None,
        name: str = "learned",
        comment: str = "",
    ) -> str:
        """The controller of ``values`` and ``speed_m_s`` as a controllers.toml preset."""
    def render_points(self) -> _Array:
        """Points to draw the scene at the planned impact posture (14, 3), m, world."""
    def __getnewargs__(self) -> tuple[dict[str, Any]]: ...
    def __getstate__(self) -> tuple[int | None, bool]: ...
    def __setstate__(self, state: tuple[int | None, bool]) -> None: ...

_TickState: TypeAlias = tuple[int, int, bool, tuple[int, list[float]] | None]

@final
class TickEnvCore:
    """The per-tick strike task, one episode (Rust core of ``FR3Hammer-v0``)."""

    def __new__(cls, options: dict[str, Any] | None = None) -> Self: ...
    @property
    def obs_dim(self) -> int:
        """Length of the observation (32, +2 per acting joint but 7, +4 privileged entries)."""
    @property
    def obs_names(self) -> list[str]:
        """Names of the observation entries, in order."""
    @property
    def action_dim(self) -> int:
        """Length of the action: one entry per acting joint."""
    @property
    def action_joints(self) -> list[int]:
        """The joints the agent acts on (1-based), in action order."""
    @property
    def post_tau_max_nm(self) -> float:
        """Action +-1 maps to this extra torque on every acting joint but 7 (N m)."""
    @property
    def max_steps(self) -> int:
        """Most steps an episode can take."""
    @property
    def tau7_max_nm(self) -> float:
        """Action +-1 maps to this extra joint-7 torque (N m)."""
    @property
    def target_kind(self) -> str:
        """``"force"`` or ``"impulse"``."""
    @property
    def seeded(self) -> bool:
        """Whether the environment has been seeded."""
    def seed(self, seed: int) -> None:
        """Seeds the stream of episode seeds (an int in [0, 2**64))."""
    def reset(self) -> _Array32:
        """Starts the next episode (simulating the approach) and returns its observation."""
    def episode(self) -> dict[str, Any] | None:
        """The episode drawn at the last reset, or None before the first reset."""
    def step(self, action: npt.ArrayLike) -> tuple[_Array32, float, bool, dict[str, Any]]:
        """One control tick with the extra torques of ``action`` (A,), one per acting joint."""
    def render_points(self) -> _Array:
        """Points to draw the scene (14, 3), m, world."""
    def write_pulse_preset(self, path: str | os.PathLike[str], name: str = "learned") -> None:
        """Writes the episode's extra joint-7 torques as controller preset ``name`` to ``path``."""
    def __getnewargs__(self) -> tuple[dict[str, Any]]: ...
    def __getstate__(self) -> _TickState: ...
    def __setstate__(self, state: _TickState) -> None: ...

_VecFinal: TypeAlias = tuple[_Array32, _Array, _Array, npt.NDArray[np.uint64]]
_VecStep: TypeAlias = tuple[_Array32, _Array, npt.NDArray[np.bool_], _VecFinal | None]
_VecSlotState: TypeAlias = tuple[int, int, int, list[float]]

@final
class TickVecCore:
    """N per-tick strike episodes stepped in parallel (rayon, GIL released)."""

    def __new__(
        cls, num_envs: int, options: dict[str, Any] | None = None, autoreset: str = "next_step"
    ) -> Self: ...
    @property
    def num_envs(self) -> int:
        """Number of environments."""
    @property
    def action_dim(self) -> int:
        """Length of one environment's action (one entry per acting joint)."""
    @property
    def action_joints(self) -> list[int]:
        """The joints the agent acts on (1-based), in action order."""
    @property
    def obs_dim(self) -> int:
        """Length of one environment's observation."""
    @property
    def target_kind(self) -> str:
        """``"force"`` or ``"impulse"``."""
    def reset(self, seeds: list[int] | None = None) -> _Array32:
        """Resets every environment (seeds in [0, 2**64)); returns the observations (N, D)."""
    def step(self, actions: npt.ArrayLike) -> _VecStep:
        """Steps every environment: (obs (N, D), rewards (3, N): reward, reward_tau,
        reward_target; flags (2, N): terminated, reset; None or (final_obs, peak_tau_Nm (N, 7),
        figures (2, N): peak_force_N, impulse_Ns; episode_steps))."""
    def state(self) -> list[_VecSlotState]:
        """Every environment's (seed_base, seeds_drawn, episode_seed, actions since its reset);
        RuntimeError before the first reset."""
    def restore(self, state: Sequence[_VecSlotState]) -> _Array32:
        """Restores :meth:`state`'s ``state``, each episode replayed from its seed through its
        actions; returns the observations (N, D). ValueError naming the entry if it is not a
        state of this batch (the batch is then unchanged)."""
    def __getnewargs__(self) -> tuple[int, dict[str, Any], str]: ...
    def __getstate__(self) -> list[tuple[int, int]]: ...
    def __setstate__(self, state: list[tuple[int, int]]) -> None: ...
