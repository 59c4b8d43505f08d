"""Unmodified pylibfranka 0.21.3 and franky-control 2.0.0 against `hammer serve --lockstep`.

Each test starts its own server (conftest.py) and runs a client script from clients/ in a
separate process (pylibfranka and franky cannot share one). Run with the release binary built:
``cargo build --release`` then ``python -m pytest -q python/tests_franka``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import Server, run_client

READY = [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]
# The state is f32 on the wire: the client's model sees q rounded to ~1e-7 rad.
TOL = 2e-4


def test_wrong_version_is_refused_with_our_version(server):
    r = run_client("version", server.host)
    assert r == {"command": 0, "size": 15, "status": 1, "version": 10}


def _payload_terms(fr3, q, m, c_flange, inertia_flange):
    """Gravity and mass-matrix terms of a rigid payload at the flange, from hammer_gym.fr3."""
    position, rotation = fr3.forward_kinematics(q)
    jac = fr3.jacobian(q)
    r = rotation @ np.asarray(c_flange)
    skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    j_com = jac[:3] - skew @ jac[3:]
    g = -(j_com.T @ (m * np.array([0.0, 0.0, -9.81])))
    i_world = rotation @ np.asarray(inertia_flange) @ rotation.T
    mass = m * j_com.T @ j_com + jac[3:].T @ i_world @ jac[3:]
    del position
    return g, mass


def test_state_and_the_clients_model_equal_the_plant(server):
    from hammer_gym import fr3

    r = run_client("state_and_model", server.host)
    assert r["robot_mode"] == 1
    np.testing.assert_allclose(r["q0"], READY, atol=1e-6)
    assert r["O_ddP_O"] == pytest.approx([0.0, 0.0, -9.81], abs=1e-6)
    assert np.all(np.diff(r["ids"]) >= 1), r["ids"]
    assert r["theta_minus_q"] < 1e-2
    for p in r["poses"]:
        q = np.array(p["q"])
        # The impedance is still converging when the ramp ends (and slower when ticks are missed).
        np.testing.assert_allclose(q, p["target"], atol=2e-2)
        i_ee = np.array(p["I_ee"]).reshape(3, 3, order="F")
        g_ee, m_ee = _payload_terms(fr3, q, p["m_ee"], p["F_x_Cee"], i_ee)
        np.testing.assert_allclose(p["gravity"], fr3.gravity(q) + g_ee, atol=TOL * 50)
        mass = np.array(p["mass"]).reshape(7, 7, order="F")
        np.testing.assert_allclose(mass, fr3.mass_matrix(q) + m_ee, atol=TOL * 10)
        jac = np.array(p["jacobian"]).reshape(6, 7, order="F")
        np.testing.assert_allclose(jac, fr3.jacobian(q), atol=TOL)
        position, rotation = fr3.forward_kinematics(q)
        o_t_ee = np.array(p["O_T_EE"]).reshape(4, 4, order="F")
        np.testing.assert_allclose(o_t_ee[:3, 3], position, atol=1e-6)
        np.testing.assert_allclose(o_t_ee[:3, :3], rotation, atol=1e-6)
        assert p["robot_mode"] == 1
    # At rest in the ready pose (the first target is where the robot starts), the sensor
    # carries gravity.
    np.testing.assert_allclose(r["poses"][0]["tau_J"], r["poses"][0]["gravity"], atol=0.05)


def test_a_torque_loop_holds_the_pose_against_gravity(server):
    r = run_client("torque_hold", server.host)
    assert r["worst"] < 1e-3
    # Lockstep waits up to 1 ms per command: a client preempted longer on a loaded machine
    # misses one now and then; a miss reuses the last command.
    assert r["success_rate"] >= 0.95
    assert r["steps"] == [1], "message_id advances by one per cycle"
    assert r["mode_after"] == 1
    assert r["errors_after"] == "[]"


def test_a_40_ms_stall_is_a_communication_violation_then_recovery():
    # Each missed tick waits the lockstep timeout plus the server's wake-up delay, which grows
    # with the machine's load: a 0.5 ms timeout keeps a 40 ms stall above 20 missed ticks on a
    # loaded 2-core machine.
    server = Server("--lockstep", "--lockstep-timeout", "0.5")
    try:
        r = run_client("errors", server.host, "stall")
    finally:
        server.stop()
    assert "motion aborted by reflex" in r["message"]
    assert "communication_constraints_violation" in r["message"]
    assert r["reflex"]["mode"] == 4
    assert "communication_constraints_violation" in r["reflex"]["last_motion_errors"]
    assert r["recovered"] == {"mode": 1, "errors": "[]"}
    assert r["second"] == ""


def test_a_torque_step_is_a_discontinuity_reflex(server):
    r = run_client("errors", server.host, "step")
    assert "controller_torque_discontinuity" in r["message"]
    assert r["reflex"]["mode"] == 4
    assert r["recovered"] == {"mode": 1, "errors": "[]"}
    assert r["second"] == ""


def test_franky_joint_motion_reaches_its_target(server):
    r = run_client("franky_motion", server.host)
    np.testing.assert_allclose(r["q"], r["target"], atol=2e-3)


def test_log_writes_each_motions_trace_and_summary(tmp_path):
    s = Server("--lockstep", "--log", str(tmp_path))
    try:
        run_client("torque_hold", s.host)
    finally:
        out = s.stop()
    summary = json.loads((tmp_path / "motion_0000.json").read_text())
    assert summary["move_status"] == 0
    assert summary["errors"] == []
    # The 2000 commanded cycles, plus the tick that starts the motion and the finishing one.
    assert 2000 <= summary["ticks"] <= 2003
    assert summary["peak_force_N"] == 0.0, "the hold never touches the load cell"
    rows = (tmp_path / "motion_0000.csv").read_text().splitlines()
    assert len(rows) == 1 + summary["ticks"]
    assert "force_N" in rows[0].split(",")
    assert "motion 0" in out
