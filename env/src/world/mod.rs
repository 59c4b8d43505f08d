//! The rapier world: the FR3 as a multibody (f64), the hammer, and the spring-mounted load cell.
//!
//! Choices (see `docs/research/rapier_facts.md`):
//! - each joint is a revolute multibody joint whose free axis (rapier's joint-frame X) is mapped
//!   onto the link's +z; rapier's default joint damping is removed; the arm has no colliders
//!   except the hammer face, so there is no self-collision;
//! - joint torques are applied as equal and opposite body torques on child and parent link,
//!   which rapier maps through `J^T` onto exactly that joint (it has no generalized-force API);
//! - the load cell is a plate on a prismatic joint along its normal. rapier's contact is rigid,
//!   so the plate spring is what makes the impact finite. The spring is applied by rapier's
//!   implicit (force-based) joint motor on coarse steps, where `omega dt > 1`, and as an
//!   explicit force on fine steps (`omega dt << 1`), where implicit Euler would damp the
//!   ringing plate numerically and bias the peak force low;
//! - the compliant mount (the gripped hammer) is a revolute joint about the flange z axis (joint
//!   7's axis) whose torsional spring and damper are rapier's implicit joint spring and joint
//!   damping: both enter the multibody's mass matrix (`M + dt d + dt^2 k`), so the step is
//!   backward Euler in them and exact (no iterative constraint solve), the same linearly implicit
//!   Euler step as the reduced world's grip (`crate::reduced::GripWorld`). A grip that slips is
//!   a force-based motor instead, bounded by the slip torque, whose target (the slip) moves when
//!   a step saturates it (a Coulomb slider in series with the spring, as the reduced world's);
//! - with a compliant mount, the joints' torque-sensor springs are implicit the same way
//!   ([`World::set_sensor_springs`], [`World::step_sensed`]): link 7 alone (6e-5 kg m^2 about its
//!   axis) rings between the sensor spring and the grip at over 1e4 rad/s, which no explicit
//!   step of 250 us or 1 ms survives.

mod convert;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

pub use convert::{iso, na};
use convert::{mass_properties, pose, vec};

use crate::error::{Error, Result};
use crate::hammer::{HammerParams, MountKind};
use crate::loadcell::LoadCellParams;
use crate::model::{DOF, Inertial, JointVec, RobotModel, quaternion_pose};

/// The spatial index of a revolute joint's free axis (angular X) in rapier's joint coordinates.
const ANG_X: usize = 3;

/// Rotation that maps rapier's joint-frame X axis onto +z.
fn x_to_z() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2)
}

/// A revolute joint about +z of the child frame, placed at `origin` in the parent frame.
fn revolute_z(origin: &Isometry3<f64>) -> GenericJoint {
    let r = Isometry3::from_parts(Translation3::identity(), x_to_z());
    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(pose(&(origin * r)))
        .local_frame2(pose(&r))
        .contacts_enabled(false)
        .build()
}

/// The head-plate contact state used by the adaptive stepping.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactProbe {
    /// Signed distance from the face crown to the plate surface along the plate normal (m).
    pub gap: f64,
    /// Closing speed of the crown toward the plate along the normal (m/s; > 0 approaching).
    pub closing_speed: f64,
    /// Speed of the plate along its normal (m/s).
    pub plate_speed: f64,
}

/// The simulated world. Holds rapier's sets; the constant model lives in [`RobotModel`].
pub struct World {
    physics: PhysicsWorld,
    /// Link bodies 0..7 (link0 = fixed base).
    links: [RigidBodyHandle; DOF + 1],
    /// The multibody link index of links 1..7 within the arm multibody.
    link_ids: [usize; DOF],
    arm: MultibodyIndex,
    /// World joint axes, refreshed after every step.
    axes: [Vector; DOF],
    hammer: Option<HammerParts>,
    cell: Option<CellParts>,
    /// How the load-cell spring was applied on the last step (None before the first).
    explicit_spring: Option<bool>,
    /// Torque-sensor stiffness (N m/rad) of each joint integrated implicitly by rapier (0: the
    /// joint's torque is applied explicitly).
    sensor_stiffness: JointVec,
}

#[derive(Clone)]
struct HammerParts {
    /// Body that carries the face collider (link7 when rigid).
    body: RigidBodyHandle,
    /// Multibody link id of the compliant mount's hammer body.
    mount_link: Option<usize>,
    /// Crown center and radius in the body frame.
    crown: Vector3<f64>,
    radius: f64,
    /// Compliant mount: the hammer's mass (kg), its COM in the flange frame (m), the mount's
    /// stiffness (N m/rad) and the flange in link7's frame, for the static deflection at reset.
    preload: Option<MountPreload>,
    /// Compliant mount with a slip torque: the Coulomb slider in series with the spring.
    slider: Option<Slider>,
}

/// The grip's Coulomb slider in series with its spring and damper: rapier's force-based joint
/// motor (stiffness `k_g`, damping `d_g`, target at the slip `s`) bounded by the slip torque. A
/// step that saturates the motor advanced the slip: the elastic element's own backward-Euler step
/// at the slip torque, as in the reduced world's grip.
#[derive(Clone, Copy)]
struct Slider {
    /// Slip torque `T_s` (N m).
    torque: f64,
    stiffness: f64,
    damping: f64,
    /// How far the hammer has slipped (rad): the spring's rest.
    slip: f64,
}

#[derive(Clone, Copy)]
struct MountPreload {
    mass: f64,
    com: Vector3<f64>,
    stiffness: f64,
    flange: Isometry3<f64>,
}

#[derive(Clone)]
struct CellParts {
    params: LoadCellParams,
    mb: MultibodyIndex,
    link: usize,
    body: RigidBodyHandle,
    normal: Vector3<f64>,
    surface: Isometry3<f64>,
    /// Rest deflection under gravity along the normal (m), for the tare.
    x_rest: f64,
}

impl World {
    /// Builds the world: the arm of `model`, optionally the hammer and the load cell.
    ///
    /// The arm starts at q = 0 at rest; use [`World::set_arm_state`].
    pub fn new(
        model: &RobotModel,
        hammer: Option<&HammerParams>,
        cell: Option<&LoadCellParams>,
    ) -> Result<Self> {
        let mut physics = PhysicsWorld::new();
        physics.gravity = vec(&model.gravity);
        let ip = &mut physics.integration_parameters;
        ip.num_solver_iterations = 1;
        // rapier's default contact softness (30 Hz, damping ratio 10) acts like a ~3000 N s/m
        // damper in series with the load cell; make the head-plate contact rigid instead, like
        // its joints (1 MHz, critically damped), so the load-cell spring alone sets the impact.
        ip.contact_softness = SpringCoefficients::new(1.0e6, 1.0);
        ip.static_contact_softness = SpringCoefficients::new(1.0e6, 1.0);
        let base = physics.insert_body(RigidBodyBuilder::fixed());
        let mut links = [base; DOF + 1];
        let mut handles = Vec::with_capacity(DOF);
        let rigid_hammer = hammer.filter(|h| h.mount.kind == MountKind::Rigid);
        for i in 0..DOF {
            let mut inertial = model.links[i];
            if i == DOF - 1 {
                if let Some(h) = rigid_hammer {
                    inertial = inertial.combined(&h.inertial().transformed(&model.flange));
                }
            }
            let body = physics.insert_body(
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(mass_properties(&inertial))
                    .can_sleep(false),
            );
            links[i + 1] = body;
            let h = physics
                .insert_multibody_joint(
                    links[i],
                    body,
                    revolute_z(&quaternion_pose(&model.joints[i].origin)),
                )
                .ok_or_else(|| Error::InvalidArgument {
                    what: "world".into(),
                    message: format!("rapier refused joint {}", i + 1),
                })?;
            handles.push(h);
        }
        let mut hammer_parts = None;
        if let Some(h) = hammer {
            let crown_flange = h.crown_center();
            let r = h.head.face_crown_radius;
            let (body, crown, mount_link) = match h.mount.kind {
                MountKind::Rigid => (
                    links[DOF],
                    model.flange.transform_point(&crown_flange.into()).coords,
                    None,
                ),
                MountKind::Compliant => {
                    let body = physics.insert_body(
                        RigidBodyBuilder::dynamic()
                            .additional_mass_properties(mass_properties(&h.inertial()))
                            .can_sleep(false),
                    );
                    // Spring and damper are set on the multibody below (implicit).
                    physics.insert_multibody_joint(
                        links[DOF],
                        body,
                        revolute_z(&quaternion_pose(&model.flange)),
                    );
                    (body, crown_flange, Some(0))
                }
            };
            physics.insert_collider(
                ColliderBuilder::ball(r)
                    .translation(vec(&crown))
                    .density(0.0)
                    .friction(0.0)
                    .restitution(0.0),
                Some(body),
            );
            let preload = (h.mount.kind == MountKind::Compliant).then(|| {
                let inertial = h.inertial();
                MountPreload {
                    mass: inertial.mass,
                    com: inertial.com,
                    stiffness: h.mount.stiffness,
                    flange: quaternion_pose(&model.flange),
                }
            });
            let slider = h
                .mount
                .slip_torque
                .filter(|_| h.mount.kind == MountKind::Compliant)
                .map(|torque| Slider {
                    torque,
                    stiffness: h.mount.stiffness,
                    damping: h.mount.damping,
                    slip: 0.0,
                });
            hammer_parts = Some(HammerParts {
                body,
                mount_link,
                crown,
                radius: r,
                preload,
                slider,
            });
        }
        let mut cell_parts = None;
        if let Some(c) = cell {
            let surface = c.surface_pose();
            let cell_base = physics.insert_body(RigidBodyBuilder::fixed().pose(pose(&surface)));
            let plate_inertial = Inertial::solid_box(
                c.plate.mass,
                Vector3::from(c.plate.size),
                Vector3::new(0.0, 0.0, -0.5 * c.plate.size[2]),
            );
            let plate = physics.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose(&surface))
                    .additional_mass_properties(mass_properties(&plate_inertial))
                    .can_sleep(false),
            );
            let r = pose(&Isometry3::from_parts(Translation3::identity(), x_to_z()));
            let mut joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
                .local_frame1(r)
                .local_frame2(r)
                .contacts_enabled(false)
                .build();
            joint.set_motor_model(JointAxis::LinX, MotorModel::ForceBased);
            physics.insert_multibody_joint(cell_base, plate, joint);
            let half = Vector3::from(c.plate.size) * 0.5;
            physics.insert_collider(
                ColliderBuilder::cuboid(half.x, half.y, half.z)
                    .translation(Vector::new(0.0, 0.0, -half.z))
                    .density(0.0)
                    .friction(0.0)
                    .restitution(0.0),
                Some(plate),
            );
            let normal = c.normal();
            let x_rest = c.plate.mass * model.gravity.dot(&normal) / c.spring.stiffness;
            let id = physics
                .multibody_joints
                .rigid_body_link(plate)
                .copied()
                .expect("plate is a multibody link");
            cell_parts = Some(CellParts {
                params: *c,
                mb: id.multibody,
                link: id.id,
                body: plate,
                normal,
                surface,
                x_rest,
            });
        }
        let first = *physics
            .multibody_joints
            .rigid_body_link(links[1])
            .expect("link1 is a multibody link");
        let mut link_ids = [0; DOF];
        for i in 0..DOF {
            link_ids[i] = physics
                .multibody_joints
                .rigid_body_link(links[i + 1])
                .expect("arm link")
                .id;
        }
        if let Some(hp) = hammer_parts.as_mut() {
            if hp.mount_link.is_some() {
                hp.mount_link = Some(
                    physics
                        .multibody_joints
                        .rigid_body_link(hp.body)
                        .expect("hammer link")
                        .id,
                );
            }
        }
        let mut world = Self {
            physics,
            links,
            link_ids,
            arm: first.multibody,
            axes: [Vector::ZERO; DOF],
            hammer: hammer_parts,
            cell: cell_parts,
            explicit_spring: None,
            sensor_stiffness: JointVec::zeros(),
        };
        let mut mbs = vec![world.arm];
        mbs.extend(world.cell.as_ref().map(|c| c.mb));
        for index in mbs {
            let mb = world
                .physics
                .multibody_joints
                .get_multibody_mut(index)
                .expect("multibody");
            mb.damping_mut().fill(0.0);
        }
        if let (Some(id), Some(h)) = (world.hammer.as_ref().and_then(|h| h.mount_link), hammer) {
            let mb = world
                .physics
                .multibody_joints
                .get_multibody_mut(world.arm)
                .expect("arm multibody");
            let link = mb.link_mut(id).expect("mount link");
            match h.mount.slip_torque {
                // No slip: the implicit joint spring and damper (exact, in the mass matrix).
                None => {
                    link.joint.set_spring(ANG_X, h.mount.stiffness, 0.0);
                    let dof = link.assembly_id();
                    mb.damping_mut()[dof] = h.mount.damping;
                }
                // A slider: the bounded motor (an implicit spring-damper while it holds).
                Some(torque) => {
                    let joint = &mut link.joint.data;
                    joint.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
                    joint.set_motor_position(
                        JointAxis::AngX,
                        0.0,
                        h.mount.stiffness,
                        h.mount.damping,
                    );
                    joint.set_motor_max_force(JointAxis::AngX, torque);
                }
            }
        }
        world.set_arm_state(&JointVec::zeros(), &JointVec::zeros());
        Ok(world)
    }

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

    fn arm_mb(&self) -> &Multibody {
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
    fn set_mount_slip(&mut self, slip: f64) {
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
    fn advance_slip(&mut self, phi0: f64, dt: f64) {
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

    /// Puts the arm at (`q`, `qd`) and the mount at rest at `theta` (rad).
    fn place_arm(&mut self, q: &JointVec, qd: &JointVec, theta: f64) {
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

    fn refresh_axes(&mut self) {
        for i in 0..DOF {
            let rb = &self.physics.bodies[self.links[i + 1]];
            self.axes[i] = rb.position().rotation * Vector::Z;
        }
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
    fn apply_loadcell_spring(&mut self, dt: f64) {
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

/// Joint accelerations (rad/s^2) of the bare arm (no hammer, no load cell) under joint torques
/// `tau` (N m, gravity not compensated), computed by the rapier world: one step of `h` = 1e-7 s
/// from (`q`, `qd`), `qdd = (qd(h) - qd) / h`. Compare with `M^-1 (tau - C qd - g)`.
pub fn forward_dynamics(
    model: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    tau: &JointVec,
) -> Result<JointVec> {
    let mut world = World::new(model, None, None)?;
    world.set_arm_state(q, qd);
    let h = 1e-7;
    world.step(tau, h);
    Ok((world.qd() - qd) / h)
}

impl Clone for World {
    /// A copy of the whole state (bodies, colliders, joints, contacts, islands) with fresh
    /// pipelines: rapier's pipelines hold only per-step scratch buffers (and are not `Clone`).
    fn clone(&self) -> Self {
        let p = &self.physics;
        Self {
            physics: PhysicsWorld {
                gravity: p.gravity,
                integration_parameters: p.integration_parameters,
                physics_pipeline: Default::default(),
                collision_pipeline: Default::default(),
                islands: p.islands.clone(),
                broad_phase: p.broad_phase.clone(),
                narrow_phase: p.narrow_phase.clone(),
                bodies: p.bodies.clone(),
                colliders: p.colliders.clone(),
                impulse_joints: p.impulse_joints.clone(),
                multibody_joints: p.multibody_joints.clone(),
                soft_bodies: p.soft_bodies.clone(),
                ccd_solver: p.ccd_solver.clone(),
            },
            links: self.links,
            link_ids: self.link_ids,
            arm: self.arm,
            axes: self.axes,
            hammer: self.hammer.clone(),
            cell: self.cell.clone(),
            explicit_spring: self.explicit_spring,
            sensor_stiffness: self.sensor_stiffness,
        }
    }
}
