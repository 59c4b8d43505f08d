"""The exported MuJoCo scene (``hammer_gym.export_mjcf``) loaded by MuJoCo equals the configs.

Skipped where ``mujoco`` is not installed (``python/locks/test.txt`` installs it). The
expected values are read from ``configs/*.toml`` here, with the hammer's mass properties
recomputed from its geometry, so a slip in the export or in the Rust model shows.
"""

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
import tomllib

import hammer_gym
from hammer_gym import fr3

mujoco: Any = pytest.importorskip("mujoco")

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
MODELS = ["fitted", "fitted_v2", "fitted_v1", "stiff"]
ARM = [f"link{i}" for i in range(1, 8)]


def _toml(model: str, name: str) -> dict[str, Any]:
    path = CONFIGS / model / name
    if model == "fitted" or not path.exists():
        path = CONFIGS / name
    return tomllib.loads(path.read_text())


def _tensor(i: dict[str, float]) -> npt.NDArray[np.float64]:
    return np.array(
        [
            [i["ixx"], i["ixy"], i["ixz"]],
            [i["ixy"], i["iyy"], i["iyz"]],
            [i["ixz"], i["iyz"], i["izz"]],
        ]
    )


def _expected(
    model: str,
) -> dict[str, tuple[float, npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
    """Body name -> (mass, COM, inertia about the COM in body axes), from the TOML files."""
    out = {}
    for link in _toml(model, "fr3.toml")["link"]:
        out[link["name"]] = (link["mass"], np.array(link["com"]), _tensor(link["inertia"]))
    h = _toml(model, "hammer.toml")
    m_rod, length = h["handle"]["mass"], h["handle"]["length"]
    m_head, size = h["head"]["mass"], np.array(h["head"]["size"])
    c_rod, c_head = np.array([0.0, length / 2, 0.0]), np.array([0.0, length, 0.0])
    mass = m_rod + m_head
    com = (m_rod * c_rod + m_head * c_head) / mass
    i_rod = m_rod * length**2 / 12 * np.diag([1.0, 0.0, 1.0])
    s2 = size**2
    i_head = m_head / 12 * np.diag([s2[1] + s2[2], s2[0] + s2[2], s2[0] + s2[1]])

    def shift(m: float, c: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        d = c - com
        out: npt.NDArray[np.float64] = m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
        return out

    out["hammer"] = (mass, com, i_rod + shift(m_rod, c_rod) + i_head + shift(m_head, c_head))
    plate = _toml(model, "loadcell.toml")["plate"]
    ps = np.array(plate["size"]) ** 2
    out["plate"] = (
        plate["mass"],
        np.array([0.0, 0.0, -plate["size"][2] / 2]),
        plate["mass"] / 12 * np.diag([ps[1] + ps[2], ps[0] + ps[2], ps[0] + ps[1]]),
    )
    return out


@pytest.fixture(params=MODELS)
def scene(request: pytest.FixtureRequest) -> tuple[str, Any]:
    model: str = request.param
    return model, mujoco.MjModel.from_xml_string(hammer_gym.export_mjcf(model=model))


def _body(m: Any, name: str) -> int:
    i: int = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    assert i >= 0, f"no body {name}"
    return i


def test_every_body_joint_and_motor_is_named(scene: tuple[str, Any]) -> None:
    model, m = scene
    for name in ["link0", *ARM, "flange", "hammer", "plate"]:
        _body(m, name)
    grip = ["grip"] if _toml(model, "hammer.toml")["mount"]["kind"] != "rigid" else []
    joints = [f"joint{i}" for i in range(1, 8)] + grip + ["loadcell"]
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)] == joints
    assert m.nu == 7
    for i in range(7):
        assert m.actuator_trnid[i, 0] == i


def test_masses_and_inertias_equal_the_configs(scene: tuple[str, Any]) -> None:
    model, m = scene
    expected = _expected(model)
    total = sum(mass for mass, _, _ in expected.values())
    assert mujoco.mj_getTotalmass(m) == pytest.approx(total, rel=1e-14)
    for name, (mass, com, inertia) in expected.items():
        b = _body(m, name)
        assert m.body_mass[b] == pytest.approx(mass, rel=1e-14), name
        np.testing.assert_allclose(m.body_ipos[b], com, rtol=0, atol=1e-15, err_msg=name)
        flat = np.empty(9)
        mujoco.mju_quat2Mat(flat, m.body_iquat[b])
        r = flat.reshape(3, 3)
        full = r @ np.diag(m.body_inertia[b]) @ r.T
        np.testing.assert_allclose(full, inertia, rtol=0, atol=1e-14, err_msg=name)


def test_the_flange_pose_equals_the_models_forward_kinematics(scene: tuple[str, Any]) -> None:
    _, m = scene
    d = mujoco.MjData(m)
    flange = _body(m, "flange")
    rng = np.random.default_rng(13)
    q_impact = np.array(_toml("fitted", "strike.toml")["q_impact"])
    lo, hi = m.jnt_range[:7, 0], m.jnt_range[:7, 1]
    for q in [np.zeros(7), q_impact, *rng.uniform(lo, hi, size=(4, 7))]:
        d.qpos[:] = 0.0
        d.qpos[:7] = q
        mujoco.mj_kinematics(m, d)
        p, rot = fr3.forward_kinematics(q)
        np.testing.assert_allclose(d.xpos[flange], p, rtol=0, atol=1e-9)
        np.testing.assert_allclose(d.xmat[flange].reshape(3, 3), rot, rtol=0, atol=1e-9)


def test_the_plate_rests_at_its_surface_pose_with_the_springs_constants(
    scene: tuple[str, Any],
) -> None:
    model, m = scene
    cell = _toml(model, "loadcell.toml")
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "loadcell")
    assert m.jnt_stiffness[j] == cell["spring"]["stiffness"]
    assert m.dof_damping[m.jnt_dofadr[j]] == cell["spring"]["damping"]
    np.testing.assert_array_equal(m.body_pos[_body(m, "plate")], cell["pose"]["surface_center"])
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "impact"))
    mujoco.mj_forward(m, d)
    # At q = 0 the spring's preload carries the plate's weight: no acceleration.
    assert abs(d.qacc[m.jnt_dofadr[j]]) < 1e-6
    # The face sits above the plate by the configured gap (nominal, undeflected hammer).
    face = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "face")
    surface = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "surface")
    gap = d.site_xpos[face][2] - d.site_xpos[surface][2]
    assert 0.0 < gap < 2e-3
