"""The Franka FR3 arm model, on numpy arrays.

Every function takes joint-space arguments as any array-like convertible to float64 of shape
``(7,)`` (a numpy array, a list, a tuple) and returns fresh float64 numpy arrays.

Conventions:

- SI units: m, rad, rad/s, rad/s^2, N m, kg m^2.
- The world frame is the FR3 base (link0) frame; gravity is (0, 0, -9.81) m/s^2 in it.
- The flange is the FR3 link8 frame (link7 moved 0.107 m along its z axis).
- The model is the bare arm of the embedded ``configs/fr3.toml`` (no hammer).

Errors: an argument of the wrong shape raises ``ValueError("q: expected shape (7,), found
(3,)")``; a NaN or infinity raises ``ValueError("q: expected finite values, found nan at index
2")``; an object numpy cannot convert to float64 keeps numpy's exception type.

Functions:

- :func:`forward_kinematics`: flange position (3,) and rotation (3, 3).
- :func:`jacobian`: world-aligned flange Jacobian (6, 7), rows [v; w].
- :func:`gravity`: g(q) (7,).
- :func:`coriolis`: C(q, qd) qd (7,).
- :func:`mass_matrix`: M(q) (7, 7).
- :func:`inverse_dynamics`: tau = M qdd + C qd + g (7,) (RNEA).
- :func:`forward_dynamics`: qdd (7,) computed by the rapier world (releases the GIL).
"""

from hammer_gym._core import (
    DOF,
    coriolis,
    forward_dynamics,
    forward_kinematics,
    gravity,
    inverse_dynamics,
    jacobian,
    mass_matrix,
)

__all__ = [
    "DOF",
    "coriolis",
    "forward_dynamics",
    "forward_kinematics",
    "gravity",
    "inverse_dynamics",
    "jacobian",
    "mass_matrix",
]
