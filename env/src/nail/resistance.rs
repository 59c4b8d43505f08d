//! The nail's resistance to driving and its failure checks, as functions of the constant
//! [`NailParams`] (docs/research/nail_driving.md §5.2).
//!
//! - forward (driving) threshold `R_f(x) = F_tip min(1, x / l_tip) + k_f max(0, x - l_tip)`:
//!   the tip force built up over the point, plus Coulomb friction on the embedded shank;
//! - backward (holding) threshold `R_b(x) = k_w x`: the withdrawal resistance ([S1]);
//! - Euler buckling of the protruding length `P_cr = pi^2 E I / (K L_f)^2`, `L_f = L - x + l_fix`,
//!   `K = 0.7` while face friction holds the head, 2 once it slides (a glancing blow);
//! - yield of the shank under the lateral force `F_t`, amplified by the axial load (P-delta):
//!   `M = F_t L_f / (1 - F_n / P_cr) >= M_y = Fyb d^3 / 6`;
//! - a glancing blow: the face slides on the head when the blow's tangential to normal speed
//!   exceeds `mu` (the tangential impulse that would stop the sliding exceeds `mu` times the
//!   normal one, for a perfectly inelastic impact), beyond `atan(mu)` from the nail's axis.

use super::NailParams;

/// Effective-length factor of the protruding shank while face friction holds the head
/// (fixed at the wood, pinned at the head) [A, textbook].
pub const K_HELD: f64 = 0.7;
/// Effective-length factor once the head slides on the face (fixed-free) [A, textbook].
pub const K_SLIDING: f64 = 2.0;

impl NailParams {
    /// Forward threshold `R_f` (N) at embedment `depth` (m).
    pub fn driving_resistance(&self, depth: f64) -> f64 {
        let x = depth.max(0.0);
        self.tip_force * (x / self.tip_length).min(1.0)
            + self.drive_friction * (x - self.tip_length).max(0.0)
    }

    /// Backward (holding) threshold `R_b` (N) at embedment `depth` (m): the pull beyond which
    /// the nail backs out.
    pub fn holding_resistance(&self, depth: f64) -> f64 {
        self.hold_friction * depth.max(0.0)
    }

    /// The slip `dx >= 0` (m) from embedment `depth` at which a force that falls as
    /// `force(dx) = trial - slope dx` (N; `slope` > 0 in N/m) meets the threshold
    /// `R_f(depth + dx)`, for `trial > R_f(depth)`: exact on the piecewise-linear `R_f`. Capped
    /// at flush (`depth + dx <= L`).
    pub fn slip(&self, depth: f64, trial: f64, slope: f64) -> f64 {
        // Segments of R_f: [0, l_tip] with slope F_tip / l_tip, then [l_tip, L] with slope k_f.
        let mut x = depth.max(0.0);
        let mut dx = 0.0;
        let mut force = trial;
        for (end, rate) in [
            (self.tip_length, self.tip_force / self.tip_length),
            (self.length, self.drive_friction),
        ] {
            if x >= end {
                continue;
            }
            let r = self.driving_resistance(x);
            // force - slope s = r + rate s on this segment.
            let s = ((force - r) / (slope + rate)).max(0.0);
            if x + s <= end {
                return dx + s;
            }
            dx += end - x;
            force -= slope * (end - x);
            x = end;
        }
        dx.min(self.length - depth)
    }

    /// Protruding length `L_f` (m) at embedment `depth` (m), to the fixity point in the wood.
    pub fn free_length(&self, depth: f64) -> f64 {
        self.length - depth + self.fixity_depth
    }

    /// Euler buckling load `P_cr` (N) of the protruding length at embedment `depth` (m) with
    /// effective-length factor `k` ([`K_HELD`], [`K_SLIDING`]).
    pub fn buckling_load(&self, depth: f64, k: f64) -> f64 {
        let l = k * self.free_length(depth);
        std::f64::consts::PI.powi(2) * self.bending_stiffness / (l * l)
    }

    /// Whether a blow whose face moves at `tan_theta` = tangential / normal speed (relative to
    /// the nail's axis) glances off the head.
    pub fn glances(&self, tan_theta: f64) -> bool {
        tan_theta.abs() > self.friction
    }

    /// The glancing angle `atan(mu)` (rad).
    pub fn glancing_angle(&self) -> f64 {
        self.friction.atan()
    }

    /// Whether the axial force `force` (N) bends the nail at embedment `depth` (m) in a blow at
    /// `tan_theta` (tangential / normal speed): buckling (`K` by whether it glances) or yield
    /// under the lateral force, `tan_theta F` while the head is held, `mu F` once it slides.
    pub fn bends(&self, depth: f64, force: f64, tan_theta: f64) -> bool {
        if force <= 0.0 {
            return false;
        }
        let sliding = self.glances(tan_theta);
        let (k, lateral) = if sliding {
            (K_SLIDING, self.friction * force)
        } else {
            (K_HELD, tan_theta.abs() * force)
        };
        let p_cr = self.buckling_load(depth, k);
        if force >= p_cr {
            return true;
        }
        lateral * self.free_length(depth) / (1.0 - force / p_cr) >= self.yield_moment
    }

    /// The closed-form permanent set (m) of one blow of energy `energy` (J) at embedment `depth`
    /// on the rigid-plastic slider behind the undamped quake spring, without breakaway: the
    /// root `s` of `integral_x^(x+s) R_f = E - R_f(x + s)^2 / (2 k_q)` (the blow's energy less the
    /// elastic energy returned to the head as rebound; docs/research/nail_driving.md §5.4), 0 at
    /// or beyond refusal, capped at flush.
    pub fn closed_form_set(&self, depth: f64, energy: f64) -> f64 {
        let k = self.quake_stiffness;
        let work = |s: f64| {
            // Exact integral of the piecewise-linear R_f (trapezoids on each segment).
            let (a, b) = (depth, depth + s);
            let mut w = 0.0;
            let mut lo = a;
            for end in [self.tip_length, f64::INFINITY] {
                if lo >= b {
                    break;
                }
                let hi = b.min(end).max(lo);
                w += 0.5 * (self.driving_resistance(lo) + self.driving_resistance(hi)) * (hi - lo);
                lo = hi;
            }
            w
        };
        let excess = |s: f64| {
            let r = self.driving_resistance(depth + s);
            work(s) + r * r / (2.0 * k) - energy
        };
        if excess(0.0) >= 0.0 {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0, self.length - depth);
        if excess(hi) <= 0.0 {
            return hi;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if excess(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The refusal depth (m) for blows of energy `energy` (J): where the elastic energy at the
    /// threshold, `R_f^2 / (2 k_q)`, takes the whole blow, `R_f(x) = sqrt(2 k_q E)`; `L` if the
    /// nail reaches flush first.
    pub fn refusal_depth(&self, energy: f64) -> f64 {
        let r = (2.0 * self.quake_stiffness * energy).sqrt();
        let x = if r <= self.tip_force {
            r / self.tip_force * self.tip_length
        } else {
            self.tip_length + (r - self.tip_force) / self.drive_friction
        };
        x.min(self.length)
    }
}
