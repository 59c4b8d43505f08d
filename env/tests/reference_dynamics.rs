//! The analytic FR3 model against `env/tests/data/reference_dynamics.json` (Pinocchio 4.1 RNEA/CRBA,
//! cross-checked with MuJoCo): poses, Jacobian and mass matrix to 1e-9, torques to 1e-7 N m.

#![allow(clippy::needless_range_loop)] // index loops read best for matrix comparisons

use hammer_env::model::{self, JointVec, Kinematics, RobotModel};
use serde_json::Value;

fn cases() -> Vec<Value> {
    let text = include_str!("data/reference_dynamics.json");
    let v: Value = serde_json::from_str(text).unwrap();
    let mut all = v["cases"].as_array().unwrap().clone();
    all.extend(v["extra_cases"].as_array().unwrap().iter().cloned());
    all
}

fn vec7(v: &Value) -> JointVec {
    JointVec::from_iterator(v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
}

fn mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn assert_close(what: &str, id: &Value, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "case {id}: {what}: got {got}, want {want} (tol {tol})"
    );
}

#[test]
fn forward_kinematics_of_every_link_and_the_flange() {
    let m = RobotModel::fr3();
    for c in cases() {
        let q = vec7(&c["q"]);
        let k = Kinematics::new(&m, &q);
        for i in 0..8 {
            let frame = &c["link_frames"][format!("fr3_link{}", i + 1)];
            let pose = if i < 7 { k.links[i] } else { k.flange };
            let r = pose.rotation;
            let want_r = mat(&frame["rot"]);
            for a in 0..3 {
                assert_close(
                    "link pos",
                    &c["id"],
                    pose.translation.vector[a],
                    frame["pos"][a].as_f64().unwrap(),
                    1e-9,
                );
                for b in 0..3 {
                    assert_close("link rot", &c["id"], r[(a, b)], want_r[a][b], 1e-9);
                }
            }
        }
        let fp = model::forward_kinematics(&m, &q);
        let want_r = mat(&c["flange_rot"]);
        for a in 0..3 {
            assert_close(
                "flange pos",
                &c["id"],
                fp.position[a],
                c["flange_pos"][a].as_f64().unwrap(),
                1e-9,
            );
            for b in 0..3 {
                assert_close(
                    "flange rot",
                    &c["id"],
                    fp.rotation[(a, b)],
                    want_r[a][b],
                    1e-9,
                );
            }
        }
    }
}

#[test]
fn flange_jacobian_world_aligned() {
    let m = RobotModel::fr3();
    for c in cases() {
        let j = model::flange_jacobian(&m, &vec7(&c["q"]));
        let want = mat(&c["jacobian_flange"]);
        for r in 0..6 {
            for k in 0..7 {
                assert_close("J", &c["id"], j[(r, k)], want[r][k], 1e-9);
            }
        }
    }
}

#[test]
fn gravity_coriolis_inverse_dynamics_mass_matrix() {
    let m = RobotModel::fr3();
    for c in cases() {
        let (q, qd, qdd) = (vec7(&c["q"]), vec7(&c["qd"]), vec7(&c["qdd"]));
        let g = model::gravity(&m, &q);
        let cqd = model::coriolis(&m, &q, &qd);
        let tau = model::rnea(&m, &q, &qd, &qdd);
        let mm = model::mass_matrix(&m, &q);
        let want_m = mat(&c["mass_matrix"]);
        for i in 0..7 {
            assert_close(
                "g",
                &c["id"],
                g[i],
                c["gravity_torque"][i].as_f64().unwrap(),
                1e-7,
            );
            assert_close(
                "C qd",
                &c["id"],
                cqd[i],
                c["coriolis_centrifugal"][i].as_f64().unwrap(),
                1e-7,
            );
            assert_close(
                "tau",
                &c["id"],
                tau[i],
                c["inverse_dynamics_torque"][i].as_f64().unwrap(),
                1e-7,
            );
            for k in 0..7 {
                assert_close("M", &c["id"], mm[(i, k)], want_m[i][k], 1e-9);
            }
        }
        // CRBA and RNEA are independent algorithms: M qdd + C qd + g must equal RNEA.
        let recomposed = mm * qdd + cqd + g;
        for i in 0..7 {
            assert_close(
                "M qdd + C qd + g vs RNEA",
                &c["id"],
                recomposed[i],
                tau[i],
                1e-9,
            );
        }
    }
}

#[test]
fn payload_adds_to_link7_like_a_rigid_body() {
    // A payload at the flange must change g(q) exactly like a point mass hung there.
    let m = RobotModel::fr3();
    let payload = model::Inertial {
        mass: 0.5,
        com: nalgebra::Vector3::new(0.0, 0.25, 0.0),
        inertia: nalgebra::Matrix3::zeros(),
    };
    let mp = m.with_payload(&payload);
    for c in cases() {
        let q = vec7(&c["q"]);
        let k = Kinematics::new(&m, &q);
        let p = k.flange.transform_point(&payload.com.into()).coords;
        let jp = k.point_jacobian(&p);
        let extra = jp.fixed_rows::<3>(0).transpose()
            * nalgebra::Vector3::new(0.0, 0.0, 0.5 * model::GRAVITY);
        let dg = model::gravity(&mp, &q) - model::gravity(&m, &q);
        for i in 0..7 {
            assert_close("payload g", &c["id"], dg[i], extra[i], 1e-10);
        }
    }
}
