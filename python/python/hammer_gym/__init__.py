"""hammer-gym: robotic hammering with a Franka FR3.

The simulator is written in Rust (crate ``hammer-env``, on rapier); this package binds it.

- :mod:`hammer_gym.fr3`: the FR3 model on numpy arrays (kinematics, Jacobian, dynamics).
- :func:`simulate`: the simple PD strike of ``hammer simulate``, returning a
  :class:`StrikeSummary` dict.
- :class:`hammer_gym.envs.FR3HammerEnv`, registered as ``hammer_gym/FR3Hammer-v0``
  (``gymnasium.make("hammer_gym/FR3Hammer-v0")`` after ``import hammer_gym``): an extra
  joint-7 torque every 1 kHz control tick around the impact, on top of the paper's controller.
  ``gymnasium.make_vec("hammer_gym/FR3Hammer-v0", num_envs=N)`` gives the native batch
  :class:`hammer_gym.vector.FR3HammerVectorEnv` (Rust, all cores); for Stable-Baselines3,
  :class:`hammer_gym.sb3.HammerVecEnv` (imports SB3).
- :class:`hammer_gym.envs.FR3HammerClosedLoopEnv`, registered as
  ``hammer_gym/FR3HammerClosedLoop-v0``: the same on joints 2, 4 and 7, shaping the command
  after contact (joints 2 and 4 from the M2 -> M3 switch on) at B's own force.
- :class:`hammer_gym.envs.FR3HammerPulseEnv`, registered as ``hammer_gym/FR3HammerPulse-v0``:
  one decision per episode, the five parameters of the paper's controller for one strike.
- :class:`hammer_gym.envs.FR3HammerPulseHeldEnv`, registered as
  ``hammer_gym/FR3HammerPulseHeld-v2``: the same at a held force (a residual on P1, the force
  in a band); :mod:`hammer_gym.train` trains it (PPO, SAC) and :mod:`hammer_gym.compare` sets
  B, P1, tuned and learned side by side.
- :func:`experiment`: ``hammer experiment`` and ``hammer compare`` (the paper's experiments,
  or preset files such as a tuned or learned pulse against the built-in presets), returning the
  summary dict with the printed table.
- :func:`calibrate`: ``hammer calibrate`` (config keys fitted to experiment figures by CMA-ES),
  returning the report dict.
- :func:`export_mjcf`: ``hammer export-mjcf`` (the FR3, hammer and load cell as a MuJoCo
  scene, MJCF XML), and :func:`strike_plan`: the PD strike of :func:`simulate` at its control
  ticks (both used by ``scripts/mujoco_strike.py``).
- :func:`tune`: ``hammer tune`` (CMA-ES, then the QP refinement of a free-form pulse) for a
  target force or impulse, returning the :class:`TuneReport` dict.
- Exceptions: :class:`HammerError` and its subclasses :class:`ConfigError` (a malformed config
  file; the message names the file and the key) and :class:`SimulationError` (a diverged or
  infeasible simulation). Wrong shapes and non-finite inputs raise :class:`ValueError`.

Units are SI throughout (m, rad, s, N, N m, kg).
"""

import gymnasium

from hammer_gym import envs, fr3
from hammer_gym._api import calibrate, experiment, export_mjcf, simulate, strike_plan, tune
from hammer_gym._core import (
    ConfigError,
    HammerError,
    PulseEnvCore,
    SimulationError,
    TickEnvCore,
    TickVecCore,
)
from hammer_gym._types import StrikeSummary, TuneCandidate, TuneReport

# No max_episode_steps (no TimeLimit): both environments end their episodes themselves, by
# termination only (the pulse env after its one strike), so that a learner bootstrapping on
# truncation (SAC, TD3) never bootstraps past a strike's end.
if "hammer_gym/FR3Hammer-v0" not in gymnasium.registry:
    gymnasium.register(
        id="hammer_gym/FR3Hammer-v0",
        entry_point="hammer_gym.envs.tick_v0:FR3HammerEnv",
        vector_entry_point="hammer_gym.vector:FR3HammerVectorEnv",
    )
if "hammer_gym/FR3HammerPulse-v0" not in gymnasium.registry:
    gymnasium.register(
        id="hammer_gym/FR3HammerPulse-v0",
        entry_point="hammer_gym.envs.pulse_v0:FR3HammerPulseEnv",
        vector_entry_point="hammer_gym.pulse_vector:FR3HammerPulseVectorEnv",
    )
# The environments by version, (id, entry point, vector entry point, ((version, kwargs), ...)).
# Models: "fitted_v1" (the first fit to the paper, the first-order flight step), "fitted_v2" (the
# refit with the converged flight step), "fitted" (the fit with joint 4's own gear friction, the
# embedded default). FR3Hammer and FR3HammerPulse: v1-v3 on those. The pulse at a held force
# (the strike planned at the target's speed, a residual on P1, the band penalty): v0 on
# "fitted_v2", v1 on "fitted", v2 with a drawn plate's height and tilt kept when a strike sets
# its own speed (v0 and v1 lost them: ``replan_resets_plate``). The pulse chosen per target
# after a probe strike on a task distribution (stiffness x10, height, tilt, target force:
# learning that adapts): v0 and v1 as the held env's, v2 with the drawn plate kept and the
# probe's contact time observed.
_Versions = tuple[tuple[str, dict[str, object]], ...]
_OLD: dict[str, object] = {"replan_resets_plate": True}
_FITS: _Versions = (
    ("v1", {"model": "fitted_v1"}),
    ("v2", {"model": "fitted_v2"}),
    ("v3", {"model": "fitted"}),
)
_HELD: _Versions = (("v0", {"model": "fitted_v2"} | _OLD), ("v1", {"model": "fitted"} | _OLD),
         ("v2", {"model": "fitted"}))  # fmt: skip
_ADAPT: _Versions = (
    *((v, k | {"observe_contact_time": False, "force_loop": False}) for v, k in _HELD[:2]),
    _HELD[2],
)
_BY_VERSION: tuple[tuple[str, str, str, _Versions], ...] = (
    ("FR3Hammer", "envs.tick_v0:FR3HammerEnv", "vector:FR3HammerVectorEnv", _FITS),
    ("FR3HammerPulse", "envs.pulse_v0:FR3HammerPulseEnv", "pulse_vector:FR3HammerPulseVectorEnv",
     _FITS),
    ("FR3HammerPulseHeld", "envs.pulse_held:FR3HammerPulseHeldEnv",
     "pulse_vector:FR3HammerPulseHeldVectorEnv", _HELD),
    ("FR3HammerPulseAdapt", "envs.pulse_adapt:FR3HammerPulseAdaptEnv",
     "pulse_vector:FR3HammerPulseAdaptVectorEnv", _ADAPT),
)  # fmt: skip
for _name, _entry, _vector, _versions in _BY_VERSION:
    for _version, _kwargs in _versions:
        if f"hammer_gym/{_name}-{_version}" not in gymnasium.registry:
            gymnasium.register(
                id=f"hammer_gym/{_name}-{_version}",
                entry_point=f"hammer_gym.{_entry}",
                vector_entry_point=f"hammer_gym.{_vector}",
                kwargs=dict(_kwargs),
            )
# The tick environment acting on joints 2, 4 and 7 (2 and 4 from the contact on, on top of
# Eq. 25), the reaction-window peaks of joints 4 and 7 in the reward, at B's own force, on the
# embedded (fitted) model: one version, its model in its defaults (CLOSED_LOOP_DEFAULTS).
if "hammer_gym/FR3HammerClosedLoop-v0" not in gymnasium.registry:
    gymnasium.register(
        id="hammer_gym/FR3HammerClosedLoop-v0",
        entry_point="hammer_gym.envs.closed_loop_v0:FR3HammerClosedLoopEnv",
        vector_entry_point="hammer_gym.vector:FR3HammerClosedLoopVectorEnv",
    )

__all__ = [
    "ConfigError",
    "HammerError",
    "PulseEnvCore",
    "SimulationError",
    "StrikeSummary",
    "TickEnvCore",
    "TickVecCore",
    "TuneCandidate",
    "TuneReport",
    "calibrate",
    "envs",
    "experiment",
    "export_mjcf",
    "fr3",
    "simulate",
    "strike_plan",
    "tune",
]
