//! The rapier world against the analytic model: poses, and accelerations under torque.

#![allow(clippy::needless_range_loop)] // index loops read best for matrix comparisons

use hammer_env::model::{self, JointVec, Kinematics, RobotModel};
use hammer_env::world::{World, forward_dynamics};
use nalgebra::UnitQuaternion;
use serde_json::Value;

fn cases() -> Vec<(JointVec, JointVec)> {
    let v: Value = serde_json::from_str(include_str!("data/reference_dynamics.json")).unwrap();
    let vec7 = |v: &Value| {
        JointVec::from_iterator(v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
    };
    v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .chain(v["extra_cases"].as_array().unwrap())
        .map(|c| (vec7(&c["q"]), vec7(&c["qd"])))
        .collect()
}

#[test]
fn world_link_poses_match_forward_kinematics() {
    let m = RobotModel::fr3();
    let mut w = World::new(&m, None, None).unwrap();
    for (q, qd) in cases() {
        w.set_arm_state(&q, &qd);
        assert!((w.q() - q).norm() < 1e-12 && (w.qd() - qd).norm() < 1e-12);
        let k = Kinematics::new(&m, &q);
        for (i, p) in w.link_poses().iter().enumerate() {
            let d = (p.translation.vector - k.links[i].translation.vector).norm();
            let a = p
                .rotation
                .angle_to(&UnitQuaternion::from_rotation_matrix(&k.links[i].rotation));
            assert!(d < 1e-12 && a < 1e-9, "link {}: {d} m, {a} rad", i + 1);
        }
    }
}

#[test]
fn world_accelerations_match_the_analytic_model() {
    let m = RobotModel::fr3();
    for (q, qd) in cases() {
        for tau in [
            JointVec::zeros(),
            JointVec::from_column_slice(&[10.0, -20.0, 5.0, 8.0, -2.0, 1.0, 0.5]),
        ] {
            let got = forward_dynamics(&m, &q, &qd, &tau).unwrap();
            let mm = model::mass_matrix(&m, &q);
            let rhs = tau - model::coriolis(&m, &q, &qd) - model::gravity(&m, &q);
            let want = mm.cholesky().unwrap().solve(&rhs);
            let rel = (got - want).norm() / want.norm();
            assert!(
                rel < 1e-3,
                "relative error {rel:.2e}\n got {got:?}\nwant {want:?}"
            );
        }
    }
}
