//! The arm's joint state: read, set (with the mount and plate at rest) and placed.

use rapier3d_f64::prelude::*;

use super::World;

use crate::model::{DOF, JointVec};

impl World {
    pub(super) fn arm_mb(&self) -> &Multibody {
        self.physics
            .multibody_joints
            .get_multibody(self.arm)
            .expect("arm multibody")
    }

    /// Joint positions (rad).
    pub fn q(&self) -> JointVec {
        let mb = self.arm_mb();
        JointVec::from_fn(|i, _| mb.link(self.link_ids[i]).expect("link").joint.coords()[3])
    }

    /// Joint velocities (rad/s).
    pub fn qd(&self) -> JointVec {
        let mb = self.arm_mb();
        let v = mb.generalized_velocity();
        JointVec::from_fn(|i, _| v[mb.link(self.link_ids[i]).expect("link").assembly_id()])
    }

    /// Sets the arm's joint positions and velocities, the mount at rest at its static deflection,
    /// and the plate at rest at its loaded equilibrium.
    pub fn set_arm_state(&mut self, q: &JointVec, qd: &JointVec) {
        if let Some(c) = &self.cell {
            let mb = self
                .physics
                .multibody_joints
                .get_multibody_mut(c.mb)
                .expect("plate multibody");
            let link = mb.link(c.link).expect("plate link");
            let mut disp = vec![0.0; mb.ndofs()];
            disp[link.assembly_id()] = c.x_rest - link.joint.coords()[0];
            mb.apply_displacements(&disp);
            mb.generalized_velocity_mut().fill(0.0);
            mb.forward_kinematics(&self.physics.bodies, true);
            mb.update_rigid_bodies(&mut self.physics.bodies, true);
        }
        self.set_arm_joints(q, qd);
    }

    /// Sets the arm's joint positions and velocities and the mount at rest at its static
    /// deflection under gravity ([`World::mount_equilibrium`]; rigid: none); leaves the load cell
    /// as it is (the hand-over from the free-flight integrator).
    pub fn set_arm_joints(&mut self, q: &JointVec, qd: &JointVec) {
        self.place_arm(q, qd, 0.0);
        if let Some(theta) = self.mount_equilibrium() {
            self.place_arm(q, qd, theta);
            // A slider holds at most its slip torque: the rest of the deflection has slipped.
            if let Some(s) = self.hammer.as_ref().and_then(|h| h.slider) {
                let held = s.torque / s.stiffness;
                self.set_mount_slip(theta - theta.clamp(-held, held));
            }
        }
        // Sync collider poses with a zero-length step.
        let saved = self.physics.integration_parameters.dt;
        self.physics.integration_parameters.dt = 0.0;
        self.physics.step();
        self.physics.integration_parameters.dt = saved;
        self.refresh_axes();
    }

    /// Puts the arm at (`q`, `qd`) and the mount at rest at `theta` (rad).
    pub(super) fn place_arm(&mut self, q: &JointVec, qd: &JointVec, theta: f64) {
        let link_ids = self.link_ids;
        let mount = self.hammer.as_ref().and_then(|h| h.mount_link);
        let mb = self
            .physics
            .multibody_joints
            .get_multibody_mut(self.arm)
            .expect("arm multibody");
        let n = mb.ndofs();
        let mut disp = vec![0.0; n];
        let mut vel = nalgebra::DVector::zeros(n);
        for i in 0..DOF {
            let link = mb.link(link_ids[i]).expect("link");
            disp[link.assembly_id()] = q[i] - link.joint.coords()[3];
            vel[link.assembly_id()] = qd[i];
        }
        if let Some(id) = mount {
            let link = mb.link(id).expect("mount");
            disp[link.assembly_id()] = theta - link.joint.coords()[3];
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().copy_from(&vel);
        mb.forward_kinematics(&self.physics.bodies, true);
        mb.update_rigid_bodies(&mut self.physics.bodies, true);
    }

    pub(super) fn refresh_axes(&mut self) {
        for i in 0..DOF {
            let rb = &self.physics.bodies[self.links[i + 1]];
            self.axes[i] = rb.position().rotation * Vector::Z;
        }
    }
}
