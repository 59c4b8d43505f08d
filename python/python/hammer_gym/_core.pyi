"""Stubs of the compiled module hammer_gym._core (hand-written; checked by mypy.stubtest)."""

import os
from typing import Any, Final, TypeAlias

import numpy as np
import numpy.typing as npt
from typing_extensions import Self, final

from hammer_gym._types import StrikeSummary, TuneReport

__all__ = [
    "DOF",
    "ConfigError",
    "HammerError",
    "PulseEnvCore",
    "SimulationError",
    "coriolis",
    "forward_dynamics",
    "forward_kinematics",
    "gravity",
    "inverse_dynamics",
    "jacobian",
    "mass_matrix",
    "simulate",
    "tune",
]

_Array: TypeAlias = npt.NDArray[np.float64]
_Array32: TypeAlias = npt.NDArray[np.float32]

DOF: Final[int]
"""Number of arm joints (7)."""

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
) -> TuneReport:
    """Tune the controller for a target impact (``hammer tune``); return the report."""

@final
class PulseEnvCore:
    """The one-decision strike task (Rust core of ``FR3HammerPulse-v0``)."""

    def __new__(
        cls,
        target_force_n: float = 1200.0,
        target_force_range_n: tuple[float, float] | None = None,
        reward_joints: list[int] = ...,
        w_tau: float = 1.0,
        w_force: float = 1.0,
        randomize: bool = False,
        sensor_noise: bool = False,
        privileged_obs: bool = False,
    ) -> Self: ...
    @property
    def obs_dim(self) -> int:
        """Length of the observation (13, or 15 with privileged entries)."""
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
        """Starts episode ``seed`` and returns its observation."""
    def episode(self) -> dict[str, Any] | None:
        """The episode drawn at the last reset, or None before the first reset."""
    def action_to_params(self, action: npt.ArrayLike) -> _Array:
        """The physical parameters of ``action`` (alpha, gamma, t_margin, beta, zeta)."""
    def step(self, action: npt.ArrayLike) -> tuple[_Array32, float, bool, dict[str, Any]]:
        """Runs the strike of ``action`` (5,): (obs, reward, terminated, info)."""
    def __getnewargs__(
        self,
    ) -> tuple[float, tuple[float, float] | None, list[int], float, float, bool, bool, bool]: ...
    def __getstate__(self) -> int | None: ...
    def __setstate__(self, state: int | None) -> None: ...
