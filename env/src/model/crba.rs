//! Composite rigid body algorithm (Walker and Orin 1982; Featherstone 2008, ch. 6): the joint-space
//! mass matrix `M(q)`, for the serial chain, with spatial quantities in world coordinates.
//!
//! Spatial motion `V = [w; v_O]` (angular velocity, velocity of the body point at the world
//! origin); joint `i`'s motion subspace is `S_i = [a_i; o_i x a_i]` (world axis `a_i` through
//! `o_i`); the composite inertia `I^c_j` of links `j..7` gives `M_ij = S_i^T I^c_max(i,j) S_j`.

use nalgebra::{Isometry3, Matrix3, Matrix6, SMatrix, Vector3, Vector6};

use super::kinematics::Kinematics;
use super::{DOF, Inertial, JointMat, JointVec, RobotModel};

fn skew(v: &nalgebra::Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// The joint-space mass matrix `M(q)` (kg m^2), symmetric positive definite.
pub fn mass_matrix(model: &RobotModel, q: &JointVec) -> JointMat {
    mass_matrix_at(model, &Kinematics::new(model, q))
}

/// [`mass_matrix`] at the configuration whose kinematics `k` are already computed.
pub fn mass_matrix_at(model: &RobotModel, k: &Kinematics) -> JointMat {
    let origins: [Vector3<f64>; DOF] = std::array::from_fn(|i| k.links[i].translation.vector);
    chain_mass_matrix(&k.links, &k.axes, &origins, &model.links)
}

/// The mass matrix of a serial chain of `N` revolute joints (kg m^2): joint `i` turns body `i`
/// and everything after it about the world axis `axes[i]` through `origins[i]` (m); body `i`
/// (`bodies[i]`, in its own frame) sits at the world pose `poses[i]`. Two joints may share an
/// axis (the gripped hammer's grip turns about joint 7's).
pub(crate) fn chain_mass_matrix<const N: usize>(
    poses: &[Isometry3<f64>; N],
    axes: &[Vector3<f64>; N],
    origins: &[Vector3<f64>; N],
    bodies: &[Inertial; N],
) -> SMatrix<f64, N, N> {
    let mut s = [Vector6::zeros(); N];
    let mut composite = [Matrix6::zeros(); N];
    for i in 0..N {
        let a = axes[i];
        let o = origins[i];
        s[i] = Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0);
        s[i].fixed_rows_mut::<3>(3).copy_from(&o.cross(&a));
        let link = &bodies[i];
        let r = *poses[i].rotation.to_rotation_matrix().matrix();
        let c = poses[i].transform_point(&link.com.into()).coords;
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
    for i in (0..N - 1).rev() {
        let child = composite[i + 1];
        composite[i] += child;
    }
    let mut mm = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let f = composite[j] * s[j];
        for i in 0..=j {
            let v = s[i].dot(&f);
            mm[(i, j)] = v;
            mm[(j, i)] = v;
        }
    }
    mm
}
