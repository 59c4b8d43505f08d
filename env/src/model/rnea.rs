//! Recursive Newton-Euler algorithm (Luh, Walker and Paul 1980; Featherstone, *Rigid Body
//! Dynamics Algorithms*, 2008, ch. 5): inverse dynamics `tau = M(q) qdd + C(q, qd) qd + g(q)`.
//!
//! Quantities are propagated in each link's own frame: angular velocity `w`, angular
//! acceleration `dw`, linear acceleration `dv` of the frame origin (gravity entered as a base
//! acceleration `-g`), then forces backward.

use nalgebra::{SVector, Vector3};

use super::kinematics::{Kinematics, joint_transform};
use super::{DOF, Inertial, JointVec, Pose, RobotModel};

/// Inverse dynamics at (`q`, `qd`, `qdd`) with gravity `g_world` (m/s^2, world frame).
pub fn rnea_with_gravity(
    model: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    qdd: &JointVec,
    g_world: &Vector3<f64>,
) -> JointVec {
    let local: [Pose; DOF] = std::array::from_fn(|i| joint_transform(model, i, q[i]));
    rnea_local(model, &local, qd, qdd, g_world)
}

/// [`rnea`] at the configuration whose kinematics `k` are already computed.
pub fn rnea_at(model: &RobotModel, k: &Kinematics, qd: &JointVec, qdd: &JointVec) -> JointVec {
    rnea_local(model, &k.local, qd, qdd, &model.gravity)
}

/// Inverse dynamics from the joints' local transforms (`local[i]`: link `i + 1` in link `i`).
fn rnea_local(
    model: &RobotModel,
    local: &[Pose; DOF],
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
    local: &[Pose; N],
    axes: &[Vector3<f64>; N],
    bodies: &[Inertial; N],
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
    g_world: &Vector3<f64>,
) -> SVector<f64, N> {
    let mut f = [Vector3::zeros(); N];
    let mut n = [Vector3::zeros(); N];
    let (mut w_p, mut dw_p, mut dv_p) = (Vector3::zeros(), Vector3::zeros(), -g_world);
    // At rest (gravity alone) the motion terms vanish: each link's frame only sees gravity's
    // base acceleration turned into it (the same figures as the full pass, in a third of it).
    let at_rest = qd.iter().chain(qdd.iter()).all(|&v| v == 0.0);
    for i in 0..N {
        let t = &local[i];
        let rt = t.rotation.matrix().transpose();
        let link = &bodies[i];
        if at_rest {
            dv_p = rt * dv_p;
            f[i] = dv_p * link.mass;
            continue;
        }
        let p = t.translation.vector;
        let z = axes[i];
        let w_in = rt * w_p;
        let wi = w_in + z * qd[i];
        let dwi = rt * dw_p + w_in.cross(&(z * qd[i])) + z * qdd[i];
        let dvi = rt * (dv_p + dw_p.cross(&p) + w_p.cross(&w_p.cross(&p)));
        let c = link.com;
        let dvc = dvi + dwi.cross(&c) + wi.cross(&wi.cross(&c));
        f[i] = dvc * link.mass;
        n[i] = link.inertia * dwi + wi.cross(&(link.inertia * wi));
        (w_p, dw_p, dv_p) = (wi, dwi, dvi);
    }
    let mut tau = SVector::<f64, N>::zeros();
    let (mut f_c, mut n_c) = (Vector3::zeros(), Vector3::zeros()); // from child i+1, in frame i+1
    for i in (0..N).rev() {
        let (f_child, n_child, p_c) = match local.get(i + 1) {
            Some(c) => (c.rotation * f_c, c.rotation * n_c, c.translation.vector),
            None => (Vector3::zeros(), Vector3::zeros(), Vector3::zeros()),
        };
        let fi = f[i] + f_child;
        let ni = n[i] + n_child + bodies[i].com.cross(&f[i]) + p_c.cross(&f_child);
        tau[i] = ni.dot(&axes[i]);
        (f_c, n_c) = (fi, ni);
    }
    tau
}

/// Inverse dynamics `M(q) qdd + C(q, qd) qd + g(q)` (N m) with the model's gravity.
pub fn rnea(model: &RobotModel, q: &JointVec, qd: &JointVec, qdd: &JointVec) -> JointVec {
    rnea_with_gravity(model, q, qd, qdd, &model.gravity)
}

/// [`rnea`] and [`gravity`] at the same `q`, from one set of joint transforms: each equal bit
/// for bit to its own call.
pub fn rnea_and_gravity(
    model: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    qdd: &JointVec,
) -> (JointVec, JointVec) {
    let local: [Pose; DOF] = std::array::from_fn(|i| joint_transform(model, i, q[i]));
    let zero = JointVec::zeros();
    (
        rnea_local(model, &local, qd, qdd, &model.gravity),
        rnea_local(model, &local, &zero, &zero, &model.gravity),
    )
}

/// Gravity torque `g(q)` (N m): the torque that holds the arm static.
pub fn gravity(model: &RobotModel, q: &JointVec) -> JointVec {
    rnea(model, q, &JointVec::zeros(), &JointVec::zeros())
}

/// Coriolis and centrifugal vector `C(q, qd) qd` (N m), without gravity.
pub fn coriolis(model: &RobotModel, q: &JointVec, qd: &JointVec) -> JointVec {
    rnea_with_gravity(model, q, qd, &JointVec::zeros(), &Vector3::zeros())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shared-transform pair and the at-rest shortcut give the separate calls' figures bit
    /// for bit (the simulator reuses the pair's gravity on the next tick).
    #[test]
    fn the_pair_equals_the_separate_calls_bit_for_bit() {
        let model = RobotModel::fr3();
        let q = JointVec::from_column_slice(&[0.3, -0.6, 0.2, -2.1, 0.4, 1.7, -0.5]);
        let qd = JointVec::from_column_slice(&[0.5, -1.0, 0.7, 1.3, -0.2, 0.9, 2.0]);
        let qdd = JointVec::from_column_slice(&[3.0, 1.0, -2.0, 0.5, 4.0, -1.5, 6.0]);
        let (tau, g) = rnea_and_gravity(&model, &q, &qd, &qdd);
        assert_eq!(tau, rnea(&model, &q, &qd, &qdd));
        assert_eq!(g, gravity(&model, &q));
        // The at-rest pass against the full pass with a vanishing velocity (no shortcut taken).
        let tiny = JointVec::repeat(1e-300);
        let full = rnea(&model, &q, &tiny, &JointVec::zeros());
        assert!(
            (full - g).abs().max() <= 1e-12 * g.abs().max(),
            "{full} vs {g}"
        );
    }
}
