//! Learning tasks on top of the paper's controller, behind `hammer_gym`'s environments.
//!
//! - [`PulseTask`] (`FR3HammerPulse-v0`): one decision per strike, the five parameters of the
//!   paper's pulse and lift-up; a step is a whole trial of [`crate::experiment::Experiment`].
//! - [`TickTask`] (`FR3Hammer-v0`): an extra joint-7 torque every 1 kHz control tick in a window
//!   around the planned impact, on top of the paper's controller ([`crate::trial::Trial`]).
//!   With [`TickOptions::action_joints`] (`FR3HammerClosedLoop-v0`: joints 2, 4 and 7) the
//!   agent also shapes the command after contact, on top of Eq. (25) ([`ActionJoints`]).
//! - [`VecTickTask`]: N tick episodes stepped in parallel (rayon), with the autoreset semantics
//!   of Gymnasium (next step) or Stable-Baselines3 (same step); [`VecPulseTask`]: N strikes of
//!   the pulse task in parallel.
//! - [`ForceLoop`]: the force loop, the strike speed that brings a strike's figure to its target
//!   (`hammer tune`'s draws and the robot's loop of the pulse environments run this one rule).
//!
//! Both tasks share their options ([`TaskOptions`]: experiment, preset, target force or impulse,
//! strike speed, randomization, sensor noise, reward), the episode draw ([`Episode`]) and the
//! setup ([`TaskSetup`]). The constant task is apart from the per-episode state, as the model
//! and the data of pinocchio.

mod action;
mod force_loop;
mod options;
mod pulse;
mod pulse_vector;
mod reward;
mod scene;
mod seeds;
mod tick;
mod tick_options;
mod vector;

pub use action::{ActionJoints, PeakWindow};
pub use force_loop::{ForceLoop, ForceLoopParams, Miss};
pub use options::{
    Episode, MAX_HEIGHT_OFFSET_M, Randomization, TargetKind, TaskOptions, TaskSetup,
};
pub use pulse::{
    ACTION_DIM, OBS_DIM, OBS_JOINTS, PARAM_NAMES, PRIVILEGED_DIM, ParamBounds, PulseMetrics,
    PulseOptions, PulseStep, PulseTask,
};
pub use pulse_vector::{PulseVecOutput, VecPulseTask};
pub use reward::{RewardTerms, RewardWeights};
pub use scene::scene_points;
pub use seeds::EpisodeSeeds;
pub use tick::{
    TICK_OBS_DIM, TICK_OBS_NAMES, TICK_PRIVILEGED_DIM, TICK_PRIVILEGED_NAMES, TickEpisode,
    TickMetrics, TickStep, TickTask,
};
pub use tick_options::TickOptions;
pub use vector::{Autoreset, SlotState, VecOutput, VecTickTask};

#[cfg(test)]
mod closed_loop_tests;
#[cfg(test)]
mod pulse_tests;
#[cfg(test)]
mod tick_tests;
