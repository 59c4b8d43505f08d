"""pylibfranka: a PD torque loop (gravity is the robot's) holding a pose for 2 s."""

from __future__ import annotations

import numpy as np
import pylibfranka as plf
from common import connect, emit

robot = connect()
robot.set_collision_behavior([40.0] * 7, [40.0] * 7, [40.0] * 6, [40.0] * 6)
ctl = robot.start_torque_control()
state, _ = ctl.readOnce()
q0 = np.array(state.q)
kp = np.array([600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0])
kd = np.array([50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 10.0])
worst = 0.0
last_tau = np.zeros(7)
t_ms = []
for k in range(2000):
    q = np.array(state.q)
    dq = np.array(state.dq)
    tau = kp * (q0 - q) - kd * dq
    tau = last_tau + np.clip(tau - last_tau, -0.9, 0.9)
    last_tau = tau
    worst = max(worst, float(np.abs(q - q0).max()))
    cmd = plf.Torques(list(tau))
    cmd.motion_finished = k == 1999
    ctl.writeOnce(cmd)
    t_ms.append(state.time.to_sec())
    if k < 1999:
        state, _ = ctl.readOnce()
after = robot.read_once()
emit(
    {
        "worst": worst,
        "success_rate": state.control_command_success_rate,
        "steps": sorted({round(d * 1000) for d in np.diff(t_ms).tolist()}),
        "mode_after": int(after.robot_mode.value),
        "errors_after": str(after.current_errors),
    }
)
