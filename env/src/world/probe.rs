//! What the world reads out: the load cell's force, the head-plate probe of the adaptive
//! stepping, the poses and the finiteness check.

use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::prelude::*;

use super::convert::{iso, na, vec};
use super::{ContactProbe, World};

use crate::model::DOF;

impl World {
    /// Load-cell reading (N): the tared spring force, positive in compression.
    pub fn loadcell_force(&self) -> f64 {
        let Some(c) = &self.cell else { return 0.0 };
        let mb = self
            .physics
            .multibody_joints
            .get_multibody(c.mb)
            .expect("plate multibody");
        let link = mb.link(c.link).expect("plate link");
        let x = link.joint.coords()[0];
        let v = mb.generalized_velocity()[link.assembly_id()];
        -(c.params.spring.stiffness * (x - c.x_rest) + c.params.spring.damping * v)
    }

    /// Gap, closing speed and plate speed of the head against the load cell.
    pub fn contact_probe(&self) -> Option<ContactProbe> {
        let (h, c) = (self.hammer.as_ref()?, self.cell.as_ref()?);
        let hb = &self.physics.bodies[h.body];
        let crown = hb.position().transform_point(vec(&h.crown));
        let contact_point = crown - vec(&c.normal) * h.radius;
        self.probe_point(&na(crown), &na(hb.velocity_at_point(contact_point)))
    }

    /// The same for a face crown centered at `crown` (m, world) whose lowest point (toward the
    /// plate) moves at `velocity` (m/s, world), against the plate as it is now.
    pub fn probe_point(
        &self,
        crown: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Option<ContactProbe> {
        let (h, c) = (self.hammer.as_ref()?, self.cell.as_ref()?);
        let pb = &self.physics.bodies[c.body];
        let gap = (crown - na(pb.position().translation)).dot(&c.normal) - h.radius;
        let v_plate = na(pb.linvel());
        Some(ContactProbe {
            gap,
            closing_speed: -(velocity - v_plate).dot(&c.normal),
            plate_speed: v_plate.dot(&c.normal),
        })
    }

    /// Outward normal of the load cell (world), if any.
    pub fn loadcell_normal(&self) -> Option<Vector3<f64>> {
        self.cell.as_ref().map(|c| c.normal)
    }

    /// World pose of the face crown center (for rendering and checks).
    pub fn crown_position(&self) -> Option<Vector3<f64>> {
        let h = self.hammer.as_ref()?;
        Some(na(self.physics.bodies[h.body]
            .position()
            .transform_point(vec(&h.crown))))
    }

    /// World poses of the link frames 1..7 (as rapier simulates them).
    pub fn link_poses(&self) -> [Isometry3<f64>; DOF] {
        std::array::from_fn(|i| iso(self.physics.bodies[self.links[i + 1]].position()))
    }

    /// World pose of the load cell's rest surface frame, if any.
    pub fn loadcell_surface(&self) -> Option<Isometry3<f64>> {
        self.cell.as_ref().map(|c| c.surface)
    }

    /// Degrees of freedom of the arm multibody (7, plus 1 with a compliant mount).
    pub fn arm_ndofs(&self) -> usize {
        self.arm_mb().ndofs()
    }

    /// True if every state variable is finite.
    pub fn is_finite(&self) -> bool {
        self.q()
            .iter()
            .chain(self.qd().iter())
            .all(|v| v.is_finite())
            && self.loadcell_force().is_finite()
    }
}
