"""``python -m hammer_gym.train``: learn a strike with PPO or SAC and export it as a preset.

Four environments (``--env``), each with its own defaults:

- ``pulse`` (default): ``FR3HammerPulseHeld-v2``, one strike per step at a held force: the pulse
  and the lift-up as a residual on P1, the strike planned at the target's speed (``--speed-action``:
  the speed as a sixth action), the force held in a +-1 % band (``--constraint``: ``band``,
  ``lagrangian`` or ``soft``). Target: P1's own force unless ``--target-force``. The native
  batch (:class:`hammer_gym.sb3.PulseHeldVecEnv`).
- ``adapt``: ``FR3HammerPulseAdapt-v2``, one strike on a drawn target (stiffness x10, height,
  tilt, target force) after a probe strike: the policy adapts the pulse and lift-up to what
  the probe shows, the robot's force loop sets the speed that delivers the target
  (:class:`hammer_gym.sb3.PulseAdaptVecEnv`). No single preset can stand for it: ``python -m
  hammer_gym.adapt --learned OUT/best_model.zip`` compares it with B, P1, the best fixed pulse
  and per-draw tuned pulses on seeded draws.
- ``tick``: ``FR3Hammer-v3``, an extra joint-7 torque every 1 kHz tick on top of preset B
  (:class:`hammer_gym.sb3.HammerVecEnv`), the learned torques exported as a table pulse.
- ``closedloop``: ``FR3HammerClosedLoop-v0``, extra torques on joints 2, 4 (from the contact
  on, on top of Eq. 25) and 7 every tick, the reaction peaks of joints 4 and 7 in the reward,
  at B's own force (:class:`hammer_gym.sb3.ClosedLoopVecEnv`). A closed loop is no preset:
  no ``learned.toml``; the report's ``comparison`` is B (zero actions) against the best policy
  on the held-out strikes (joints 4 and 7 over the reaction window and over M2 and M3, force),
  printed as a table. Its defaults (400k steps, learning rate 1e-4, log std -2.5) are the
  quieter learner that held the force best among those tried (``docs/python.md``).

``--algo ppo`` or ``sac`` (Stable-Baselines3, one torch thread, CPU). Every ``--eval-every``
steps the deterministic policy is evaluated on ``--eval-episodes`` held-out strikes (seeds
``--eval-seed + k``, with the experiment's sensor noise: they differ as Experiment 2's trials
do); the score is the mean return, for the pulse env under the band reward with weight 10
whatever ``--constraint`` trains with (one yardstick for every formulation). Files, each
written atomically:

- ``OUT/model.zip``: the latest checkpoint, with its resume state inside (``--resume``
  continues from it; SAC's replay buffer beside it, ``OUT/replay.pkl``);
- ``OUT/best_model.zip``: the policy of the best evaluation;
- ``OUT/learned.toml``: that policy's controller as preset ``learned`` (for ``hammer compare``
  and ``python -m hammer_gym.compare``);
- ``OUT/report.json``: options, the preset alone, the best evaluation, the history (also the
  multiplier of ``lagrangian``) and, at the end, ``comparison``: the learned preset on the
  experiment's seeded trials beside B and P1 (:func:`hammer_gym.experiment`, traces in
  ``OUT/compare``), whose table is printed;
- ``OUT/logs``: SB3's CSV log (``progress.csv``) and, if tensorboard is installed, its events.

SB3's progress bar shows with ``--progress-bar`` (needs ``tqdm`` and ``rich``). The same seed
gives the same run, bit for bit, and so does a run stopped anywhere and resumed:

- checkpoints are taken at rollout boundaries only (PPO: after an update; SAC: after a step's
  update), at every evaluation and when interrupted, where the whole state can be saved:
  ``model.zip`` holds SB3's model and, as its entry ``hammer_resume.json``, what SB3 does not
  save (torch's, numpy's and Python's random states, the action space's, the last observations,
  the logger's pending values, the native batch's seed streams and episodes in progress, the
  report, the next evaluation's step; :mod:`hammer_gym._resume`), one file replaced atomically;
- interrupted (Ctrl-C, SIGINT) during training, it finishes the rollout, checkpoints there and
  exits with 130 (a second Ctrl-C stops at once, the last checkpoint kept); killed (SIGKILL), the
  last checkpoint is on disk;
- ``--resume`` restores all of it (the tick batch replays each episode in progress from its seed
  and actions, the one-strike batches restart theirs from their seeds; the restored observations
  must equal the checkpoint's bit for bit) and trains on: the run ends with the uninterrupted
  run's report (but ``wall_s``), models, ``learned.toml``, comparison and log table (but its
  wall-clock columns). A checkpoint without its state, torn, or of another run (every setting
  but ``--steps`` must be the same) is refused, naming the file and what differs. ``--steps``
  may be raised to train on: the run then equals the uninterrupted one of the new count if the
  first ended on a scheduled evaluation (a multiple of ``--eval-every``); otherwise its history
  keeps the first run's closing evaluation.

The package: :mod:`~hammer_gym.train.defaults` (each environment's defaults),
:mod:`~hammer_gym.train.environments` (the options, the batch and the evaluation env),
:mod:`~hammer_gym.train.algorithms` (PPO or SAC), :mod:`~hammer_gym.train.checkpoints` (the
checkpoints and the resume), :mod:`~hammer_gym.train.evaluation` (the held-out evaluations, the
closed loop's comparison) and :mod:`~hammer_gym.train.cli` (the flags and the run).
"""

from __future__ import annotations

from hammer_gym.train.cli import main
from hammer_gym.train.defaults import DEFAULTS
from hammer_gym.train.evaluation import (
    closed_loop_comparison,
    closed_loop_table,
    evaluate,
    evaluate_pulse,
)

__all__ = [
    "DEFAULTS",
    "closed_loop_comparison",
    "closed_loop_table",
    "evaluate",
    "evaluate_pulse",
    "main",
]
