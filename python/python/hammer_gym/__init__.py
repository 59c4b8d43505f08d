"""hammer-gym: robotic hammering with a Franka FR3.

The simulator is written in Rust (crate ``hammer-env``, on rapier); this package binds it.

- :mod:`hammer_gym.fr3`: the FR3 model on numpy arrays (kinematics, Jacobian, dynamics).
- :func:`simulate`: the simple PD strike of ``hammer simulate``, returning a
  :class:`StrikeSummary` dict.
- Exceptions: :class:`HammerError` and its subclasses :class:`ConfigError` (a malformed config
  file; the message names the file and the key) and :class:`SimulationError` (a diverged or
  infeasible simulation). Wrong shapes and non-finite inputs raise :class:`ValueError`.

Units are SI throughout (m, rad, s, N, N m, kg).
"""

from hammer_gym import fr3
from hammer_gym._core import ConfigError, HammerError, SimulationError, simulate
from hammer_gym._types import StrikeSummary

__all__ = [
    "ConfigError",
    "HammerError",
    "SimulationError",
    "StrikeSummary",
    "fr3",
    "simulate",
]
