"""Helpers shared by the pylibfranka client scripts (each runs in its own process)."""

from __future__ import annotations

import json
import math
import sys

import pylibfranka as plf

READY = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]


def connect() -> plf.Robot:
    """The robot at the address given as the first argument (RealtimeConfig ignore)."""
    return plf.Robot(sys.argv[1], plf.RealtimeConfig.kIgnore)


def move_joints(robot: plf.Robot, target: list[float], seconds: float = 1.0) -> plf.RobotState:
    """A cosine ramp from the current pose to `target` on the joint position generator."""
    ctl = robot.start_joint_position_control(plf.ControllerMode.JointImpedance)
    state, _ = ctl.readOnce()
    start = list(state.q_d)
    n = int(seconds * 1000)
    for k in range(1, n + 1):
        s = 0.5 - 0.5 * math.cos(math.pi * k / n)
        cmd = plf.JointPositions([a + s * (b - a) for a, b in zip(start, target, strict=True)])
        cmd.motion_finished = k == n
        ctl.writeOnce(cmd)
        if k < n:
            state, _ = ctl.readOnce()
    return robot.read_once()


def emit(result: dict) -> None:
    """Prints the result as one JSON line (the test reads the last one)."""
    print(json.dumps(result))
