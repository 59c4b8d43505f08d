//! The face of the rigid-mount hammer on the nail in the reduced world ([`crate::reduced`]): the
//! arm's dynamics held over short steps ([`ContactTerms`]) and the nail's contact step
//! ([`NailState::step`]) along its axis. The arm sees the nail's force through the contact's
//! normal row `J_n = axis^T J_c` as it sees the plate's impulse.
//!
//! The face-head contact is frictionless on the arm, as the plate's: the tangential force that
//! friction would carry enters only the nail's bending and glancing checks, through the face's
//! tangential to normal speed at the contact (docs/nail.md, limits).

use nalgebra::Vector3;

use super::{NailParams, NailState, NailStep};
use crate::hammer::HammerParams;
use crate::model::JointVec;
use crate::reduced::{ContactGeometry, ContactTerms, ReducedWorld};

/// The constant geometry of the face on the nail.
#[derive(Clone, Copy, Debug)]
pub struct NailContact {
    /// The nail.
    pub params: NailParams,
    /// Crown center in the flange frame (m).
    pub crown_flange: Vector3<f64>,
    /// Crown radius (m).
    pub radius: f64,
}

impl NailContact {
    /// The face of `hammer` on the nail `params`.
    pub fn new(hammer: &HammerParams, params: &NailParams) -> Self {
        Self {
            params: *params,
            crown_flange: hammer.crown_center(),
            radius: hammer.head.face_crown_radius,
        }
    }

    /// The contact frame as the reduced world's [`ContactGeometry`] (crown, axis as the normal):
    /// what [`ContactTerms::new`] reads to build the arm's terms along the nail's axis.
    pub fn geometry(&self) -> ContactGeometry {
        let axis = self.params.axis;
        let t0 = axis.cross(&Vector3::x());
        let t0 = if t0.norm() > 1e-6 {
            t0.normalize()
        } else {
            axis.cross(&Vector3::y()).normalize()
        };
        ContactGeometry {
            crown_flange: self.crown_flange,
            radius: self.radius,
            surface: self.params.entry_point,
            normal: axis,
            tangents: [t0, axis.cross(&t0)],
            half_extent: [self.params.head_radius; 2],
            thickness: self.params.length,
            plate_mass: f64::INFINITY,
            stiffness: self.params.quake_stiffness,
            damping: self.params.quake_damping,
            x_rest: 0.0,
        }
    }

    /// Gap (m) from the crown centered at `crown` (m, world) to the nail head's unloaded position
    /// along the axis at embedment `depth`; `+inf` where the crown is not over the head.
    pub fn gap(&self, crown: &Vector3<f64>, depth: f64) -> f64 {
        let d = crown - self.params.head_point(depth);
        let along = d.dot(&self.params.axis);
        let lateral = (d - self.params.axis * along).norm();
        if lateral <= self.params.head_radius {
            along - self.radius
        } else {
            f64::INFINITY
        }
    }

    /// One step of `dt` (s) of the arm in `world` under the joint torques `tau` (N m, held) on
    /// the held `terms` (built on [`NailContact::geometry`]) with the nail's contact: semi-implicit
    /// Euler of the arm, the nail's force as the contact impulse.
    pub fn step(
        &self,
        world: &mut ReducedWorld,
        terms: &ContactTerms,
        nail: &mut NailState,
        tau: &JointVec,
        dt: f64,
    ) -> NailStep {
        let qd_free = world.qd + terms.mass.solve(&(tau - terms.bias)) * dt;
        let crown = terms.crown + terms.crown_jacobian * (world.q - terms.q);
        let gap = self.gap(&crown, nail.depth);
        let v = terms.crown_jacobian * qd_free;
        let u_free = v.dot(&self.params.axis);
        let tangential = (v - self.params.axis * u_free).norm();
        let tan_theta = tangential / u_free.abs().max(1e-12);
        let step = nail.step(&self.params, gap, u_free, terms.w_arm, tan_theta, dt);
        world.qd = qd_free + terms.minv_jn * (step.force * dt);
        world.q += world.qd * dt;
        step
    }
}
