//! The compliant mount of the gripped hammer: its deflection, the grip's slip and the static
//! deflection at a posture.

use nalgebra::Vector3;
use rapier3d_f64::prelude::*;

use super::convert::{iso, na};
use super::{ANG_X, World};

use crate::model::DOF;

impl World {
    /// Compliant-mount deflection (rad) and rate (rad/s); zero for a rigid mount.
    pub fn mount_state(&self) -> (f64, f64) {
        match self.hammer.as_ref().and_then(|h| h.mount_link) {
            None => (0.0, 0.0),
            Some(id) => {
                let mb = self.arm_mb();
                let link = mb.link(id).expect("mount link");
                (
                    link.joint.coords()[3],
                    mb.generalized_velocity()[link.assembly_id()],
                )
            }
        }
    }

    /// How far the hammer has slipped in the gripper (rad); zero without a slip torque.
    pub fn mount_slip(&self) -> f64 {
        self.hammer
            .as_ref()
            .and_then(|h| h.slider)
            .map_or(0.0, |s| s.slip)
    }

    /// Sets the slider's slip (rad), the rest of the grip's spring.
    pub(super) fn set_mount_slip(&mut self, slip: f64) {
        let Some(h) = self.hammer.as_mut() else {
            return;
        };
        let (Some(slider), Some(id)) = (h.slider.as_mut(), h.mount_link) else {
            return;
        };
        slider.slip = slip;
        let s = *slider;
        let mb = self
            .physics
            .multibody_joints
            .get_multibody_mut(self.arm)
            .expect("arm multibody");
        let joint = &mut mb.link_mut(id).expect("mount").joint.data;
        joint.set_motor_position(JointAxis::AngX, slip, s.stiffness, s.damping);
    }

    /// After a step of `dt` (s) from the grip angle `phi0` (rad): if the slider's motor
    /// saturated (the spring and damper at the step's end would carry more than the slip torque),
    /// the slip advances so that the elastic element carries exactly the slip torque.
    pub(super) fn advance_slip(&mut self, phi0: f64, dt: f64) {
        let Some(s) = self.hammer.as_ref().and_then(|h| h.slider) else {
            return;
        };
        let (phi1, phid1) = self.mount_state();
        let held = s.stiffness * (phi1 - s.slip) + s.damping * phid1;
        if held.abs() > s.torque && dt > 0.0 {
            let ts = held.signum() * s.torque;
            let e0 = phi0 - s.slip;
            let e1 = (ts + s.damping / dt * e0) / (s.stiffness + s.damping / dt);
            self.set_mount_slip(phi1 - e1);
        }
    }

    /// Sets the compliant mount's deflection `theta` (rad) and rate (rad/s), the arm as it is;
    /// does nothing for a rigid mount. (For tests of the grip alone.)
    pub fn set_mount_state(&mut self, theta: f64, rate: f64) {
        let Some(id) = self.hammer.as_ref().and_then(|h| h.mount_link) else {
            return;
        };
        let mb = self
            .physics
            .multibody_joints
            .get_multibody_mut(self.arm)
            .expect("arm multibody");
        let link = mb.link(id).expect("mount");
        let dof = link.assembly_id();
        let mut disp = vec![0.0; mb.ndofs()];
        disp[dof] = theta - link.joint.coords()[ANG_X];
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut()[dof] = rate;
        mb.forward_kinematics(&self.physics.bodies, true);
        mb.update_rigid_bodies(&mut self.physics.bodies, true);
        let saved = self.physics.integration_parameters.dt;
        self.physics.integration_parameters.dt = 0.0;
        self.physics.step();
        self.physics.integration_parameters.dt = saved;
        self.refresh_axes();
    }

    /// The compliant mount's static deflection (rad) at the arm's current posture: the angle
    /// about the flange axis where the spring holds the hammer's weight, `k theta = tau_g(theta)`
    /// (fixed-point iteration; `m g |c| << k`). `None` for a rigid mount.
    pub fn mount_equilibrium(&self) -> Option<f64> {
        let p = self.hammer.as_ref()?.preload?;
        let link7 = iso(self.physics.bodies[self.links[DOF]].position());
        let flange = link7 * p.flange;
        let axis = flange.rotation * Vector3::z();
        let g = na(self.physics.gravity);
        let mut theta = 0.0;
        for _ in 0..20 {
            let rot = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
            let r = flange.rotation * (rot * p.com);
            theta = r.cross(&(g * p.mass)).dot(&axis) / p.stiffness;
        }
        Some(theta)
    }
}
