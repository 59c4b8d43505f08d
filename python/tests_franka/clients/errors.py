"""pylibfranka: the error paths. `stall`: 40 ms without commands, the reflex, recovery and a
second motion; `step`: a torque step, the discontinuity reflex, recovery and a second motion."""

from __future__ import annotations

import sys
import time

import pylibfranka as plf
from common import connect, emit


def torque_motion(robot: plf.Robot, case: str, cycles: int) -> str:
    """Runs a zero-torque motion with the case's fault; returns the exception text, if any."""
    ctl = robot.start_torque_control()
    try:
        for k in range(cycles):
            ctl.readOnce()
            tau = [0.0] * 7
            if case == "stall" and k == 50:
                time.sleep(0.040)
            if case == "step" and k >= 50:
                tau[3] = 5.0
            cmd = plf.Torques(tau)
            cmd.motion_finished = k == cycles - 1
            ctl.writeOnce(cmd)
    except plf.ControlException as e:
        return str(e)
    finally:
        del ctl
    return ""


robot = connect()
case = sys.argv[2]
message = torque_motion(robot, case, 500)
s = robot.read_once()
reflex = {"mode": int(s.robot_mode.value), "last_motion_errors": str(s.last_motion_errors)}
robot.automatic_error_recovery()
s = robot.read_once()
recovered = {"mode": int(s.robot_mode.value), "errors": str(s.current_errors)}
second = torque_motion(robot, "none", 300)
emit({"message": message, "reflex": reflex, "recovered": recovered, "second": second})
