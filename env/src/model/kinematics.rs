//! Forward kinematics of every link frame and the world-aligned flange Jacobian.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::{DOF, Jacobian, JointVec, RobotModel};

/// World poses of link frames 1..7 and of the flange, plus each joint's world axis and origin.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// World pose of link frame `i + 1` (`links[6]` = link7).
    pub links: [Isometry3<f64>; DOF],
    /// World pose of the flange (link8).
    pub flange: Isometry3<f64>,
    /// World direction of joint `i`'s axis.
    pub axes: [Vector3<f64>; DOF],
    /// Pose of link frame `i + 1` in link frame `i` at the joint angle ([`joint_transform`]).
    pub local: [Isometry3<f64>; DOF],
}

/// Flange position (m, world) and rotation (flange axes to world).
#[derive(Clone, Copy, Debug)]
pub struct FlangePose {
    /// Position of the flange origin in the world frame (m).
    pub position: Vector3<f64>,
    /// Rotation: `p_world = R p_flange + position`.
    pub rotation: Matrix3<f64>,
}

/// Pose of joint `i`'s child frame in its parent frame at joint angle `q` (rad).
pub fn joint_transform(model: &RobotModel, i: usize, q: f64) -> Isometry3<f64> {
    let j = &model.joints[i];
    j.origin
        * Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_scaled_axis(j.axis * q),
        )
}

impl Kinematics {
    /// Forward kinematics at `q` (rad).
    pub fn new(model: &RobotModel, q: &JointVec) -> Self {
        let mut links = [Isometry3::identity(); DOF];
        let mut axes = [Vector3::zeros(); DOF];
        let mut local = [Isometry3::identity(); DOF];
        let mut t = Isometry3::identity();
        for i in 0..DOF {
            local[i] = joint_transform(model, i, q[i]);
            t *= local[i];
            links[i] = t;
            axes[i] = t.rotation * model.joints[i].axis;
        }
        Self {
            links,
            flange: t * model.flange,
            axes,
            local,
        }
    }

    /// The flange pose.
    pub fn flange_pose(&self) -> FlangePose {
        FlangePose {
            position: self.flange.translation.vector,
            rotation: *self.flange.rotation.to_rotation_matrix().matrix(),
        }
    }

    /// 6x7 geometric Jacobian of the world point `p` (rigidly attached to link7), world-aligned,
    /// rows `[v; w]` (m/s and rad/s per rad/s).
    pub fn point_jacobian(&self, p: &Vector3<f64>) -> Jacobian {
        let mut jac = Jacobian::zeros();
        for i in 0..DOF {
            let a = self.axes[i];
            let o = self.links[i].translation.vector;
            let v = a.cross(&(p - o));
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&a);
        }
        jac
    }
}

/// Flange pose at `q`.
pub fn forward_kinematics(model: &RobotModel, q: &JointVec) -> FlangePose {
    Kinematics::new(model, q).flange_pose()
}

/// The 6x7 world-aligned geometric Jacobian of the flange origin at `q`, rows `[v; w]`.
pub fn flange_jacobian(model: &RobotModel, q: &JointVec) -> Jacobian {
    let k = Kinematics::new(model, q);
    k.point_jacobian(&k.flange.translation.vector)
}
