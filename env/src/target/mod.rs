//! What the hammer strikes: one kind of thing the simulator steps without knowing its internals
//! (docs/architecture.md, "Targets"). A target owns its per-episode state; the arm's side of the
//! contact (its free separation speed along the target's normal and its Delassus scalar) is all
//! it is told, and the impulse over the step is all it answers.
//!
//! - `loadcell.rs`: [`LoadCellTarget`], the plate on its spring (the calibration target), the
//!   same arithmetic as [`crate::reduced::ReducedWorld::step_impulse_held`];
//! - `nail.rs`: [`NailTarget`], the nail in wood ([`crate::nail`]).
//!
//! A third target (an inclined plate, a chisel, a rivet) is a new file implementing [`Target`].

mod loadcell;
mod nail;

pub use loadcell::LoadCellTarget;
pub use nail::NailTarget;

use nalgebra::Vector3;

use crate::model::JointVec;
use crate::reduced::{ContactTerms, ReducedWorld};

/// A struck object, stepped by the simulator along with the arm. A target is a small `Copy`
/// value: a contact step returns the advanced target beside the impulse, so an integrator that
/// solves a step twice (the gripped hammer's slip, `reduced/grip.rs`) keeps the one it takes.
pub trait Target: Copy {
    /// Outward unit normal of the struck surface (world): the contact's direction.
    fn normal(&self) -> Vector3<f64>;
    /// Signed gap (m) from the face's crown centered at `crown` (m, world) to the surface along
    /// the normal, as the target is now; `+inf` where no contact is possible.
    fn gap(&self, crown: &Vector3<f64>) -> f64;
    /// One step of `dt` (s) in possible contact: `gap` from [`Target::gap`] at the step's start,
    /// `u_arm` the crown's free separation speed along the normal over the step (m/s, < 0
    /// closing), `w_arm` the arm's Delassus scalar along it (1/kg), `tan_theta` the crown's
    /// tangential to normal speed. Returns the contact impulse on the arm along the normal
    /// (N s, >= 0) and the target at the step's end.
    fn contact(&self, gap: f64, u_arm: f64, w_arm: f64, tan_theta: f64, dt: f64) -> (f64, Self);
    /// One step of `dt` (s) with no contact possible.
    fn flight(&mut self, dt: f64);
    /// What the target reads (N): the load cell's tared spring force, the nail's contact force.
    fn force(&self) -> f64;
    /// Speed of the struck surface along the normal (m/s): the stepping's probe.
    fn surface_speed(&self) -> f64;
}

/// One impulse step of `dt` (s) of the rigid-mount arm in `world` on `target`: semi-implicit
/// Euler under the joint torques `tau` (N m, held) on the held `terms` (built along the target's
/// normal), the target's impulse on the arm through `J_n`. Returns the impulse (N s). On the
/// load cell it is [`ReducedWorld::step_impulse_held`], bit for bit (`env/tests/target.rs`).
pub fn impulse_step<T: Target>(
    world: &mut ReducedWorld,
    terms: &ContactTerms,
    target: &mut T,
    tau: &JointVec,
    dt: f64,
) -> f64 {
    let qd_free = world.qd + terms.mass.solve(&(tau - terms.bias)) * dt;
    let crown = terms.crown + terms.crown_jacobian * (world.q - terms.q);
    let gap = target.gap(&crown);
    let u_arm = terms.jn.dot(&qd_free);
    let v = terms.crown_jacobian * qd_free;
    let tangential = (v - target.normal() * u_arm).norm();
    let tan_theta = tangential / u_arm.abs().max(1e-12);
    let (impulse, next) = target.contact(gap, u_arm, terms.w_arm, tan_theta, dt);
    *target = next;
    world.qd = qd_free + terms.minv_jn * impulse;
    world.q += world.qd * dt;
    impulse
}
