"""Gymnasium environments of hammer-gym (registered on ``import hammer_gym``).

- ``hammer_gym/FR3Hammer-v0``: :class:`FR3HammerEnv`, an extra joint-7 torque every 1 kHz
  control tick in a window around the planned impact (learning a pulse shape).
- ``hammer_gym/FR3HammerClosedLoop-v0``: :class:`FR3HammerClosedLoopEnv`, the same acting on
  joints 2, 4 and 7, joints 2 and 4 from the contact on, on top of Eq. (25) (at B's force).
- ``hammer_gym/FR3HammerPulse-v0``: :class:`FR3HammerPulseEnv`, one decision per episode (the
  five parameters of the paper's controller), one full strike per step.
- ``hammer_gym/FR3HammerPulseHeld-v2``: :class:`FR3HammerPulseHeldEnv`, the same at a held force
  (the strike speed in the action, a residual on P1, a band penalty on the force).
- ``hammer_gym/FR3HammerPulseAdapt-v2``: :class:`FR3HammerPulseAdaptEnv`, one strike on a drawn
  target (stiffness, height, tilt, force) after a probe strike whose figures it observes.
"""

from hammer_gym.envs.closed_loop_v0 import FR3HammerClosedLoopEnv
from hammer_gym.envs.pulse_adapt import FR3HammerPulseAdaptEnv
from hammer_gym.envs.pulse_held import FR3HammerPulseHeldEnv
from hammer_gym.envs.pulse_v0 import FR3HammerPulseEnv
from hammer_gym.envs.tick_v0 import FR3HammerEnv

__all__ = [
    "FR3HammerClosedLoopEnv",
    "FR3HammerEnv",
    "FR3HammerPulseAdaptEnv",
    "FR3HammerPulseEnv",
    "FR3HammerPulseHeldEnv",
]
