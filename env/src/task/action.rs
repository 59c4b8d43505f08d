//! What the tick task's agent acts on ([`ActionJoints`]) and which running peaks its torque
//! reward counts ([`PeakWindow`]): the closed loop after contact of `FR3HammerClosedLoop-v0`.
//!
//! By default the agent adds a torque on joint 7 alone, over the whole window (the pulse shape
//! of `FR3Hammer-v0`). With more joints (`[2, 4, 7]`) joint 7 still acts over the whole window,
//! and every other joint adds its torque from the M2 -> M3 switch on, on top of Eq. (25)'s
//! lift-up command ([`crate::trial::Trial::step_with`]): the policy shapes the post-contact
//! command of the joints that carry the strike, through the same torque interface (limit, rate
//! limiter) as any command.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::model::DOF;

/// Which running peaks of `|tau_J - g|` the torque reward counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum PeakWindow {
    /// Over M2 and M3 (the default; `FR3Hammer-v0`'s).
    #[default]
    M2M3,
    /// Over the reaction window: the first contact tick + 50 ms
    /// ([`crate::trial::REACTION_WINDOW_S`], the figure `peak_tau_Nm` of the summaries).
    Reaction,
}

impl PeakWindow {
    /// The option value's name ("m2m3" or "reaction").
    pub fn name(self) -> &'static str {
        match self {
            PeakWindow::M2M3 => "m2m3",
            PeakWindow::Reaction => "reaction",
        }
    }

    /// The window named `name` ("m2m3" or "reaction").
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "m2m3" => Ok(PeakWindow::M2M3),
            "reaction" => Ok(PeakWindow::Reaction),
            other => Err(Error::InvalidArgument {
                what: "peak_window".into(),
                message: format!("expected \"m2m3\" or \"reaction\", found {other:?}"),
            }),
        }
    }
}

/// The observation names of the extra entries of acting joint `j` (1-6): its command after the
/// torque interface and the agent's last extra torque on it.
const POST_OBS_NAMES: [[&str; 2]; DOF - 1] = [
    ["tau_cmd1", "extra_tau1"],
    ["tau_cmd2", "extra_tau2"],
    ["tau_cmd3", "extra_tau3"],
    ["tau_cmd4", "extra_tau4"],
    ["tau_cmd5", "extra_tau5"],
    ["tau_cmd6", "extra_tau6"],
];

/// The joints the agent acts on (1-based, strictly increasing, at least one): one action entry
/// per joint, in this order. Joint 7 acts over the whole window, the others from the M2 -> M3
/// switch on.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ActionJoints(Vec<usize>);

impl Default for ActionJoints {
    fn default() -> Self {
        Self(vec![7])
    }
}

impl ActionJoints {
    /// The joints `joints`, checked: strictly increasing numbers in 1..=7, at least one.
    pub fn new(joints: Vec<usize>) -> Result<Self> {
        let increasing = joints.windows(2).all(|w| w[0] < w[1]);
        let in_range = joints.iter().all(|&j| (1..=DOF).contains(&j));
        if joints.is_empty() || !increasing || !in_range {
            return Err(Error::InvalidArgument {
                what: "action_joints".into(),
                message: format!(
                    "expected distinct joint numbers in 1..=7 in increasing order, at least \
                     one (e.g. [7] or [2, 4, 7]), found {joints:?}"
                ),
            });
        }
        Ok(Self(joints))
    }

    /// The joints, in action order.
    pub fn joints(&self) -> &[usize] {
        &self.0
    }

    /// Length of the action.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Never: there is at least one joint.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether the agent acts on joint 7 alone (`FR3Hammer-v0`'s action).
    pub fn is_joint_7_only(&self) -> bool {
        self.0 == [7]
    }

    /// The joints acting after the switch (all but 7), in order.
    pub fn post_contact(&self) -> impl Iterator<Item = usize> + '_ {
        self.0.iter().copied().filter(|&j| j != DOF)
    }

    /// Entries the observation gains: two per joint acting after the switch.
    pub fn extra_obs_dim(&self) -> usize {
        2 * self.post_contact().count()
    }

    /// Names of those entries, in order (`tau_cmd{j}`, `extra_tau{j}` per joint).
    pub fn extra_obs_names(&self) -> Vec<&'static str> {
        self.post_contact()
            .flat_map(|j| POST_OBS_NAMES[j - 1])
            .collect()
    }
}
