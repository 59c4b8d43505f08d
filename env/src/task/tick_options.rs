//! [`TickOptions`], the options of the per-tick task ([`super::TickTask`]), and their checks
//! against the planned experiment.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::model::DOF;

use super::action::{ActionJoints, PeakWindow};
use super::options::TaskOptions;

/// The options of a [`super::TickTask`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TickOptions {
    /// The options both tasks share (default preset "B": the lift-up, no pulse; the agent
    /// shapes the pulse).
    pub task: TaskOptions,
    /// The window starts this long before the planned impact `T_h` (s, default 0.04).
    pub window_before_s: f64,
    /// The episode ends at the latest this long after `T_h` (s, default 0.1; at most `T_l`).
    pub max_after_s: f64,
    /// After the contact, the episode ends once the delivered impulse is final and this many
    /// consecutive ticks were quiet: not stepped finely (head and plate at rest relative to each
    /// other) and without load-cell load (default 3).
    pub settle_ticks: usize,
    /// Action +-1 maps to an extra joint-7 torque of +-this (N m, default 12, at most joint 7's
    /// 12 N m limit). The sum with the controller's command still goes through the torque
    /// interface: limit 12 N m, rate limiter 1 N m per tick.
    pub tau7_max_nm: f64,
    /// The joints the agent acts on, one action entry each (default `[7]`; e.g. `[2, 4, 7]`):
    /// joint 7 over the whole window, the others from the M2 -> M3 switch on, on top of
    /// Eq. (25)'s command ([`ActionJoints`]).
    pub action_joints: ActionJoints,
    /// Action +-1 maps to an extra torque of +-this on every acting joint but 7 (N m, default
    /// 8.7: a tenth of joints 1-4's 87 N m limit; at most the smallest limit of those joints).
    /// The rate limiter (1 N m per tick) and the torque limit bound the sum as for joint 7.
    pub post_tau_max_nm: f64,
    /// The running peaks the torque reward counts (default over M2 and M3).
    pub peak_window: PeakWindow,
    /// Weight of each joint's term of the torque reward (default 1 each; finite, >= 0): joint
    /// `j`'s peak growth counts `joint_weights[j - 1] / tau_max_j` per N m.
    pub joint_weights: [f64; DOF],
    /// Relative half-width of the target's free band (default 0: the target term is
    /// `-w_target |X - X*| / X*`). Above 0 the term is `FR3HammerPulseHeld-v1`'s band penalty,
    /// `-w_target max(0, |X - X*| / X* - band)`: free within the band, exact outside it (at
    /// most 0.5).
    pub target_band: f64,
}

impl Default for TickOptions {
    fn default() -> Self {
        Self {
            task: TaskOptions {
                preset: "B".into(),
                ..TaskOptions::default()
            },
            window_before_s: 0.04,
            max_after_s: 0.1,
            settle_ticks: 3,
            tau7_max_nm: 12.0,
            action_joints: ActionJoints::default(),
            post_tau_max_nm: 8.7,
            peak_window: PeakWindow::M2M3,
            joint_weights: [1.0; DOF],
            target_band: 0.0,
        }
    }
}

impl TickOptions {
    /// Checks the tick task's own options against the planned experiment `exp` (its timing
    /// and torque limits); errors name the option. The shared options are checked by
    /// [`TaskOptions::validate`].
    pub fn validate(&self, exp: &Experiment) -> Result<()> {
        let bad = |what: &str, message: String| Error::InvalidArgument {
            what: what.into(),
            message,
        };
        let tm = &exp.plan.timing;
        let period = exp.sim.sim.control.period;
        let before = self.window_before_s;
        if !(before.is_finite() && before >= period && before <= tm.t_h - tm.t_b) {
            return Err(bad(
                "window_before_s",
                format!(
                    "expected a time in [{period}, {}] s (within M2, before T_h), found {before}",
                    tm.t_h - tm.t_b
                ),
            ));
        }
        let after = self.max_after_s;
        // The episode ends at T_l at the latest: a longer time would be capped without a word.
        // (rounded to the nanosecond: 1.15 - 0.85 is 0.29999999999999993 in binary)
        let most = ((tm.t_l - tm.t_h) * 1e9).round() / 1e9;
        if !(after.is_finite() && after > 0.0 && after <= most) {
            return Err(bad(
                "max_after_s",
                format!(
                    "expected a positive time in s up to T_l - T_h = {most} s (the trial ends \
                     at T_l), found {after}"
                ),
            ));
        }
        let tau7 = self.tau7_max_nm;
        let limit = exp.sim.robot.tau_max()[6];
        if !(tau7.is_finite() && tau7 >= 0.0 && tau7 <= limit) {
            return Err(bad(
                "tau7_max_nm",
                format!("expected a torque in [0, {limit}] N m (joint 7's limit), found {tau7}"),
            ));
        }
        let limits = exp.sim.robot.tau_max();
        let post_limit = self
            .action_joints
            .post_contact()
            .map(|j| limits[j - 1])
            .fold(limits[0], f64::min);
        let post = self.post_tau_max_nm;
        if !(post.is_finite() && post >= 0.0 && post <= post_limit) {
            return Err(bad(
                "post_tau_max_nm",
                format!(
                    "expected a torque in [0, {post_limit}] N m (the smallest limit of the \
                     joints acting after the switch), found {post}"
                ),
            ));
        }
        if let Some(i) = self
            .joint_weights
            .iter()
            .position(|w| !(w.is_finite() && *w >= 0.0))
        {
            return Err(bad(
                "joint_weights",
                format!(
                    "expected 7 finite weights >= 0, found {} for joint {}",
                    self.joint_weights[i],
                    i + 1
                ),
            ));
        }
        let band = self.target_band;
        if !(band.is_finite() && (0.0..=0.5).contains(&band)) {
            return Err(bad(
                "target_band",
                format!("expected a relative half-width in [0, 0.5], found {band}"),
            ));
        }
        Ok(())
    }
}
