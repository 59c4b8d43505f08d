//! The paper's controller: planning (IK, strike QP against Eq. 7c, M1/M2 boundary conditions),
//! the mode switch, the pulse through the torque interface, presets and experiment files.
#![allow(clippy::needless_range_loop)]

use std::path::Path;

use hammer_env::Error;
use hammer_env::config::ConfigSource;
use hammer_env::controller::*;
use hammer_env::experiment::{Experiment, Variant};
use hammer_env::model::{JointVec, RobotModel};
use hammer_env::sim::SimConfig;
use nalgebra::{Matrix6, Vector3, Vector6};

#[path = "common/stiff.rs"]
mod stiff;
use stiff::stiff;

fn setup() -> SimConfig {
    SimConfig::embedded()
}

fn exp(name: &str) -> Experiment {
    Experiment::load(&ConfigSource::embedded(), name).expect("embedded experiment")
}

/// A generic (non-planar) posture where Eq. (7b)'s left matrix is invertible.
fn generic_q() -> JointVec {
    JointVec::from_column_slice(&[0.3, 0.5, -0.4, -1.9, 0.6, 2.2, 0.5])
}

#[test]
fn strike_qp_equals_eq_7c() {
    let cfg = setup();
    let q = generic_q();
    let j = face_jacobian(&cfg.robot, &cfg.hammer, &q);
    let v_t = [0.05, -0.02, -0.65, 0.1, 0.0, -0.05];
    // Eq. (7b), literally: rows (vx, vy, vz, wx, wz, wy) = J rows (1, 2, 3, 4, 6, 5);
    // unknowns (qd1, qd2, qd3, qd4, qd6, wy); knowns (vx, vy, vz, wx, wz, qd7).
    let rows = [0usize, 1, 2, 3, 5, 4];
    let cols = [0usize, 1, 2, 3, 5];
    let mut lhs = Matrix6::<f64>::zeros(); // multiplies the unknowns
    let mut rhs = Matrix6::<f64>::zeros(); // multiplies the knowns
    for r in 0..5 {
        for c in 0..5 {
            lhs[(r, c)] = j[(rows[r], cols[c])];
        }
        rhs[(r, r)] = 1.0;
        rhs[(r, 5)] = -j[(rows[r], 6)];
    }
    for c in 0..5 {
        lhs[(5, c)] = -j[(4, cols[c])];
    }
    lhs[(5, 5)] = 1.0;
    rhs[(5, 5)] = j[(4, 6)];
    let known = Vector6::new(v_t[0], v_t[1], v_t[2], v_t[3], v_t[5], 0.0);
    let x = lhs.try_inverse().expect("Eq. 7b invertible here") * rhs * known; // Eq. (7c)
    let qd = strike_velocity(
        &cfg.robot,
        &cfg.hammer,
        &q,
        &v_t,
        &TaskRow::PAPER,
        &[1, 2, 3, 4, 6],
    )
    .unwrap();
    for (k, &c) in cols.iter().enumerate() {
        assert!(
            (qd[c] - x[k]).abs() < 1e-7,
            "joint {}: QP {} vs Eq. 7c {}",
            c + 1,
            qd[c],
            x[k]
        );
    }
    assert_eq!(qd[4], 0.0);
    assert_eq!(qd[6], 0.0);
    // omega_y of Eq. (7c) is the one the motion then has.
    let w = j * qd;
    assert!((w[4] - x[5]).abs() < 1e-7);
}

#[test]
fn strike_qp_experiment_posture_meets_the_task() {
    // On the posture of configs/strike.toml (configs/stiff's experiments), where both joints
    // carry the strike; the fitted posture moves joint 4 by under 0.1 rad/s.
    let e = Experiment::load(&stiff(), "exp1").unwrap();
    let cfg = &e.sim;
    let qd = e.plan.qd_t;
    let j = face_jacobian(&cfg.robot, &cfg.hammer, &e.plan.q_t);
    let v = j * qd;
    for r in [0usize, 1, 2, 3, 5] {
        assert!(
            (v[r] - e.spec.plan.v_t[r]).abs() < 1e-8,
            "row {r}: {}",
            v[r]
        );
    }
    for i in [0usize, 2, 4, 5, 6] {
        assert_eq!(qd[i], 0.0, "joint {} is locked", i + 1);
    }
    assert!(qd[1].abs() > 0.5 && qd[3].abs() > 0.1);
}

#[test]
fn strike_qp_binding_limit_and_infeasible_requests() {
    let cfg = setup();
    let q = generic_q();
    // Too fast for the limits: a clear error, not a clamp.
    let fast = [0.0, 0.0, -20.0, 0.0, 0.0, 0.0];
    match strike_velocity(
        &cfg.robot,
        &cfg.hammer,
        &q,
        &fast,
        &TaskRow::PAPER,
        &[1, 2, 3, 4, 6],
    ) {
        Err(Error::Infeasible(m)) => assert!(m.contains("limits"), "{m}"),
        other => panic!("expected Infeasible, got {other:?}"),
    }
    // Singular: the arm stretched straight up (q = 0), joint 4 cannot move the face vertically.
    let down = [0.0, 0.0, -0.65, 0.0, 0.0, 0.0];
    let mut robot = RobotModel::clone(&cfg.robot);
    robot.joints[3].q_max = 0.5; // allow the stretched posture for the check
    let qs = JointVec::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let rows = [TaskRow::Vx, TaskRow::Vz];
    match strike_velocity(
        &robot,
        &cfg.hammer,
        &qs,
        &[0.0, 0.0, -0.65, 0.0, 0.0, 0.0],
        &rows,
        &[4],
    ) {
        Err(Error::Infeasible(m)) => assert!(m.contains("singular"), "{m}"),
        other => panic!("expected Infeasible (singular), got {other:?}"),
    }
    // Joint 7 cannot be a strike joint (Eq. 7b).
    assert!(matches!(
        strike_velocity(
            &cfg.robot,
            &cfg.hammer,
            &q,
            &down,
            &TaskRow::PAPER,
            &[2, 4, 7]
        ),
        Err(Error::InvalidArgument { .. })
    ));
}

#[test]
fn strike_qp_keeps_limits_when_the_min_norm_answer_would_not() {
    // Three joints for one task row: the minimum-norm answer puts some velocity on each; with
    // joint 4's limit below that share, the QP must move it to the others (not clamp and miss).
    let cfg = setup();
    let q = generic_q();
    let v = [0.0, 0.0, -0.65, 0.0, 0.0, 0.0];
    let rows = [TaskRow::Vz];
    let free = strike_velocity(&cfg.robot, &cfg.hammer, &q, &v, &rows, &[2, 4, 6]).unwrap();
    let mut robot = RobotModel::clone(&cfg.robot);
    let cap = 0.5 * free[3].abs();
    robot.joints[3].qd_max = cap;
    let qd = strike_velocity(&robot, &cfg.hammer, &q, &v, &rows, &[2, 4, 6]).unwrap();
    assert!(qd[3].abs() <= cap + 1e-7, "{} > {cap}", qd[3]);
    assert!((qd[3].abs() - cap).abs() < 1e-5, "the limit binds");
    let j = face_jacobian(&robot, &cfg.hammer, &q);
    assert!(((j * qd)[2] + 0.65).abs() < 1e-7);
}

#[test]
fn ik_reaches_the_target_pose_and_refuses_an_unreachable_one() {
    let cfg = setup();
    let q_true = JointVec::from_column_slice(&[0.0, 0.8, 0.0, -1.8, 0.0, 4.1868, 0.3]);
    let (p, r) = face_pose(&cfg.robot, &cfg.hammer, &q_true);
    let mut start = q_true;
    start[1] -= 0.1;
    start[3] += 0.1;
    start[6] = 0.0;
    let opts = IkOptions::default();
    let q = solve_ik(&cfg.robot, &cfg.hammer, &start, &p, &r, &opts).unwrap();
    let (p2, r2) = face_pose(&cfg.robot, &cfg.hammer, &q);
    assert!((p2 - p).norm() < 1e-6, "{}", (p2 - p).norm());
    assert!(r2.angle_to(&r) < 1e-4);
    for i in [0usize, 2, 4, 5] {
        assert_eq!(q[i], start[i], "joint {} held", i + 1);
    }
    assert!((q - q_true).norm() < 1e-4);
    // 1.5 m away: out of reach.
    let far = p + Vector3::new(1.5, 0.0, 0.0);
    assert!(matches!(
        solve_ik(&cfg.robot, &cfg.hammer, &start, &far, &r, &opts),
        Err(Error::Infeasible(_))
    ));
    // The experiment's q_t puts the face on the plate, face down.
    let e = exp("exp1");
    let (pf, rf) = face_pose(&e.sim.robot, &e.sim.hammer, &e.plan.q_t);
    let c = Vector3::from(e.spec.target.surface_center);
    assert!((pf - c).norm() < 3e-5, "{:?}", pf - c);
    assert!((rf * Vector3::x() - Vector3::z()).norm() < 3e-3);
}

#[test]
fn plan_boundary_conditions_and_continuity() {
    let e = exp("exp2");
    let p = &e.plan;
    let tm = p.timing;
    let close = |a: &JointVec, b: &JointVec, tol: f64| (a - b).norm() < tol;
    // Positioning: at rest at q_ini.
    let (q0, v0) = p.desired(0.0);
    assert!(close(&q0, &p.q_ini, 1e-15) && v0.norm() == 0.0);
    // (17), (19): start of M1 (tau = 0).
    let (q, v) = p.desired(tm.t_p);
    assert!(close(&q, &p.q_ini, 1e-15) && v.norm() < 1e-15);
    // (18), (20): end of M1 (from the left) = q_ini with velocity qd_t.
    let eps = 1e-9;
    let (ql, vl) = p.desired(tm.t_b - eps);
    assert!(close(&ql, &p.q_ini, 1e-7), "(18)");
    assert!(close(&vl, &p.qd_t, 1e-6), "(20)");
    // Continuity at T_b (M1 -> M2) and at T_p (positioning -> M1).
    let (qr, vr) = p.desired(tm.t_b);
    assert!(close(&ql, &qr, 1e-7) && close(&vl, &vr, 1e-6));
    let (qa, va) = p.desired(tm.t_p - eps);
    let (qb, vb) = p.desired(tm.t_p + eps);
    assert!(close(&qa, &qb, 1e-12) && close(&va, &vb, 1e-6));
    // (10), (11): M2 from q_ini at T_b to q_t at T_s; (9), (12): velocity qd_t.
    let (qs, vs) = p.desired(tm.t_s);
    assert!(close(&qs, &p.q_t, 1e-12) && close(&vs, &p.qd_t, 1e-15));
    // (21)-(23) reproduce (15): the cubic at mid-M1.
    let d = tm.t_b - tm.t_p;
    let tau = 0.5 * d;
    let (qm, _) = p.desired(tm.t_p + tau);
    let expect = p.qd_t / (d * d) * tau.powi(3) - p.qd_t / d * tau * tau + p.q_ini;
    assert!(close(&qm, &expect, 1e-12));
    // The backswing goes the other way first: joint 2 moves against qd_t.
    assert!((qm[1] - p.q_ini[1]) * p.qd_t[1] < 0.0);
    // Joint 7 is held at q_ini,7 = q_t,7 throughout (qd_t,7 = 0).
    for k in 0..1000 {
        let (q, _) = p.desired(k as f64 * 1e-3);
        assert_eq!(q[6], p.q_t[6]);
    }
}

/// The M2 -> M3 trigger fires within a tick of the contact tick with the paper's 0.1 N m on the
/// rigid hammer (`configs/stiff`), and within 2 ticks with the 1 N m the gripped default needs
/// (the criterion, docs/calibration.md); never before contact.
#[test]
fn trigger_fires_within_a_tick_of_contact() {
    let stiff = Experiment::load(&stiff(), "exp2").unwrap();
    for (e, ticks) in [(stiff, 1.0), (exp("exp2"), 2.0)] {
        for p in &e.presets {
            for trial in 0..2 {
                let r = e
                    .run_trial(p, trial, 11, &Variant::nominal(), true)
                    .unwrap();
                let contact = r.metrics.contact_time_s.expect("the hammer hits the cell");
                let sw = r.t_switch.expect("M3 switch fired");
                let dt = sw - contact;
                assert!(
                    (-1e-9..=ticks * 1e-3 + 1e-9).contains(&dt),
                    "{}: switch {sw} vs first force > 0.5 N in the tick at {contact}",
                    p.name
                );
                // No M3 before the contact tick.
                assert!(
                    r.rows
                        .iter()
                        .filter(|row| row.t < contact)
                        .all(|row| row.mode != Mode::M3)
                );
            }
        }
    }
}

/// On `configs/stiff`, where the head lands at the planned `T_h`: on the fitted default it lands
/// 2-5 ms early, before the pulse's peak (`T_h - T_margin`), and M2 ends before the limiter binds.
#[test]
fn pulse_respects_rate_limiter_and_torque_limit() {
    let e = Experiment::load(&stiff(), "exp2").unwrap();
    let p1 = e.presets.iter().find(|p| p.name == "P1").unwrap();
    let r = e.run_trial(p1, 0, 5, &Variant::nominal(), true).unwrap();
    let tau_max = e.sim.robot.tau_max();
    let mut prev = 0.0;
    let mut peak_lift: f64 = 0.0;
    let sign = {
        let c = Controller::new(
            p1.clone(),
            e.plan.clone(),
            &e.sim.gains,
            &e.sim.robot,
            &e.sim.hammer,
        );
        c.lift_sign_7
    };
    let t_peak = e.plan.timing.t_h - p1.t_margin;
    for row in &r.rows {
        let c = row.out.tau_cmd[6];
        assert!(
            (c - prev).abs() <= 1.0 + 1e-9,
            "rate at t = {}: {}",
            row.t,
            c - prev
        );
        assert!(c.abs() <= tau_max[6] + 1e-12);
        if (row.t - t_peak).abs() < 0.01 && row.mode == Mode::M2 {
            peak_lift = peak_lift.max(sign * c);
        }
        prev = c;
    }
    // The pulse is there, but the limiter lets less than alpha through.
    assert!(peak_lift > 3.0, "pulse peak {peak_lift}");
    assert!(
        peak_lift < p1.alpha,
        "the rate limiter cuts the 10 N m peak: {peak_lift}"
    );
    // Without the limiter, the command follows the pulse more closely.
    let v = Variant {
        rate_limiter_off: true,
        ..Variant::nominal()
    };
    let r2 = e.run_trial(p1, 0, 5, &v, true).unwrap();
    let peak2 = r2
        .rows
        .iter()
        .filter(|row| (row.t - t_peak).abs() < 0.01 && row.mode == Mode::M2)
        .map(|row| sign * row.out.tau_cmd[6])
        .fold(0.0, f64::max);
    assert!(peak2 > peak_lift + 1.0, "{peak2} vs {peak_lift}");
}

#[test]
fn presets_parse_and_bad_ones_are_refused_with_file_and_key() {
    let p = load_presets(&ConfigSource::embedded()).unwrap();
    assert_eq!(
        p.keys().cloned().collect::<Vec<_>>(),
        ["A", "B", "P1", "P2"]
    );
    let p1 = &p["P1"];
    assert_eq!(
        (p1.alpha, p1.beta, p1.gamma, p1.zeta),
        (10.0, 60.0, 420.0, 100.0)
    );
    assert_eq!(p["P2"].beta, 30.0);
    assert_eq!(p["A"].m3, M3Law::Zero);
    assert_eq!(p["B"].m3, M3Law::Lift);
    assert_eq!(p["B"].alpha, 0.0);
    let f = Path::new("my/controllers.toml");
    // A user preset.
    let mine = parse_presets(
        f,
        "[soft]\nalpha = 5.0\nbeta = 20.0\ngamma = 300.0\nzeta = 50.0\n",
    )
    .unwrap();
    assert_eq!(mine["soft"].t_margin, 0.002);
    let err = |text: &str| parse_presets(f, text).unwrap_err().to_string();
    let e = err("[X]\nalpha = 1.0\nbeta = 0.0\ngamma = 1.0\nzeta = 0.0\nsharpness = 3.0\n");
    assert!(
        e.contains("my/controllers.toml") && e.contains("X") && e.contains("sharpness"),
        "{e}"
    );
    let e = err("[X]\nalpha = -1.0\nbeta = 0.0\ngamma = 1.0\nzeta = 0.0\n");
    assert!(e.contains("my/controllers.toml: X.alpha"), "{e}");
    let e = err("[X]\nalpha = 1.0\nbeta = 0.0\ngamma = 1.0\nzeta = \"fast\"\n");
    assert!(e.contains("X.zeta"), "{e}");
    let e = err("[X]\nalpha = 1.0\nbeta = 0.0\ngamma = 1.0\nzeta = 0.0\nm3 = \"hover\"\n");
    assert!(e.contains("X.m3"), "{e}");
    let e = err("[X]\nalpha = 1.0\nbeta = 0.0\ngamma = 0.0\nzeta = 0.0\n");
    assert!(e.contains("X.gamma"), "{e}");
}

#[test]
fn experiment_files_are_checked() {
    let (file, text) = ConfigSource::embedded()
        .read("experiments/exp1.toml")
        .unwrap();
    let spec: hammer_env::experiment::ExperimentToml =
        hammer_env::config::parse(&file, &text).unwrap();
    assert_eq!(spec.controllers, ["A", "B"]);
    assert_eq!(spec.trials, 5);
    let presets = load_presets(&ConfigSource::embedded()).unwrap();
    let mut bad = spec.clone();
    bad.controllers = vec!["A".into(), "Q9".into()];
    let e = Experiment::build("x".into(), file.clone(), bad, setup(), &presets)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("exp1.toml: controllers[1]") && e.contains("Q9"),
        "{e}"
    );
    let text2 = text.replace("trials = 5", "trials = 5\nrepeats = 2");
    let e = hammer_env::config::parse::<hammer_env::experiment::ExperimentToml>(&file, &text2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("repeats"), "{e}");
    // Too fast: the planner refuses.
    let mut fast = spec;
    fast.plan.v_t[2] = -9.0;
    assert!(matches!(
        Experiment::build("x".into(), file, fast, setup(), &presets),
        Err(Error::Infeasible(_))
    ));
}

#[test]
fn trials_are_seeded_and_reproducible() {
    let e = exp("exp1");
    let b = &e.presets[1];
    let a1 = e.run_trial(b, 0, 7, &Variant::nominal(), false).unwrap();
    let a2 = e.run_trial(b, 0, 7, &Variant::nominal(), false).unwrap();
    let c = e.run_trial(b, 0, 8, &Variant::nominal(), false).unwrap();
    assert_eq!(a1.metrics, a2.metrics);
    assert_eq!(a1.target_error, a2.target_error);
    assert_ne!(a1.target_error, c.target_error);
    assert!(a1.target_error.iter().all(|v| v.abs() < 0.005));
}

#[test]
fn reaction_peaks_are_the_trace_peaks_of_the_window_after_contact() {
    use hammer_env::experiment::REACTION_WINDOW_S;
    let e = exp("exp1");
    for p in &e.presets {
        let r = e.run_trial(p, 0, 3, &Variant::nominal(), true).unwrap();
        let contact = r.metrics.contact_time_s.expect("the hammer hits the cell");
        let period = r.rows[1].t - r.rows[0].t;
        let window: Vec<_> = r
            .rows
            .iter()
            .filter(|row| {
                row.t >= contact - 1e-9 && row.t < contact + REACTION_WINDOW_S - 0.5 * period
            })
            .collect();
        assert_eq!(window.len(), (REACTION_WINDOW_S / period).round() as usize);
        for i in 0..7 {
            let expected = window
                .iter()
                .map(|row| (row.out.tau_j[i] - row.out.gravity[i]).abs())
                .fold(0.0, f64::max);
            assert_eq!(
                r.peak_tau_reaction_nm[i],
                expected,
                "{} joint {}",
                p.name,
                i + 1
            );
            // The window lies in M2 and M3, so it never exceeds the whole peak.
            assert!(
                r.peak_tau_reaction_nm[i] <= r.metrics.peak_tau_nm[i],
                "{}",
                p.name
            );
        }
    }
}

/// Eq. (25)'s Jacobian point: on the flange (on joint 7's axis) the lift gives joint 7 no torque
/// and the other joints the flange's `J^T` of the same force; on the face (the default) joint 7
/// gets the face's lever. Same trial, same switch tick; `lift_point = "flange"` parses and round
/// trips, an unknown point is refused with its key.
#[test]
fn lift_point_selects_the_jacobian_of_eq_25() {
    let e = exp("exp2");
    let b = e.presets[0].clone();
    assert_eq!((b.name.as_str(), b.lift_point), ("B", LiftPoint::Face));
    let mut flange = b.clone();
    flange.lift_point = LiftPoint::Flange;
    let run = |p: &ControllerParams| e.run_trial(p, 0, 2, &Variant::nominal(), true).unwrap();
    let (rf, rl) = (run(&b), run(&flange));
    let m3 = |r: &hammer_env::trial::TrialResult| {
        r.rows
            .iter()
            .find(|row| row.mode == Mode::M3)
            .copied()
            .unwrap()
    };
    let (face_row, flange_row) = (m3(&rf), m3(&rl));
    assert_eq!(face_row.t, flange_row.t, "same switch tick");
    let beta = b.beta;
    assert!(
        face_row.lift[6].abs() > 0.1 * beta * 0.25,
        "face: joint-7 lift {} N m",
        face_row.lift[6]
    );
    assert!(
        flange_row.lift[6].abs() < 1e-9 * beta,
        "flange: joint-7 lift {} N m",
        flange_row.lift[6]
    );
    assert!(flange_row.lift.norm() > 0.5 * face_row.lift.norm());
    let f = Path::new("c.toml");
    let text =
        "[F]\nalpha = 0.0\nbeta = 60.0\ngamma = 0.0\nzeta = 100.0\nlift_point = \"flange\"\n";
    let p = parse_presets(f, text).unwrap().remove("F").unwrap();
    assert_eq!(p.lift_point, LiftPoint::Flange);
    let again = parse_presets(f, &p.preset_file("F", "x")).unwrap();
    assert_eq!(again["F"].lift_point, LiftPoint::Flange);
    let bad = parse_presets(f, &text.replace("flange", "tcp")).unwrap_err();
    assert!(bad.to_string().contains("lift_point"), "{bad}");
}
