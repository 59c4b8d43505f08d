//! External-torque estimate `tau_ext_hat_filtered`, as in libfranka's robot state.

/// Default cut-off of the estimate's low-pass filter (Hz). Franka does not publish the filter
/// of `tau_ext_hat_filtered`; 100 Hz is an assumption, of the same order as libfranka's default
/// command low-pass (`kDefaultCutoffFrequency` = 100 Hz), time constant 1.59 ms.
pub const DEFAULT_CUTOFF_HZ: f64 = 100.0;

/// First-order low-pass estimate of one joint's external torque (N m, link side):
/// the error `u = tau_J - tau_expected` between the measured sensor torque and the torque the
/// robot model expects (for the link dynamics: `M(q) qdd + C(q, qd) qd + g(q)` row, without
/// the external load), filtered by `T_f dy/dt = u - y` with `T_f = 1/(2 pi f_c)`.
///
/// Discretised exactly for an input held over each step (zero-order hold):
/// `y_k = y_{k-1} + (1 - exp(-dt/T_f)) (u_k - y_{k-1})`, so splitting a step into substeps with
/// the same input gives the same result, at any `dt`. The state starts at 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtTorqueEstimator {
    /// Filter time constant `T_f = 1/(2 pi f_c)` (s).
    time_constant: f64,
    /// Current estimate `tau_ext_hat_filtered` (N m).
    y: f64,
}

impl Default for ExtTorqueEstimator {
    fn default() -> Self {
        Self::new(DEFAULT_CUTOFF_HZ)
    }
}

impl ExtTorqueEstimator {
    /// A filter with cut-off `cutoff_hz` (Hz, > 0), estimate 0.
    pub fn new(cutoff_hz: f64) -> Self {
        Self {
            time_constant: 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz),
            y: 0.0,
        }
    }

    /// Cut-off frequency (Hz).
    pub fn cutoff_hz(&self) -> f64 {
        1.0 / (2.0 * std::f64::consts::PI * self.time_constant)
    }

    /// Advances the filter by `dt` (s) with measured `tau_j` and model-expected `tau_expected`
    /// (N m) held over the step; returns `tau_ext_hat_filtered` (N m).
    #[inline]
    pub fn update(&mut self, tau_j: f64, tau_expected: f64, dt: f64) -> f64 {
        let gain = -(-dt / self.time_constant).exp_m1();
        self.y += gain * ((tau_j - tau_expected) - self.y);
        self.y
    }

    /// The current estimate `tau_ext_hat_filtered` (N m).
    pub fn value(&self) -> f64 {
        self.y
    }

    /// Resets the estimate to `value` (N m), e.g. 0 at an episode's start.
    pub fn reset(&mut self, value: f64) {
        self.y = value;
    }
}
