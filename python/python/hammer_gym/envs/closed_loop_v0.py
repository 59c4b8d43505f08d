"""``hammer_gym/FR3HammerClosedLoop-v0``: the tick environment acting on joints 2, 4 and 7, the
post-contact command of joints 2 and 4 shaped on top of Eq. (25), at B's own force."""

from __future__ import annotations

from typing import Any

from hammer_gym.envs._tick_options import CLOSED_LOOP_DEFAULTS, closed_loop_options
from hammer_gym.envs.tick_v0 import FR3HammerEnv

__all__ = ["CLOSED_LOOP_DEFAULTS", "FR3HammerClosedLoopEnv", "closed_loop_options"]


class FR3HammerClosedLoopEnv(FR3HammerEnv):
    r"""The strike with the command after contact shaped tick by tick on joints 2, 4 and 7.

    ## Description

    :class:`FR3HammerEnv` (``FR3Hammer-v3``'s model, the embedded default ``model="fitted"``,
    preset B) with ``action_joints=(2, 4, 7)``: joint 7's extra torque acts over the whole
    window, as in ``FR3Hammer-v3`` (the pre-impact pulse), and joints 2 and 4 add theirs from
    the M2 -> M3 switch (the contact) on, on top of Eq. (25)'s lift-up command. Every command
    goes through the torque interface (torque limit, 1 N m per tick rate limiter). The learning
    target is the reaction of joint 4 as well as joint 7's, at the force B delivers.

    ## Action Space

    ``Box(-1, 1, (3,), float32)``: the extra torques on joints 2, 4 (``a * post_tau_max_Nm``,
    default +-8.7 N m, from the switch on) and 7 (``a * tau7_max_Nm``, +-12 N m).

    ## Observation Space

    ``Box((36,), float32)``: ``FR3Hammer-v3``'s 32 entries, then ``tau_cmd2``, ``extra_tau2``,
    ``tau_cmd4``, ``extra_tau4`` (N m: the joint's command after the torque interface and the
    agent's last extra torque on it, zero before the switch); ``(40,)`` with ``privileged_obs``.

    ## Rewards

    ``FR3HammerEnv``'s, with ``peak_window="reaction"`` (the running peaks of
    ``|tau_J - g|`` over the reaction window: first contact + 50 ms), ``reward_joints=(4, 7)``
    and joint 4's term weighted 87/12, so a newton metre counts alike on both joints:
    ``reward_tau = -sum_j (P_j(t) - P_j(t - 1 ms)) / 12`` for j = 4, 7, and in the last step
    ``reward_force = -10 max(0, |F - F*| / F* - 0.01)``: the force held in a +-1 % band with
    an exact penalty outside it, ``FR3HammerPulseHeld-v2``'s formulation (``target_band=0.01``,
    ``target_weight=10``; half of the comparison's 2 % tolerance). ``F*`` is by default B's own
    force on the nominal load cell (measured by one zero-action episode at construction), so
    that learning is measured against B at equal force.

    ## Starting State, Episode End, Info, Errors

    As :class:`FR3HammerEnv` (``info["extra_tau_Nm"]`` every step, ``peak_tau_reaction_Nm``
    in the last). An action of another shape is a ``ValueError`` saying what was expected and
    what was found. ``export_pulse`` refuses (a closed loop is no open-loop pulse).

    ## Arguments

    :class:`FR3HammerEnv`'s, with the defaults above (``model="fitted"``,
    ``action_joints=(2, 4, 7)``, ``peak_window="reaction"``, ``reward_joints=(4, 7)``,
    ``reward_joint_weights`` joint 4 x 87/12, ``target_weight=10``, ``target_band=0.01``,
    ``target_force_N`` B's force); each keyword argument overrides its default.

    ## Version History

    - v0: initial version (issue 12, item 4).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**closed_loop_options(kwargs))
