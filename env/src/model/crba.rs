//! Composite rigid body algorithm (Walker and Orin 1982; Featherstone 2008, ch. 6): the joint-space
//! mass matrix `M(q)`, for the serial chain, with spatial quantities in world coordinates.
//!
//! Spatial motion `V = [w; v_O]` (angular velocity, velocity of the body point at the world
//! origin); joint `i`'s motion subspace is `S_i = [a_i; o_i x a_i]` (world axis `a_i` through
//! `o_i`); the composite inertia `I^c_j` of links `j..7` gives `M_ij = S_i^T I^c_max(i,j) S_j`.

use nalgebra::{Matrix3, Matrix6, Vector6};

use super::kinematics::Kinematics;
use super::{DOF, JointMat, JointVec, RobotModel};

fn skew(v: &nalgebra::Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// The joint-space mass matrix `M(q)` (kg m^2), symmetric positive definite.
pub fn mass_matrix(model: &RobotModel, q: &JointVec) -> JointMat {
    mass_matrix_at(model, &Kinematics::new(model, q))
}

/// [`mass_matrix`] at the configuration whose kinematics `k` are already computed.
pub fn mass_matrix_at(model: &RobotModel, k: &Kinematics) -> JointMat {
    let mut s = [Vector6::zeros(); DOF];
    let mut composite = [Matrix6::zeros(); DOF];
    for i in 0..DOF {
        let a = k.axes[i];
        let o = k.links[i].translation.vector;
        s[i] = Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0);
        s[i].fixed_rows_mut::<3>(3).copy_from(&o.cross(&a));
        let link = &model.links[i];
        let r = *k.links[i].rotation.to_rotation_matrix().matrix();
        let c = k.links[i].transform_point(&link.com.into()).coords;
        let ic = r * link.inertia * r.transpose();
        let cx = skew(&c);
        let m = link.mass;
        let mut sp = Matrix6::zeros();
        sp.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ic - cx * cx * m));
        sp.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * m));
        sp.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(cx.transpose() * m));
        sp.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * m));
        composite[i] = sp;
    }
    for i in (0..DOF - 1).rev() {
        let child = composite[i + 1];
        composite[i] += child;
    }
    let mut mm = JointMat::zeros();
    for j in 0..DOF {
        let f = composite[j] * s[j];
        for i in 0..=j {
            let v = s[i].dot(&f);
            mm[(i, j)] = v;
            mm[(j, i)] = v;
        }
    }
    mm
}
