//! The face of the hammer on the nail head: the geometry the reduced world's contact needs (the
//! crown over the head, the gap along the axis). The arm is stepped on it by
//! [`crate::target::impulse_step`] with a [`crate::target::NailTarget`], and sees the nail's
//! force through the contact's normal row `J_n = axis^T J_c` as it sees the plate's impulse.
//!
//! The face-head contact is frictionless on the arm, as the plate's: the tangential force that
//! friction would carry enters only the nail's bending and glancing checks, through the face's
//! tangential to normal speed at the contact (docs/nail.md, limits).

use nalgebra::Vector3;

use super::NailParams;
use crate::hammer::HammerParams;
use crate::reduced::ContactGeometry;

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
    /// what [`crate::reduced::ContactTerms::new`] reads to build the arm's terms along the nail's axis.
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
}
