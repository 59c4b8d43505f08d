//! The robot's torque interface, as the FCI and libfranka apply it to a user command.
//!
//! Per 1 ms tick, in libfranka's order: the optional first-order low-pass (`lowpass_cutoff_hz`),
//! the rate limiter (`limitRate`: each joint's command moves at most
//! `(kMaxTorqueRate - kLimitEps) * kDeltaT` = 0.999999 N m from the last sent command), then the
//! torque limits (libfranka would stop the robot; we clip, and the trace shows it). The robot then
//! adds gravity compensation `g(q)` for the arm and its configured load, but not Coriolis.

use crate::model::{DOF, JointVec, RobotModel};
use crate::sim_params::TorqueInterfaceParams;

/// libfranka's `kLimitEps`, subtracted from the torque-rate limit.
pub const LIMIT_EPS: f64 = 1e-3;

/// The constant part: limits and switches.
#[derive(Clone, Debug)]
pub struct TorqueInterface {
    /// Switches (rate limiter, torque limits, gravity compensation, low-pass).
    pub params: TorqueInterfaceParams,
    /// Torque limits (N m).
    pub tau_max: JointVec,
    /// Largest change per tick (N m).
    pub max_delta: JointVec,
    /// Low-pass coefficient per tick (1 = no filtering).
    lowpass_alpha: f64,
}

/// Per-episode state: the last command sent (libfranka's `tau_J_d`).
#[derive(Clone, Copy, Debug, Default)]
pub struct TorqueInterfaceState {
    /// Last command after filtering, limiting and clipping (N m, without gravity).
    pub last: JointVec,
}

impl TorqueInterface {
    /// The interface of `model` with `params`, ticking every `period` s.
    pub fn new(model: &RobotModel, params: TorqueInterfaceParams, period: f64) -> Self {
        let max_delta =
            JointVec::from_fn(|i, _| (model.joints[i].tau_rate_max - LIMIT_EPS) * period);
        let lowpass_alpha = if params.lowpass_cutoff_hz > 0.0 && params.lowpass_cutoff_hz < 1000.0 {
            // libfranka lowPassFilter: alpha = 2 pi dt fc / (2 pi dt fc + 1)
            let g = 2.0 * std::f64::consts::PI * period * params.lowpass_cutoff_hz;
            g / (g + 1.0)
        } else {
            1.0
        };
        Self {
            params,
            tau_max: model.tau_max(),
            max_delta,
            lowpass_alpha,
        }
    }

    /// The command the robot actually applies (N m, without gravity) for the user's `tau_d`.
    pub fn apply(&self, state: &mut TorqueInterfaceState, tau_d: &JointVec) -> JointVec {
        let mut out = *tau_d;
        for i in 0..DOF {
            let last = state.last[i];
            let mut t = self.lowpass_alpha * out[i] + (1.0 - self.lowpass_alpha) * last;
            if self.params.rate_limiter {
                t = t.clamp(last - self.max_delta[i], last + self.max_delta[i]);
            }
            if self.params.torque_limits {
                t = t.clamp(-self.tau_max[i], self.tau_max[i]);
            }
            out[i] = t;
        }
        state.last = out;
        out
    }
}
