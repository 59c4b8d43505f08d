//! A physics step: the joint torques, the implicit torque-sensor springs and the load-cell spring
//! (implicit on coarse steps, explicit on fine ones).

use rapier3d_f64::prelude::*;

use super::convert::vec;
use super::{ANG_X, World};

use crate::model::{DOF, JointVec};

impl World {
    /// Integrates the joints' torque-sensor springs implicitly: joint `i` with `stiffness[i] > 0`
    /// (N m/rad) gets rapier's implicit joint spring and a joint damping of `damping[i]`
    /// (N m s/rad), and is then driven by [`World::step_sensed`]; joints with zero stiffness keep
    /// the explicit torque of [`World::step`].
    pub fn set_sensor_springs(&mut self, stiffness: &JointVec, damping: &JointVec) {
        self.sensor_stiffness = *stiffness;
        let link_ids = self.link_ids;
        let mb = self
            .physics
            .multibody_joints
            .get_multibody_mut(self.arm)
            .expect("arm multibody");
        for i in 0..DOF {
            let link = mb.link_mut(link_ids[i]).expect("link");
            let (k, d) = if stiffness[i] > 0.0 {
                (stiffness[i], damping[i])
            } else {
                (0.0, 0.0)
            };
            link.joint.set_spring(ANG_X, k, 0.0);
            let dof = link.assembly_id();
            mb.damping_mut()[dof] = d;
        }
    }

    /// One step of `dt` (s) with the torque sensors of [`World::set_sensor_springs`] implicit:
    /// joint `i` with a sensor spring gets `tau_J = k (theta_i - q_i+) + d (dtheta_i - qd_i+)`,
    /// backward Euler at the step's end (`q+ = q + dt qd+`) with the motor side at its new
    /// position `theta_i` (rad) and velocity `dtheta_i` (rad/s) from the gear step (the spring's
    /// rest at `theta_i`, the damper implicit, `d dtheta_i` explicit); the other joints get the
    /// explicit torque `tau[i]` (N m). This is the reduced grip world's link-side step: the gear's
    /// `tau_J` taken at the step's start, corrected by `-(k dt + d) (qd+ - qd)`.
    pub fn step_sensed(&mut self, tau: &JointVec, theta: &JointVec, dtheta: &JointVec, dt: f64) {
        let link_ids = self.link_ids;
        let k = self.sensor_stiffness;
        let mb = self
            .physics
            .multibody_joints
            .get_multibody_mut(self.arm)
            .expect("arm multibody");
        let mut applied = *tau;
        for i in 0..DOF {
            if k[i] > 0.0 {
                let link = mb.link_mut(link_ids[i]).expect("link");
                link.joint.set_spring(ANG_X, k[i], theta[i]);
                let dof = link.assembly_id();
                applied[i] = mb.damping()[dof] * dtheta[i];
            }
        }
        self.step(&applied, dt);
    }

    /// Advances the world by `dt` (s) with joint torques `tau` (N m) held over the step.
    pub fn step(&mut self, tau: &JointVec, dt: f64) {
        for h in &self.links {
            self.physics.bodies[*h].reset_torques(false);
        }
        for i in 0..DOF {
            let t = self.axes[i] * tau[i];
            self.physics.bodies[self.links[i + 1]].add_torque(t, false);
            self.physics.bodies[self.links[i]].add_torque(-t, false);
        }
        self.apply_loadcell_spring(dt);
        let phi0 = self.mount_state().0;
        self.physics.integration_parameters.dt = dt;
        self.physics.step();
        self.advance_slip(phi0, dt);
        self.refresh_axes();
    }

    /// Chooses the load-cell spring's integration for a step of `dt`: implicit (rapier's motor)
    /// when `omega dt >= 1`, explicit (symplectic) force otherwise.
    pub(super) fn apply_loadcell_spring(&mut self, dt: f64) {
        let Some(c) = &self.cell else { return };
        let explicit = c.params.omega() * dt < 1.0;
        let (k, d) = (c.params.spring.stiffness, c.params.spring.damping);
        let mb = self
            .physics
            .multibody_joints
            .get_multibody_mut(c.mb)
            .expect("plate multibody");
        if Some(explicit) != self.explicit_spring {
            let link = mb.link_mut(c.link).expect("plate link");
            // A motor with zero gains would still be a hard velocity constraint: switch it off
            // through its force bound instead.
            link.joint
                .data
                .set_motor_position(JointAxis::LinX, 0.0, k, d);
            link.joint
                .data
                .set_motor_max_force(JointAxis::LinX, if explicit { 0.0 } else { f64::INFINITY });
            self.explicit_spring = Some(explicit);
        }
        let body = &mut self.physics.bodies[c.body];
        body.reset_forces(false);
        if explicit {
            let link = mb.link(c.link).expect("plate link");
            let x = link.joint.coords()[0];
            let v = mb.generalized_velocity()[link.assembly_id()];
            let f = -k * x - d * v;
            body.add_force(vec(&(c.normal * f)), false);
        }
    }
}
