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
//!
//! The files: `build.rs` (the world built from the model, hammer and load cell), `state.rs` (the
//! arm's joint state), `mount.rs` (the compliant mount: deflection, slip, static equilibrium),
//! `step.rs` (a physics step, with the sensor springs and the load-cell spring) and `probe.rs`
//! (the load cell's reading, the head-plate probe and the poses); `convert.rs` converts between
//! nalgebra and rapier's types.

mod build;
mod convert;
mod mount;
mod probe;
mod state;
mod step;

use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::prelude::*;

pub use convert::{iso, na};

use crate::error::Result;
use crate::loadcell::LoadCellParams;
use crate::model::{DOF, JointVec, RobotModel};

/// The spatial index of a revolute joint's free axis (angular X) in rapier's joint coordinates.
const ANG_X: usize = 3;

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
