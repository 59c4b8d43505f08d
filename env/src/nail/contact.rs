//! The nail's per-episode state and its contact with the hammer's face over one physics step.
//!
//! The nail is massless (3 g or less against the 0.5 kg head: its inertia takes under 1 % of the
//! blow, Hiley's `(W + e^2 P) / (W + P)` [S17]): its head is a node on the quake spring (stiffness
//! `k_q`, damping `c_q` in parallel) in series with a ratcheting Coulomb slider at the plastic
//! embedment `x_p`. While the face presses the head, the compression is the face's penetration
//! past the head's unloaded position, `delta = -gap`, and the force is
//! `F = k_q delta + c_q delta'`, never negative (the face cannot pull) and never above the
//! slider's threshold: beyond `R_f(x_p)` (`(1 + beta) R_f` from rest) the slider advances until
//! the force has fallen to `R_f` of its new depth. The slider never moves back under the face (a
//! pushing contact): only a pull beyond the holding force `R_b(x_p)` ([`NailState::pull`]) does.
//!
//! The step is symplectic (semi-implicit) Euler, as the load cell's plate on short steps: the
//! force over the step is that of the compression and the face's free separation speed `u_f`
//! (m/s, > 0 opening) at its start, `F = k delta_0 - c u_f`, capped by the slider (which slips by
//! `dx` so that `k (delta_0 - dx) - c u_f = R_f(x_p + dx)`); then the face's speed becomes
//! `u = u_f + w F dt` (`w` the arm's Delassus scalar along the axis, 1/kg) and the compression
//! `delta_1 = delta_0 - u dt - dx`. It conserves the spring's energy to the step's order (an
//! implicit step would damp the rebound numerically by ~20 % at 25 us) and is stable while
//! `sqrt(k w) dt < 2`: 0.08 for the default quake on a 0.5 kg head at the fine step of 25 us,
//! 0.4 at the largest quake stiffness the config admits.

use super::NailParams;

/// What the nail did over one contact step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NailStep {
    /// Contact force on the face along the outward axis (N, >= 0), over the step.
    pub force: f64,
    /// Slip of the slider into the wood over the step (m, >= 0).
    pub slip: f64,
    /// Work of the slider's resistance over the step (J): `R_f` over the slip.
    pub slip_work: f64,
}

/// The nail's state in one episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NailState {
    /// Plastic embedment `x_p` (m): the tip's depth below the wood surface.
    pub depth: f64,
    /// Quake compression at the end of the last step (m, >= 0 in contact).
    pub compression: f64,
    /// Whether the slider is at rest (then it breaks away at `(1 + beta) R_f`).
    pub stuck: bool,
    /// Whether the nail has bent.
    pub bent: bool,
    /// Whether a blow has glanced off the head (set by [`NailState::step`] on a glancing
    /// contact; cleared by the caller per strike).
    pub glanced: bool,
    /// The current contact's obliquity, tangential to normal speed of the face at its first step
    /// (`None` out of contact): the blow's angle, held over the contact (later in it the normal
    /// speed passes through zero and the ratio means nothing).
    pub obliquity: Option<f64>,
}

impl NailState {
    /// The nail set to `params.start_depth`, at rest, straight.
    pub fn new(params: &NailParams) -> Self {
        Self {
            depth: params.start_depth,
            compression: 0.0,
            stuck: true,
            bent: false,
            glanced: false,
            obliquity: None,
        }
    }

    /// Whether the head is flush with the wood (the slider at `L`).
    pub fn flush(&self, params: &NailParams) -> bool {
        self.depth >= params.length * (1.0 - 1e-12)
    }

    /// The head's height above the wood surface (m) when unloaded.
    pub fn head_height(&self, params: &NailParams) -> f64 {
        params.length - self.depth
    }

    /// One contact step of `dt` (s): `gap` (m) from the face to the head's unloaded position
    /// along the outward axis at the step's start (`+inf`: the face is not over the head),
    /// `u_free` the face's separation speed over the step without contact (m/s, < 0 closing),
    /// `w` the arm's Delassus scalar along the axis (1/kg), `tan_theta` the face's tangential to
    /// normal speed (read at the contact's first step: [`NailState::obliquity`]). Returns the force
    /// over the step, and advances the slider.
    pub fn step(
        &mut self,
        p: &NailParams,
        gap: f64,
        u_free: f64,
        w: f64,
        tan_theta: f64,
        dt: f64,
    ) -> NailStep {
        if !gap.is_finite() {
            self.release();
            return NailStep::default();
        }
        let k = if self.bent {
            p.quake_stiffness * p.bent_stiffness_fraction
        } else {
            p.quake_stiffness
        };
        let delta0 = -gap;
        let trial = k * delta0 - p.quake_damping * u_free;
        if trial <= 0.0 {
            self.release();
            return NailStep::default();
        }
        let tan_theta = *self.obliquity.get_or_insert(tan_theta);
        let r = p.driving_resistance(self.depth);
        let threshold = if self.stuck {
            (1.0 + p.breakaway) * r
        } else {
            r
        };
        let locked = self.bent || self.flush(p);
        let (force, slip) = if locked || trial <= threshold {
            (trial, 0.0)
        } else {
            let dx = p.slip(self.depth, trial, k);
            (trial - k * dx, dx)
        };
        let slip_work = if slip > 0.0 {
            0.5 * (r + p.driving_resistance(self.depth + slip)) * slip
        } else {
            0.0
        };
        let u = u_free + w * force * dt;
        self.compression = delta0 - u * dt - slip;
        self.depth = (self.depth + slip).min(p.length);
        self.stuck = slip == 0.0;
        if !self.bent && p.glances(tan_theta) {
            self.glanced = true;
        }
        if !self.bent && p.bends(self.depth, force, tan_theta) {
            self.bent = true;
        }
        NailStep {
            force,
            slip,
            slip_work,
        }
    }

    /// The face has left the head: the slider at rest, the contact's obliquity forgotten.
    pub fn release(&mut self) {
        self.compression = 0.0;
        self.stuck = true;
        self.obliquity = None;
    }

    /// A quasi-static pull on the head of `force` (N, outward; a claw, an adhesion): the nail
    /// backs out only beyond the holding resistance `R_b(x_p)`; since `R_b` falls as it backs
    /// out, a pull beyond it draws the nail out whole. Returns the distance it backed out (m).
    pub fn pull(&mut self, p: &NailParams, force: f64) -> f64 {
        if force <= p.holding_resistance(self.depth) {
            return 0.0;
        }
        let out = self.depth;
        self.depth = 0.0;
        self.stuck = true;
        out
    }
}
