//! The constant FR3 model: kinematics, inertials and limits, and the rigid-body algorithms on it.
//!
//! Conventions (as `docs/research/fr3.md`): SI units; world = link0 (base) frame; joint `i` rotates link
//! `i` about its own +z axis; the pose of link `i` in link `i-1` is
//! `Trans(origin_xyz) * Rot(origin_rpy) * Rot_z(q_i)`; the flange (link8) is link7 translated by
//! 0.107 m along its z axis. The model never changes during an episode; per-episode state lives
//! elsewhere.

mod cholesky;
mod crba;
mod forward_dynamics;
mod fr3_file;
mod inertial;
mod kinematics;
mod rnea;

use std::path::Path;

use nalgebra::{Isometry3, IsometryMatrix3, Matrix3, Translation3, UnitQuaternion, Vector3};

pub use cholesky::SpdFactor;
pub(crate) use crba::chain_mass_matrix;
pub use crba::{mass_matrix, mass_matrix_at};
pub use forward_dynamics::{DynamicsTerms, forward_dynamics};
pub use inertial::Inertial;
pub use kinematics::{FlangePose, Kinematics, axis_rotation, flange_jacobian, forward_kinematics};
pub(crate) use rnea::chain_rnea;
pub use rnea::{coriolis, gravity, rnea, rnea_and_gravity, rnea_at};

use crate::config::{Check, ConfigSource};
use crate::error::{Error, Result};

/// Number of arm joints.
pub const DOF: usize = 7;

/// A rigid transform with its rotation as a matrix, `p_parent = R p_child + t` (m): the form
/// the rigid-body algorithms compose and multiply (no quaternion products in the inner loop).
pub type Pose = IsometryMatrix3<f64>;

/// Joint-space vector of the arm.
pub type JointVec = nalgebra::SVector<f64, DOF>;
/// Joint-space matrix of the arm (e.g. the mass matrix).
pub type JointMat = nalgebra::SMatrix<f64, DOF, DOF>;
/// The 6x7 world-aligned flange Jacobian, rows `[v; w]`.
pub type Jacobian = nalgebra::SMatrix<f64, 6, DOF>;

/// One revolute joint: where it sits and how far it may go.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name as in franka_description without the `fr3_` prefix (`joint1` ...).
    pub name: String,
    /// Pose of the child link frame in the parent link frame at q = 0.
    pub origin: Pose,
    /// Rotation axis in the child link frame (unit; +z for every FR3 joint).
    pub axis: Vector3<f64>,
    /// Lower position limit (rad).
    pub q_min: f64,
    /// Upper position limit (rad).
    pub q_max: f64,
    /// Velocity limit (rad/s).
    pub qd_max: f64,
    /// Torque limit (N m).
    pub tau_max: f64,
    /// Torque-rate limit (N m/s), libfranka `kMaxTorqueRate`.
    pub tau_rate_max: f64,
}

/// The constant FR3 model (shared, immutable).
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// Joints 1..7.
    pub joints: [Joint; DOF],
    /// Inertials of links 1..7 (link frames); link7 may carry a rigid payload.
    pub links: [Inertial; DOF],
    /// Pose of the flange (link8) in the link7 frame.
    pub flange: Pose,
    /// Gravity in the world frame (m/s^2), (0, 0, -9.81).
    pub gravity: Vector3<f64>,
    /// FCI control period (s), 1 ms.
    pub control_period: f64,
}

/// Standard gravity used by the reference data (m/s^2).
pub const GRAVITY: f64 = 9.81;

impl RobotModel {
    /// The FR3 from the embedded `configs/fr3.toml`.
    pub fn fr3() -> Self {
        Self::load(&ConfigSource::embedded()).expect("the embedded configs/fr3.toml is valid")
    }

    /// Loads `fr3.toml` from `source` and validates it.
    pub fn load(source: &ConfigSource) -> Result<Self> {
        let (file, raw) = source.load::<fr3_file::Fr3File>("fr3.toml")?;
        Self::from_file(&file, raw)
    }

    fn from_file(file: &Path, raw: fr3_file::Fr3File) -> Result<Self> {
        let check = Check { file };
        if raw.schema_version != 1 {
            return Err(check.fail(
                "schema_version",
                format!("expected 1, found {}", raw.schema_version),
            ));
        }
        if raw.dof != DOF || raw.joint.len() != DOF {
            return Err(check.fail(
                "joint",
                format!(
                    "expected {DOF} [[joint]] tables (dof = {DOF}), found {} (dof = {})",
                    raw.joint.len(),
                    raw.dof
                ),
            ));
        }
        let arm_links: Vec<_> = raw.link.iter().filter(|l| l.name != "link0").collect();
        if arm_links.len() != DOF {
            return Err(check.fail(
                "link",
                format!("expected link1..link7, found {} arm links", arm_links.len()),
            ));
        }
        let _ = (&raw.robot, &raw.joint_names);
        let mut joints = Vec::with_capacity(DOF);
        for (i, j) in raw.joint.iter().enumerate() {
            let key = |k: &str| format!("joint[{i}].{k}");
            check.finite(&key("origin_xyz"), &j.origin_xyz)?;
            for (a, &x) in j.origin_xyz.iter().enumerate() {
                check.within(
                    &key(&format!("origin_xyz[{a}]")),
                    x,
                    ORIGIN_RANGE_M,
                    false,
                    "m",
                )?;
            }
            check.finite(&key("origin_rpy"), &j.origin_rpy)?;
            if j.kind != "revolute" {
                return Err(check.fail(
                    &key("type"),
                    format!("expected \"revolute\", found {:?}", j.kind),
                ));
            }
            let axis = Vector3::from(j.axis);
            if (axis.norm() - 1.0).abs().partial_cmp(&1e-9) != Some(std::cmp::Ordering::Less) {
                return Err(check.fail(
                    &key("axis"),
                    format!("expected a unit vector, found {:?}", j.axis),
                ));
            }
            if j.position_lower.partial_cmp(&j.position_upper) != Some(std::cmp::Ordering::Less) {
                return Err(check.fail(
                    &key("position_lower"),
                    format!(
                        "expected position_lower < position_upper, found {} >= {}",
                        j.position_lower, j.position_upper
                    ),
                ));
            }
            check.positive(&key("velocity_max"), j.velocity_max, "rad/s")?;
            check.positive(&key("torque_max"), j.torque_max, "N m")?;
            check.positive(&key("torque_rate_max"), j.torque_rate_max, "N m/s")?;
            joints.push(Joint {
                name: j.name.clone(),
                origin: pose(j.origin_xyz, j.origin_rpy),
                axis,
                q_min: j.position_lower,
                q_max: j.position_upper,
                qd_max: j.velocity_max,
                tau_max: j.torque_max,
                tau_rate_max: j.torque_rate_max,
            });
        }
        let mut links = Vec::with_capacity(DOF);
        for (i, l) in raw
            .link
            .iter()
            .enumerate()
            .filter(|(_, l)| l.name != "link0")
        {
            let key = format!("link[{i}]");
            for (a, &x) in l.com.iter().enumerate() {
                check.within(&format!("{key}.com[{a}]"), x, COM_RANGE_M, false, "m")?;
            }
            let inertial = link_inertial(l);
            inertial.validate(file, &key)?;
            links.push(inertial);
        }
        check.non_negative("flange.mass", raw.flange.mass, "kg")?;
        check.finite("flange.origin_xyz", &raw.flange.origin_xyz)?;
        for (a, &x) in raw.flange.origin_xyz.iter().enumerate() {
            check.within(
                &format!("flange.origin_xyz[{a}]"),
                x,
                ORIGIN_RANGE_M,
                false,
                "m",
            )?;
        }
        check.positive(
            "global_limits.control_period",
            raw.global_limits.control_period,
            "s",
        )?;
        Ok(Self {
            joints: joints
                .try_into()
                .map_err(|_| Error::config(file, "joint", "expected 7 joints"))?,
            links: links
                .try_into()
                .map_err(|_| Error::config(file, "link", "expected 7 links"))?,
            flange: pose(raw.flange.origin_xyz, raw.flange.origin_rpy),
            gravity: Vector3::new(0.0, 0.0, -GRAVITY),
            control_period: raw.global_limits.control_period,
        })
    }

    /// A copy of this model with `payload` (given in the flange frame) rigidly added to link7.
    pub fn with_payload(&self, payload: &Inertial) -> Self {
        let mut m = self.clone();
        let in_link7 = payload.transformed(&self.flange);
        m.links[DOF - 1] = m.links[DOF - 1].combined(&in_link7);
        m
    }

    /// Torque limits (N m).
    pub fn tau_max(&self) -> JointVec {
        JointVec::from_fn(|i, _| self.joints[i].tau_max)
    }

    /// Velocity limits (rad/s).
    pub fn qd_max(&self) -> JointVec {
        JointVec::from_fn(|i, _| self.joints[i].qd_max)
    }

    /// Checks that `q` is within the position limits; names the first joint outside.
    pub fn check_position_limits(&self, q: &JointVec) -> Result<()> {
        self.position_limit_violation(q)
            .map_or(Ok(()), |m| Err(Error::Infeasible(m)))
    }

    /// The first joint of `q` outside its position limits, as "joint6 at 4.9685 rad is outside
    /// its limits [0.5445, 4.5169]"; `None` if all are within.
    pub fn position_limit_violation(&self, q: &JointVec) -> Option<String> {
        self.joints.iter().enumerate().find_map(|(i, j)| {
            (q[i] < j.q_min || q[i] > j.q_max).then(|| {
                format!(
                    "{} at {:.4} rad is outside its limits [{:.4}, {:.4}]",
                    j.name, q[i], j.q_min, j.q_max
                )
            })
        })
    }
}

/// The mass properties of link0 (the fixed base) in `fr3.toml` of `source`; they never enter the
/// joint-space dynamics (an exported scene carries them, e.g. [`crate::mjcf`]).
pub fn base_inertial(source: &ConfigSource) -> Result<Inertial> {
    let (file, raw) = source.load::<fr3_file::Fr3File>("fr3.toml")?;
    let (i, l) = raw
        .link
        .iter()
        .enumerate()
        .find(|(_, l)| l.name == "link0")
        .ok_or_else(|| Error::config(&file, "link", "expected a [[link]] named link0"))?;
    let inertial = link_inertial(l);
    inertial.validate(&file, &format!("link[{i}]"))?;
    Ok(inertial)
}

/// Plausible joint and flange offsets (m, each coordinate; the FR3's are below 0.4 m): a typo
/// (`1e300`) is named here instead of a mass matrix that "lost positive definiteness".
const ORIGIN_RANGE_M: (f64, f64) = (-2.0, 2.0);
/// Plausible link centres of mass (m, each coordinate, in the link frame; the FR3's within 0.1 m).
const COM_RANGE_M: (f64, f64) = (-1.0, 1.0);

fn link_inertial(l: &fr3_file::LinkEntry) -> Inertial {
    let t = &l.inertia;
    Inertial {
        mass: l.mass,
        com: Vector3::from(l.com),
        inertia: Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        ),
    }
}

/// [`isometry`] as a [`Pose`] (the rotation matrix of the same roll-pitch-yaw).
pub fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
    let iso = isometry(xyz, rpy);
    Pose::from_parts(iso.translation, iso.rotation.to_rotation_matrix())
}

/// A [`Pose`] with its rotation as a unit quaternion (for rapier and the MJCF export).
pub fn quaternion_pose(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

/// `Trans(xyz) * Rot(rpy)` with URDF fixed-axis roll-pitch-yaw, `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn isometry(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}
