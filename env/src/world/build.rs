//! The world built from the model: the arm multibody, the hammer (rigid or on its compliant
//! mount) and the spring-mounted load cell.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use super::convert::{mass_properties, pose, vec};
use super::{ANG_X, CellParts, HammerParts, MountPreload, Slider, World};

use crate::error::{Error, Result};
use crate::hammer::{HammerParams, MountKind};
use crate::loadcell::LoadCellParams;
use crate::model::{DOF, Inertial, JointVec, RobotModel, quaternion_pose};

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
}
