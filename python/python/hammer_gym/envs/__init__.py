"""Gymnasium environments of hammer-gym (registered on ``import hammer_gym``).

- ``hammer_gym/FR3HammerPulse-v0``: :class:`FR3HammerPulseEnv`, one decision per episode (the
  five parameters of the paper's controller), one full strike per step.
"""

from hammer_gym.envs.pulse_v0 import FR3HammerPulseEnv

__all__ = ["FR3HammerPulseEnv"]
