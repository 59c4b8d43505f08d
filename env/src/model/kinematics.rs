//! Forward kinematics of every link frame and the world-aligned flange Jacobian.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::{DOF, Jacobian, JointVec, Pose, RobotModel};

/// World poses of link frames 1..7 and of the flange, plus each joint's world axis and origin.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// World pose of link frame `i + 1` (`links[6]` = link7).
    pub links: [Pose; DOF],
    /// World pose of the flange (link8).
    pub flange: Pose,
    /// World direction of joint `i`'s axis.
    pub axes: [Vector3<f64>; DOF],
    /// Pose of link frame `i + 1` in link frame `i` at the joint angle ([`joint_transform`]).
    pub local: [Pose; DOF],
}

/// Flange position (m, world) and rotation (flange axes to world).
#[derive(Clone, Copy, Debug)]
pub struct FlangePose {
    /// Position of the flange origin in the world frame (m).
    pub position: Vector3<f64>,
    /// Rotation: `p_world = R p_flange + position`.
    pub rotation: Matrix3<f64>,
}

/// The rotation by `angle` (rad) about the unit `axis` (Rodrigues' formula; about +z, every
/// FR3 joint's axis, as the plain `R_z`).
pub fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Rotation3<f64> {
    let (s, c) = angle.sin_cos();
    let m = if *axis == Vector3::z() {
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    } else {
        Matrix3::identity() * c + axis.cross_matrix() * s + axis * axis.transpose() * (1.0 - c)
    };
    Rotation3::from_matrix_unchecked(m)
}

/// Pose of joint `i`'s child frame in its parent frame at joint angle `q` (rad):
/// `origin * Rot(axis, q)`.
pub fn joint_transform(model: &RobotModel, i: usize, q: f64) -> Pose {
    let j = &model.joints[i];
    let r0 = j.origin.rotation.matrix();
    let rotation = if j.axis == Vector3::z() {
        // R0 R_z(q): the first two columns turned by q, the third kept (12 products, not 27).
        let (s, c) = q.sin_cos();
        let (x, y) = (r0.column(0), r0.column(1));
        Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            x * c + y * s,
            y * c - x * s,
            r0.column(2).into_owned(),
        ]))
    } else {
        j.origin.rotation * axis_rotation(&j.axis, q)
    };
    Pose::from_parts(j.origin.translation, rotation)
}

impl Kinematics {
    /// Forward kinematics at `q` (rad).
    pub fn new(model: &RobotModel, q: &JointVec) -> Self {
        let mut links = [Pose::identity(); DOF];
        let mut axes = [Vector3::zeros(); DOF];
        let mut local = [Pose::identity(); DOF];
        let mut t = Pose::identity();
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
            rotation: *self.flange.rotation.matrix(),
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

#[cfg(test)]
mod tests {
    use nalgebra::{Unit, UnitQuaternion};

    use super::*;

    /// The joint transform's `R_z` shortcut equals the origin times the axis rotation.
    #[test]
    fn joint_transform_is_the_origin_times_the_axis_rotation() {
        let model = RobotModel::fr3();
        for i in 0..DOF {
            for q in [-2.5, 0.0, 0.3, 1.9] {
                let j = &model.joints[i];
                let want =
                    j.origin * Pose::from_parts(Default::default(), axis_rotation(&j.axis, q));
                let got = joint_transform(&model, i, q);
                let d = (got.to_homogeneous() - want.to_homogeneous()).abs().max();
                assert!(d < 1e-15, "joint {}: {d:e}", i + 1);
            }
        }
    }

    /// Rodrigues' formula and the `R_z` shortcut against nalgebra's axis-angle quaternion.
    #[test]
    fn axis_rotation_equals_the_axis_angle_quaternion() {
        let axes = [
            Vector3::z(),
            Vector3::x(),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
        ];
        for axis in axes {
            for angle in [-2.9, -0.4, 0.0, 1e-9, 0.7, 3.1] {
                let r = axis_rotation(&axis, angle);
                let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), angle);
                let d = (r.matrix() - q.to_rotation_matrix().matrix()).abs().max();
                assert!(d < 1e-15, "axis {axis:?}, angle {angle}: {d:e}");
            }
        }
    }
}
