"""franky: connect and a JointMotion to a target."""

from __future__ import annotations

import json
import sys

import franky

robot = franky.Robot(sys.argv[1], realtime_config=franky.RealtimeConfig.Ignore)
robot.relative_dynamics_factor = 0.1
target = [0.2, -0.6, 0.1, -2.2, 0.1, 1.7, 0.6]
robot.move(franky.JointMotion(target))
q = list(robot.current_joint_state.position)
print(json.dumps({"q": q, "target": target}))
