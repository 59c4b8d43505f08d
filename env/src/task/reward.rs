//! The reward of the pulse task, split into its terms (as Gymnasium's `reward_*` infos).

use serde::Serialize;

use crate::error::{Error, Result};
use crate::model::DOF;

/// Weights of the reward and the joints it counts.
///
/// `reward = reward_tau + reward_target` with
/// `reward_tau = -w_tau * sum_{j in joints} peak|tau_J - g|_j / tau_max_j` (the FR3 torque
/// limits, 87 N m for joints 1-4 and 12 N m for 5-7) and
/// `reward_target = -w_target * |achieved - target| / target` (the peak force or the delivered
/// impulse; Python names it `reward_force` or `reward_impulse`), or with a free band of relative
/// half-width `band > 0` (`FR3HammerPulseHeld-v1`'s penalty)
/// `-w_target * max(0, |achieved - target| / target - band)`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RewardWeights {
    /// Weight of the joint-torque term (default 1).
    pub w_tau: f64,
    /// Weight of the target-error term (default 1).
    pub w_target: f64,
    /// 1-based joints whose peak torque counts (default `[7]`).
    pub joints: Vec<usize>,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            w_tau: 1.0,
            w_target: 1.0,
            joints: vec![7],
        }
    }
}

/// The reward's terms, each with the sign it has in the total.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RewardTerms {
    /// `-w_tau * sum_j peak|tau_J - g|_j / tau_max_j`.
    pub tau: f64,
    /// `-w_target * |achieved - target| / target`.
    pub target: f64,
}

impl RewardTerms {
    /// The reward: the sum of the terms.
    pub fn total(&self) -> f64 {
        self.tau + self.target
    }
}

impl RewardWeights {
    /// Checks the weights (finite, non-negative) and the joints (1..=7, no repeats).
    pub fn validate(&self) -> Result<()> {
        for (what, w) in [
            ("reward.w_tau", self.w_tau),
            ("reward.w_target", self.w_target),
        ] {
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::InvalidArgument {
                    what: what.into(),
                    message: format!("expected a finite weight >= 0, found {w}"),
                });
            }
        }
        let mut seen = [false; DOF];
        for &j in &self.joints {
            if j == 0 || j > DOF || seen[j - 1] {
                return Err(Error::InvalidArgument {
                    what: "reward_joints".into(),
                    message: format!(
                        "expected distinct joint numbers in 1..=7, found {:?}",
                        self.joints
                    ),
                });
            }
            seen[j - 1] = true;
        }
        Ok(())
    }

    /// The terms for the peaks `peak_tau` (N m, per joint), the scales `tau_max` (N m), the
    /// achieved value and the target (peak force in N or impulse in N s), the target term free
    /// within a relative `band` (0: none).
    pub fn terms(
        &self,
        peak_tau: &[f64; DOF],
        tau_max: &[f64],
        achieved: f64,
        target: f64,
        band: f64,
    ) -> RewardTerms {
        let tau: f64 = self
            .joints
            .iter()
            .map(|&j| peak_tau[j - 1] / tau_max[j - 1])
            .sum();
        let target = if band > 0.0 {
            -self.w_target * ((achieved - target).abs() / target - band).max(0.0)
        } else {
            -self.w_target * (achieved - target).abs() / target
        };
        RewardTerms {
            tau: -self.w_tau * tau,
            target,
        }
    }
}
