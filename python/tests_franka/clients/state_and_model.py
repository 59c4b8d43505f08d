"""pylibfranka: connect, read the state, load the model, and the model at several poses."""

from __future__ import annotations

import numpy as np
from common import READY, connect, emit, move_joints

robot = connect()
first = robot.read_once()
ids = [round(robot.read_once().time.to_sec() * 1000) for _ in range(5)]
model = robot.load_model()
poses = []
targets = [
    READY,
    [0.3, -0.5, 0.2, -2.0, 0.1, 1.9, 0.5],
    [-0.4, 0.2, -0.3, -1.6, -0.2, 2.2, -0.6],
]
for target in targets:
    s = move_joints(robot, target)
    poses.append(
        {
            "q": list(s.q),
            "target": target,
            "gravity": list(model.gravity(s)),
            "mass": list(model.mass(s)),
            "jacobian": list(model.zero_jacobian(s)),
            "O_T_EE": list(s.O_T_EE),
            "m_ee": s.m_ee,
            "F_x_Cee": list(s.F_x_Cee),
            "I_ee": list(s.I_ee),
            "tau_J": list(s.tau_J),
            "robot_mode": int(s.robot_mode.value),
        }
    )
emit(
    {
        "q0": list(first.q),
        "robot_mode": int(first.robot_mode.value),
        "O_ddP_O": list(first.O_ddP_O),
        "ids": ids,
        "theta_minus_q": float(np.abs(np.array(first.theta) - np.array(first.q)).max()),
        "poses": poses,
    }
)
