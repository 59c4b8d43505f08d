//! Per-episode gear state and the closed-form backward-Euler step with exact sticking.

use super::params::GearParams;

/// Per-episode state of one joint's gear and torque sensor (output-referred, link side).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GearState {
    /// Motor-side position `theta` referred to the output (gear output angle), rad.
    /// Same zero as the link angle `q`: at zero sensor torque `theta = q`.
    pub theta: f64,
    /// Motor-side velocity `dtheta`, output-referred, rad/s.
    pub dtheta: f64,
    /// Measured torque-sensor signal `tau_J` (N m): the sensor spring torque acting on the
    /// link in the joint's positive direction, `tau_J = k (theta - q) + d (dtheta - qd)`.
    pub tau_j: f64,
    /// Mesh friction torque `F_f = tau_in - tau_out` over the last step (N m, output-referred);
    /// it opposes `dtheta` when sliding (`F_f dtheta >= 0`).
    pub tau_f: f64,
    /// True if the last step ended stuck (`dtheta == 0.0` exactly by the friction inclusion).
    pub stuck: bool,
}

/// Solves the scalar step inclusion `A v - B ∈ -|L0 + L1 v| Sgn(v)` for `v` in closed form.
///
/// `Sgn` is the set-valued sign (`Sgn(0) = [-1, 1]`), so `v = 0` exactly whenever
/// `|B| <= |L0|` (sticking without chattering). Otherwise `v = (B - σ L0)/(A + σ L1)` for the
/// sign pair `σ = sgn(v) sgn(L0 + L1 v)` that is self-consistent. With `A > |L1|` (always true
/// for `alpha_i, alpha_o < 1`, and for small steps when self-locking: see
/// [`GearParams::validate`]) the right-hand side is monotone and the solution unique. If several
/// solutions exist, sticking is preferred, then the one with the smallest `|v|`; one always
/// exists, since the residual is piecewise linear and goes from `-B ∓ |L0|` at `0±` to
/// `±∞` with slope `A + |L1|`.
pub fn solve_mesh(a: f64, b: f64, l0: f64, l1: f64) -> f64 {
    if b.abs() <= l0.abs() {
        return 0.0;
    }
    let mut best = f64::NAN;
    // The candidate of a sign pair depends only on its product sigma: two divisions, not four.
    let candidate = |sigma: f64| {
        let den = a + sigma * l1;
        (den != 0.0).then(|| (b - sigma * l0) / den)
    };
    let (v_plus, v_minus) = (candidate(1.0), candidate(-1.0));
    for s_v in [1.0_f64, -1.0] {
        for s_l in [1.0_f64, -1.0] {
            let v = if s_v * s_l > 0.0 { v_plus } else { v_minus };
            let Some(v) = v else {
                continue;
            };
            if v * s_v > 0.0
                && (l0 + l1 * v) * s_l >= 0.0
                && (best.is_nan() || v.abs() < best.abs())
            {
                best = v;
            }
        }
    }
    if best.is_nan() {
        // Unreachable in exact arithmetic; round-off at a kink: fall back to the frictionless
        // velocity projected toward zero, which is consistent to round-off.
        best = b / a;
    }
    best
}

impl GearParams {
    /// Backward-Euler step of the motor/gear side over `dt` (s) with the link held at its given
    /// state (`q_link` rad, `qd_link` rad/s, known at the step's start, advanced as
    /// `q_link + dt*qd_link` inside the step), under motor torque `tau_m` (output-referred,
    /// N m: the command plus gravity compensation). Updates `s` and returns `tau_J` (N m), the
    /// sensor torque applied to the link (positive direction) over the step.
    ///
    /// The spring torque is linear in the unknown motor velocity `v`:
    /// `tau_J = k (theta_prev - q_link) - (k dt + d) qd_link + (k dt + d) v`, so the step is the
    /// scalar inclusion of [`solve_mesh`]. No allocation.
    #[inline]
    pub fn step(&self, s: &mut GearState, tau_m: f64, q_link: f64, qd_link: f64, dt: f64) -> f64 {
        self.step_link_with(
            self.alpha_i(),
            self.alpha_o(),
            s,
            tau_m,
            q_link,
            qd_link,
            dt,
        )
    }

    /// [`GearParams::step`] with precomputed `alpha_i`, `alpha_o`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn step_link_with(
        &self,
        ai: f64,
        ao: f64,
        s: &mut GearState,
        tau_m: f64,
        q_link: f64,
        qd_link: f64,
        dt: f64,
    ) -> f64 {
        let b = self.stiffness * dt + self.damping;
        let c0 = self.stiffness * (s.theta - q_link) - b * qd_link;
        self.step_affine_with(ai, ao, s, tau_m, c0, b, dt)
    }

    /// The step for a sensor torque affine in the new motor velocity, `tau_J = c0 + b v`
    /// (`b > 0`, N m s/rad), as given by the link state ([`GearParams::step`]) or by a fully
    /// implicit link (the 1-DOF bench, `gearbox_bench/`). Updates `s`, returns `tau_J` (N m).
    ///
    /// Discretisation (output-referred, `M_r = N^2 M`, `m` the output inertia, `v0` the old
    /// velocity): `(M_r + m)(v - v0)/dt = tau_m - tau_J - F_f`,
    /// `tau_in = tau_m - M_r (v - v0)/dt`, `tau_out = tau_J + m (v - v0)/dt`,
    /// `F_f ∈ |alpha_i tau_in + alpha_o tau_out| Sgn(v)`.
    #[inline]
    pub fn step_affine(&self, s: &mut GearState, tau_m: f64, c0: f64, b: f64, dt: f64) -> f64 {
        self.step_affine_with(self.alpha_i(), self.alpha_o(), s, tau_m, c0, b, dt)
    }

    /// [`GearParams::step_affine`] with precomputed `alpha_i`, `alpha_o` (saves two `tan`).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn step_affine_with(
        &self,
        ai: f64,
        ao: f64,
        s: &mut GearState,
        tau_m: f64,
        c0: f64,
        b: f64,
        dt: f64,
    ) -> f64 {
        // With the torque loop the motor torque is affine in `v` too: `tau_m' = t0 + t1 v`,
        // `t0 = (1 + K_T) tau_m - K_T c0`, `t1 = -K_T b` (`tau_m` is the command `tau_c`).
        let kt = self.torque_gain;
        let (t0, t1) = if kt != 0.0 {
            ((1.0 + kt) * tau_m - kt * c0, -kt * b)
        } else {
            (tau_m, 0.0)
        };
        let v = if self.locked {
            0.0
        } else {
            let (mr, m) = (self.inertia_motor, self.inertia_output);
            let v0 = s.dtheta;
            let a_coef = (mr + m) / dt + b - t1;
            let b_coef = (mr + m) * v0 / dt + t0 - c0;
            let l0 = ai * (t0 + mr * v0 / dt) + ao * (c0 - m * v0 / dt);
            // (`+ ai t1` last: without the loop the sum is bit for bit the open-loop one.)
            let l1 = -ai * mr / dt + ao * (b + m / dt) + ai * t1;
            solve_mesh(a_coef, b_coef, l0, l1)
        };
        let tau_j = c0 + b * v;
        let tau_motor = t0 + t1 * v;
        s.tau_f = tau_motor - tau_j - self.inertia_total() * (v - s.dtheta) / dt;
        s.theta += dt * v;
        s.dtheta = v;
        s.tau_j = tau_j;
        s.stuck = v == 0.0;
        tau_j
    }

    /// State at rest with the sensor spring preloaded to carry the static link torque
    /// `tau_link_static` (N m, the torque the link needs from the joint, e.g. its gravity
    /// torque): `theta = q_link + tau_link_static / k`, `tau_J = tau_link_static`.
    pub fn initial_state(&self, q_link: f64, tau_link_static: f64) -> GearState {
        GearState {
            theta: q_link + tau_link_static / self.stiffness,
            dtheta: 0.0,
            tau_j: tau_link_static,
            tau_f: 0.0,
            stuck: true,
        }
    }
}
