"""hammer_gym.fr3 against env/tests/data/reference_dynamics.json (Pinocchio RNEA/CRBA).

Tolerances as the Rust test: poses, Jacobian and mass matrix 1e-9, torques 1e-7 N m.
"""

from typing import Any

import numpy as np
import pytest

from hammer_gym import fr3

POSE_TOL = 1e-9
TORQUE_TOL = 1e-7


def test_forward_kinematics(case: dict[str, Any]) -> None:
    position, rotation = fr3.forward_kinematics(case["q"])
    assert position.shape == (3,)
    assert rotation.shape == (3, 3)
    assert position.dtype == np.float64
    np.testing.assert_allclose(position, case["flange_pos"], rtol=0, atol=POSE_TOL)
    np.testing.assert_allclose(rotation, case["flange_rot"], rtol=0, atol=POSE_TOL)


def test_rotation_maps_flange_to_world(case: dict[str, Any]) -> None:
    """p_world = R p_flange + pos: the flange origin maps to pos, R is a proper rotation."""
    position, rotation = fr3.forward_kinematics(case["q"])
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-12)
    # The flange frame is link7 moved 0.107 m along its z axis.
    link7 = case["link_frames"]["fr3_link7"]
    np.testing.assert_allclose(
        np.asarray(link7["rot"]) @ [0.0, 0.0, 0.107] + link7["pos"], position, atol=POSE_TOL
    )


def test_jacobian(case: dict[str, Any]) -> None:
    j = fr3.jacobian(case["q"])
    assert j.shape == (6, 7)
    np.testing.assert_allclose(j, case["jacobian_flange"], rtol=0, atol=POSE_TOL)


def test_jacobian_matches_finite_differences() -> None:
    """The top rows are d(position)/dq in world axes."""
    q = np.array([0.3, -0.5, 0.2, -2.1, 0.4, 1.7, -0.6])
    j = fr3.jacobian(q)
    h = 1e-6
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = h
        dp = (fr3.forward_kinematics(q + dq)[0] - fr3.forward_kinematics(q - dq)[0]) / (2 * h)
        np.testing.assert_allclose(j[:3, k], dp, atol=1e-8)


def test_gravity(case: dict[str, Any]) -> None:
    g = fr3.gravity(case["q"])
    assert g.shape == (7,)
    np.testing.assert_allclose(g, case["gravity_torque"], rtol=0, atol=TORQUE_TOL)


def test_coriolis(case: dict[str, Any]) -> None:
    c = fr3.coriolis(case["q"], case["qd"])
    assert c.shape == (7,)
    np.testing.assert_allclose(c, case["coriolis_centrifugal"], rtol=0, atol=TORQUE_TOL)


def test_mass_matrix(case: dict[str, Any]) -> None:
    m = fr3.mass_matrix(case["q"])
    assert m.shape == (7, 7)
    np.testing.assert_allclose(m, case["mass_matrix"], rtol=0, atol=POSE_TOL)
    np.testing.assert_allclose(m, m.T, atol=1e-12)


def test_inverse_dynamics(case: dict[str, Any]) -> None:
    tau = fr3.inverse_dynamics(case["q"], case["qd"], case["qdd"])
    assert tau.shape == (7,)
    np.testing.assert_allclose(tau, case["inverse_dynamics_torque"], rtol=0, atol=TORQUE_TOL)


def test_inverse_dynamics_is_m_qdd_plus_c_plus_g(case: dict[str, Any]) -> None:
    q, qd, qdd = (np.asarray(case[k]) for k in ("q", "qd", "qdd"))
    want = fr3.mass_matrix(q) @ qdd + fr3.coriolis(q, qd) + fr3.gravity(q)
    np.testing.assert_allclose(fr3.inverse_dynamics(q, qd, qdd), want, rtol=0, atol=1e-9)


def test_forward_dynamics_matches_the_analytic_model(case: dict[str, Any]) -> None:
    """The rapier world's accelerations agree with solve(M, tau - C qd - g) to 1e-3 relative."""
    q, qd = np.asarray(case["q"]), np.asarray(case["qd"])
    tau = np.asarray(case["inverse_dynamics_torque"])
    qdd = fr3.forward_dynamics(q, qd, tau)
    want = np.linalg.solve(fr3.mass_matrix(q), tau - fr3.coriolis(q, qd) - fr3.gravity(q))
    assert qdd.shape == (7,)
    scale = max(float(np.abs(want).max()), 1.0)
    assert float(np.abs(qdd - want).max()) <= 1e-3 * scale
    # The torques of the reference case produce its accelerations.
    np.testing.assert_allclose(qdd, case["qdd"], rtol=0, atol=1e-3 * scale)


def test_forward_dynamics_under_zero_torque_falls() -> None:
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    zero = np.zeros(7)
    qdd = fr3.forward_dynamics(q, zero, zero)
    want = np.linalg.solve(fr3.mass_matrix(q), -fr3.gravity(q))
    np.testing.assert_allclose(qdd, want, rtol=1e-3, atol=1e-3 * np.abs(want).max())


def test_dof() -> None:
    assert fr3.DOF == 7
