//! Recursive Newton-Euler algorithm (Luh, Walker and Paul 1980; Featherstone, *Rigid Body
//! Dynamics Algorithms*, 2008, ch. 5): inverse dynamics `tau = M(q) qdd + C(q, qd) qd + g(q)`.
//!
//! Quantities are propagated in each link's own frame: angular velocity `w`, angular
//! acceleration `dw`, linear acceleration `dv` of the frame origin (gravity entered as a base
//! acceleration `-g`), then forces backward.

use nalgebra::{Isometry3, Matrix3, SVector, Vector3};

use super::kinematics::{Kinematics, joint_transform};
use super::{DOF, Inertial, JointVec, RobotModel};

/// Inverse dynamics at (`q`, `qd`, `qdd`) with gravity `g_world` (m/s^2, world frame).
pub fn rnea_with_gravity(
    model: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    qdd: &JointVec,
    g_world: &Vector3<f64>,
) -> JointVec {
    let local: [Isometry3<f64>; DOF] = std::array::from_fn(|i| joint_transform(model, i, q[i]));
    rnea_local(model, &local, qd, qdd, g_world)
}

/// [`rnea`] at the configuration whose kinematics `k` are already computed.
pub fn rnea_at(model: &RobotModel, k: &Kinematics, qd: &JointVec, qdd: &JointVec) -> JointVec {
    rnea_local(model, &k.local, qd, qdd, &model.gravity)
}

/// Inverse dynamics from the joints' local transforms (`local[i]`: link `i + 1` in link `i`).
fn rnea_local(
    model: &RobotModel,
    local: &[Isometry3<f64>; DOF],
    qd: &JointVec,
    qdd: &JointVec,
    g_world: &Vector3<f64>,
) -> JointVec {
    let axes: [Vector3<f64>; DOF] = std::array::from_fn(|i| model.joints[i].axis);
    chain_rnea(local, &axes, &model.links, qd, qdd, g_world)
}

/// Inverse dynamics of a serial chain of `N` revolute joints (N m): `local[i]` is body `i`'s
/// frame in body `i - 1`'s (the base's for `i = 0`) at the joint angle, `axes[i]` joint `i`'s
/// axis in body `i`'s frame, `bodies[i]` its inertial; gravity `g_world` (m/s^2) in the base
/// frame.
pub(crate) fn chain_rnea<const N: usize>(
    local: &[Isometry3<f64>; N],
    axes: &[Vector3<f64>; N],
    bodies: &[Inertial; N],
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
    g_world: &Vector3<f64>,
) -> SVector<f64, N> {
    let mut rot = [Matrix3::identity(); N]; // R_{i-1 <- i}
    let mut pos = [Vector3::zeros(); N]; // origin of frame i in frame i-1
    let mut f = [Vector3::zeros(); N];
    let mut n = [Vector3::zeros(); N];
    let (mut w_p, mut dw_p, mut dv_p) = (Vector3::zeros(), Vector3::zeros(), -g_world);
    for i in 0..N {
        let t = &local[i];
        let r = *t.rotation.to_rotation_matrix().matrix();
        let p = t.translation.vector;
        let rt = r.transpose();
        let z = axes[i];
        let wi = rt * w_p + z * qd[i];
        let dwi = rt * dw_p + (rt * w_p).cross(&(z * qd[i])) + z * qdd[i];
        let dvi = rt * (dv_p + dw_p.cross(&p) + w_p.cross(&w_p.cross(&p)));
        let link = &bodies[i];
        let c = link.com;
        let dvc = dvi + dwi.cross(&c) + wi.cross(&wi.cross(&c));
        f[i] = dvc * link.mass;
        n[i] = link.inertia * dwi + wi.cross(&(link.inertia * wi));
        rot[i] = r;
        pos[i] = p;
        (w_p, dw_p, dv_p) = (wi, dwi, dvi);
    }
    let mut tau = SVector::<f64, N>::zeros();
    let (mut f_c, mut n_c) = (Vector3::zeros(), Vector3::zeros()); // from child i+1, in frame i+1
    for i in (0..N).rev() {
        let (r_c, p_c) = if i + 1 < N {
            (rot[i + 1], pos[i + 1])
        } else {
            (Matrix3::identity(), Vector3::zeros())
        };
        let f_child = r_c * f_c;
        let fi = f[i] + f_child;
        let ni = n[i] + r_c * n_c + bodies[i].com.cross(&f[i]) + p_c.cross(&f_child);
        tau[i] = ni.dot(&axes[i]);
        (f_c, n_c) = (fi, ni);
    }
    tau
}

/// Inverse dynamics `M(q) qdd + C(q, qd) qd + g(q)` (N m) with the model's gravity.
pub fn rnea(model: &RobotModel, q: &JointVec, qd: &JointVec, qdd: &JointVec) -> JointVec {
    rnea_with_gravity(model, q, qd, qdd, &model.gravity)
}

/// Gravity torque `g(q)` (N m): the torque that holds the arm static.
pub fn gravity(model: &RobotModel, q: &JointVec) -> JointVec {
    rnea(model, q, &JointVec::zeros(), &JointVec::zeros())
}

/// Coriolis and centrifugal vector `C(q, qd) qd` (N m), without gravity.
pub fn coriolis(model: &RobotModel, q: &JointVec, qd: &JointVec) -> JointVec {
    rnea_with_gravity(model, q, qd, &JointVec::zeros(), &Vector3::zeros())
}
