//! The rapier world on the gripped hammer (the embedded default, `[mount] kind = "grip"`): the
//! grip against analytic cases (its free oscillation, its static deflection), its convergence in
//! the step, and its agreement with the reduced world's grip (`env/src/reduced/grip.rs`) on the
//! default strike and on Experiment 2's B and P1 (docs/testing.md, "The rapier world on the
//! grip").

use hammer_env::config::ConfigSource;
use hammer_env::experiment::{Experiment, TrialResult, Variant};
use hammer_env::hammer::MountKind;
use hammer_env::model::{DOF, JointVec, RobotModel};
use hammer_env::reduced::{ContactGeometry, GripModel, GripWorld};
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::sim_params::{Integrator, Stepping, TransmissionModel};
use hammer_env::world::World;

#[path = "common/figures.rs"]
#[allow(dead_code)]
mod figures;
use figures::figures;

fn rel(x: f64, y: f64) -> f64 {
    (x - y).abs() / y.abs().max(1e-9)
}

/// The rapier reference's steps: rapier's own step is first order (a fast swing loses 3.9 % of
/// its energy at 1 ms, 0.3 % at 0.1 ms), and with the grip there is no analytic free-flight path,
/// so its coarse step is 0.1 ms; so is its contact step (the fitted default's head rests on the
/// plate for about 60 ms after the impact: at the default 0.25 ms rapier's joint 4 moved by
/// 2.8 % when every step was halved); the fine step is the default.
fn rapier_steps(s: &mut Stepping) {
    s.integrator = Integrator::Rapier;
    s.coarse_dt = 1.0e-4;
    s.contact_dt = 1.0e-4;
}

/// Every step halved.
fn halved(s: &mut Stepping) {
    s.coarse_dt /= 2.0;
    s.contact_dt /= 2.0;
    s.fine_dt /= 2.0;
}

fn q0() -> JointVec {
    JointVec::from_column_slice(&[0.1, 0.6, -0.2, -1.9, 0.3, 2.1, 0.4])
}

/// The hammer's inertia about the flange z axis (joint 7's axis, through the flange origin):
/// its central `I_zz` plus `m (c_x^2 + c_y^2)`.
fn hammer_axial_inertia(cfg: &SimConfig) -> f64 {
    let h = cfg.hammer.inertial();
    let c = h.com;
    h.inertia[(2, 2)] + h.mass * (c.x * c.x + c.y * c.y)
}

/// The period (s) of the grip's free oscillation in the rapier world at `q0` without gravity,
/// deflected by 1 mrad, the arm either free (no sensor springs, no torque) or held by stiff
/// implicit sensor springs at `q0`.
fn rapier_grip_period(cfg: &SimConfig, robot: &RobotModel, held: bool) -> f64 {
    let mut w = World::new(robot, Some(&cfg.hammer), None).unwrap();
    let hold = JointVec::repeat(1.0e9);
    if held {
        w.set_sensor_springs(&hold, &JointVec::zeros());
    }
    w.set_arm_state(&q0(), &JointVec::zeros());
    w.set_mount_state(1.0e-3, 0.0);
    let dt = 2.0e-6;
    let (mut t, mut crossings, mut prev) = (0.0, Vec::new(), 1.0e-3);
    while crossings.len() < 2 && t < 0.2 {
        if held {
            w.step_sensed(&JointVec::zeros(), &q0(), &JointVec::zeros(), dt);
        } else {
            w.step(&JointVec::zeros(), dt);
        }
        t += dt;
        let phi = w.mount_state().0;
        if prev > 0.0 && phi <= 0.0 {
            crossings.push(t - dt * phi / (phi - prev));
        }
        prev = phi;
    }
    assert_eq!(crossings.len(), 2, "the grip rings");
    crossings[1] - crossings[0]
}

/// A deflected grip rings at its analytic frequency in the rapier world: with the arm held,
/// `sqrt(k_g / I_h)` (`I_h` the hammer's inertia about the flange axis, from its parameters);
/// with the arm free to recoil, the linearized `sqrt(k_g (M^-1)_88)` of the reduced world's
/// 8x8 mass matrix (our CRBA, not rapier's).
#[test]
fn the_rapier_grip_rings_at_its_analytic_frequency() {
    let cfg = SimConfig::embedded();
    assert_eq!(cfg.hammer.mount.kind, MountKind::Compliant);
    let mut robot = (*cfg.robot).clone();
    robot.gravity = nalgebra::Vector3::zeros();
    let k = cfg.hammer.mount.stiffness;
    let mut undamped = cfg.clone();
    undamped.hammer.mount.damping = 0.0;
    let tau = 2.0 * std::f64::consts::PI;

    let held = rapier_grip_period(&undamped, &robot, true);
    let expected_held = tau / (k / hammer_axial_inertia(&cfg)).sqrt();

    let model = GripModel::new(&robot, &undamped.hammer, &undamped.transmissions());
    let g = ContactGeometry::new(&undamped.hammer, &undamped.loadcell, &robot.gravity);
    let state = GripWorld::new(&model, &g, &q0(), &JointVec::zeros());
    let (m, _, _) = model.mass_and_bias(&state);
    let expected_free = tau / (k * m.try_inverse().unwrap()[(DOF, DOF)]).sqrt();
    let free = rapier_grip_period(&undamped, &robot, false);
    eprintln!(
        "held: {:.4} ms (analytic {:.4} ms); free: {:.4} ms (analytic {:.4} ms)",
        held * 1e3,
        expected_held * 1e3,
        free * 1e3,
        expected_free * 1e3
    );
    assert!(
        rel(held, expected_held) < 2e-3,
        "held: {held} vs {expected_held} s"
    );
    assert!(
        rel(free, expected_free) < 2e-3,
        "free: {free} vs {expected_free} s"
    );
    assert!(
        rel(free, held) > 0.01,
        "the recoil must be visible, or the free case checks nothing"
    );
}

/// The static deflection under the hammer's weight: both worlds start at the same angle, equal
/// to the analytic `phi = (c x m g) . z / k_g` (small angle) within 1 %, and the rapier world holds
/// it under the gravity-compensated, uncommanded arm (the spring's rest and sign are right).
#[test]
fn both_worlds_hold_the_grip_at_its_static_deflection() {
    let q = JointVec::from_column_slice(&[0.0, 0.5914, 0.0, -1.8954, 0.0, 4.1868, 0.0]);
    let cfg = SimConfig::embedded();
    let loaded = cfg.robot.with_payload(&cfg.hammer.inertial());
    let kin = hammer_env::model::Kinematics::new(&loaded, &q);
    let h = cfg.hammer.inertial();
    let com = kin.flange.transform_point(&h.com.into()).coords - kin.flange.translation.vector;
    let axis = kin.flange.rotation * nalgebra::Vector3::z();
    let analytic = com.cross(&(cfg.robot.gravity * h.mass)).dot(&axis) / cfg.hammer.mount.stiffness;
    let mut phis = Vec::new();
    for integrator in [Integrator::Reduced, Integrator::Rapier] {
        let mut c = cfg.clone();
        c.sim.stepping.integrator = integrator;
        let mut sim = Sim::new(c).unwrap();
        sim.reset(&q, &JointVec::zeros()).unwrap();
        let phi0 = sim.mount_state().0;
        let mut drift = 0.0f64;
        for _ in 0..300 {
            sim.tick(&JointVec::zeros()).unwrap();
            drift = drift.max((sim.mount_state().0 - phi0).abs());
        }
        eprintln!("{integrator:?}: phi0 {phi0:.6} rad (analytic {analytic:.6}), drift {drift:.2e}");
        assert!(analytic.abs() > 1e-3, "a real deflection: {analytic} rad");
        assert!(
            rel(phi0, analytic) < 0.01,
            "{integrator:?}: {phi0} vs {analytic}"
        );
        assert!(
            drift < 0.02 * phi0.abs(),
            "{integrator:?}: the grip rings at rest: drift {drift} of {phi0} rad"
        );
        phis.push(phi0);
    }
    assert!(rel(phis[1], phis[0]) < 1e-9, "{phis:?}");
}

/// Peak force within 1 %, every joint's peak torque within 2 % (joints with a peak above
/// 0.5 N m; the others are compared absolutely, within 0.01 N m).
fn assert_close(tag: &str, a: &[f64; DOF], fa: f64, b: &[f64; DOF], fb: f64) {
    eprintln!("{tag}:\n  {fa:.2} N, tau {a:.3?}\n  {fb:.2} N, tau {b:.3?}");
    assert!(fa > 100.0, "{tag}: a real impact: {fa} N");
    assert!(rel(fa, fb) < 0.01, "{tag}: peak force {fa} vs {fb} N");
    for i in 0..DOF {
        if a[i].abs().max(b[i].abs()) > 0.5 {
            assert!(
                rel(a[i], b[i]) < 0.02,
                "{tag}: joint {}: {} vs {} N m",
                i + 1,
                a[i],
                b[i]
            );
        } else {
            assert!((a[i] - b[i]).abs() < 0.01, "{tag}: joint {}", i + 1);
        }
    }
}

/// The default strike (`hammer simulate`) on the rapier world converges as every step halves.
#[test]
fn rapier_grip_strike_converges_when_every_step_is_halved() {
    let mut base = SimConfig::embedded();
    rapier_steps(&mut base.sim.stepping);
    let mut half = base.clone();
    halved(&mut half.sim.stepping);
    let (a, b) = (figures(base), figures(half));
    assert_close(
        "rapier, steps halved",
        &a.peak_tau_nm,
        a.peak_force_n,
        &b.peak_tau_nm,
        b.peak_force_n,
    );
}

/// The default strike on both worlds (the reduced one at its default steps).
#[test]
fn rapier_grip_strike_agrees_with_the_reduced_world() {
    let reduced = SimConfig::embedded();
    let mut rapier = reduced.clone();
    rapier_steps(&mut rapier.sim.stepping);
    let (a, b) = (figures(reduced), figures(rapier));
    assert_close(
        "default strike: reduced, rapier",
        &a.peak_tau_nm,
        a.peak_force_n,
        &b.peak_tau_nm,
        b.peak_force_n,
    );
    assert_eq!(
        a.contact_time_s, b.contact_time_s,
        "first contact in the same tick"
    );
}

/// Experiment 2's first trial of `preset` with the stepping changed by `steps`.
fn exp2_trial(preset: &str, steps: impl Fn(&mut Stepping)) -> TrialResult {
    let mut e = Experiment::load(&ConfigSource::embedded(), "exp2").unwrap();
    assert_eq!(e.sim.sim.joints.transmission, TransmissionModel::Gearbox);
    steps(&mut e.sim.sim.stepping);
    let p = e.presets.iter().find(|p| p.name == preset).unwrap().clone();
    let e = e.for_preset(&p).unwrap();
    e.run_trial(&p, 0, e.spec.seed, &Variant::nominal(), false)
        .unwrap()
}

/// Experiment 2's B and P1 (first trial): the peak force and the joint torques (the reaction
/// window's peaks, summary.json's rule, and the peaks over M2 and M3).
///
/// - rapier converges: its steps halved, force within 1 %, every joint within 2 %;
/// - the reduced world with its flight step refined (`coarse_dt` / 4: two 125 us steps per
///   quarter tick instead of two 0.5 ms steps per tick) and rapier's contact step (0.1 ms)
///   agrees with rapier on every joint;
/// - at its default steps, on the force and on joints 2 and 7 (with M3 a tick later, 4 %). The
///   steps are the remaining gap: joint 4's small peaks (about 3 N m) sit 3 % below rapier's
///   and move toward them as the flight and contact steps shrink (docs/testing.md).
#[test]
fn rapier_grip_agrees_with_the_reduced_world_in_experiment_2() {
    for preset in ["B", "P1"] {
        let reduced = exp2_trial(preset, |_| {});
        let reduced_flight = exp2_trial(preset, |s| {
            s.coarse_dt /= 4.0;
            s.contact_dt = 1.0e-4;
        });
        let rapier = exp2_trial(preset, rapier_steps);
        let rapier_half = exp2_trial(preset, |s| {
            rapier_steps(s);
            halved(s);
        });
        for (tag, a, b) in [
            ("rapier, steps halved", &rapier, &rapier_half),
            (
                "reduced with coarse_dt / 4, rapier",
                &reduced_flight,
                &rapier,
            ),
        ] {
            let (fa, fb) = (a.metrics.peak_force_n, b.metrics.peak_force_n);
            assert_close(
                &format!("exp2 {preset}, reaction window: {tag}"),
                &a.peak_tau_reaction_nm,
                fa,
                &b.peak_tau_reaction_nm,
                fb,
            );
            assert_close(
                &format!("exp2 {preset}, M2 and M3: {tag}"),
                &a.metrics.peak_tau_nm,
                fa,
                &b.metrics.peak_tau_nm,
                fb,
            );
        }
        let (fa, fb) = (reduced.metrics.peak_force_n, rapier.metrics.peak_force_n);
        eprintln!(
            "exp2 {preset}, reduced at its default steps: {fa:.2} N, reaction {:.3?}, M2 and M3 {:.3?}",
            reduced.peak_tau_reaction_nm, reduced.metrics.peak_tau_nm
        );
        assert!(
            rel(fa, fb) < 0.01,
            "exp2 {preset}: peak force {fa} vs {fb} N"
        );
        // The M3 switch is a threshold on the estimate one tick after contact: at the default
        // steps B's fires a tick later than rapier's in this trial (+2 against +1 ms; at
        // `coarse_dt` / 4 with rapier's, above), which moves joint 2's peak by 3.4 %. Within a
        // tick, and the joints within 2 % when the switches agree, 4 % when they do not.
        let (sa, sb) = (reduced.t_switch.unwrap(), rapier.t_switch.unwrap());
        let ticks = ((sa - sb) / 1e-3).round().abs();
        assert!(ticks <= 1.0, "exp2 {preset}: switch {sa} vs {sb} s");
        let tol = if ticks == 0.0 { 0.02 } else { 0.04 };
        eprintln!("exp2 {preset}: switch {sa} s (reduced) vs {sb} s (rapier)");
        for i in [1, 6] {
            for (a, b) in [
                (
                    reduced.peak_tau_reaction_nm[i],
                    rapier.peak_tau_reaction_nm[i],
                ),
                (
                    reduced.metrics.peak_tau_nm[i],
                    rapier.metrics.peak_tau_nm[i],
                ),
            ] {
                assert!(
                    rel(a, b) < tol,
                    "exp2 {preset}: joint {}: {a} vs {b} N m",
                    i + 1
                );
            }
        }
    }
}

/// The slipping grip: rapier's bounded motor with its target moved when it saturates, against
/// the reduced world's slider (`GripWorld`), on the free arm without gravity, the hammer spun at
/// 20 rad/s in an undamped grip that holds 0.5 N m: the same slip and grip angle after 20 ms
/// within 1 %, the grip torque never above the slip torque.
#[test]
fn the_rapier_slider_matches_the_reduced_slider() {
    use hammer_env::reduced::ReducedDynamics;
    let mut cfg = SimConfig::embedded();
    let mut robot = (*cfg.robot).clone();
    robot.gravity = nalgebra::Vector3::zeros();
    cfg.hammer.mount.slip_torque = Some(0.5);
    // Undamped, so that the grip torque is the spring's alone (a damper on the grip rate would
    // not be the elastic element's while it slips), as in grip.rs's own slider test.
    cfg.hammer.mount.damping = 0.0;
    let (k, ts) = (cfg.hammer.mount.stiffness, 0.5);
    let dt = 1.0e-5;
    let steps = 2000;

    let mut w = World::new(&robot, Some(&cfg.hammer), None).unwrap();
    w.set_arm_state(&q0(), &JointVec::zeros());
    w.set_mount_state(0.0, 20.0);
    let mut peak = 0.0f64;
    for _ in 0..steps {
        w.step(&JointVec::zeros(), dt);
        let (phi, _) = w.mount_state();
        peak = peak.max((k * (phi - w.mount_slip())).abs());
    }

    let model = GripModel::new(
        &robot,
        &cfg.hammer,
        &hammer_env::gearbox::GearboxSet::all_rigid(),
    );
    let g = ContactGeometry::new(&cfg.hammer, &cfg.loadcell, &robot.gravity);
    let flow = g.flow(dt);
    let mut r = GripWorld::new(&model, &g, &q0(), &JointVec::zeros());
    r.phid = 20.0;
    for _ in 0..steps {
        r.flight(&model, &g, &flow, &JointVec::zeros(), dt).unwrap();
    }
    eprintln!(
        "slip after 20 ms: rapier {:.5} rad, reduced {:.5} rad; grip angle {:.5} vs {:.5} rad; peak grip torque {peak:.4} N m",
        w.mount_slip(),
        r.slip,
        w.mount_state().0,
        r.phi
    );
    assert!(
        peak <= ts * (1.0 + 1e-6),
        "grip torque {peak} above {ts} N m"
    );
    assert!(r.slip.abs() > 1e-2, "a real slip: {} rad", r.slip);
    assert!(rel(w.mount_slip(), r.slip) < 0.01, "slip");
    assert!(rel(w.mount_state().0, r.phi) < 0.01, "grip angle");
}

/// The default strike with a grip that slips (5 N m, below the 18 N m joint-7 peak of the
/// holding grip: it slips by 0.08 rad, most of it as the swing starts) on both worlds: force,
/// every joint's peak torque and the slip, with the reduced world's flight step refined
/// (`coarse_dt` / 4, as in Experiment 2); at its default steps the force, joints 2 and 4 and the
/// slip (joint 7's peak, at the slider's cap, sits 2.3 % above and joints 1 and 3 2-4 % below:
/// its flight step again).
#[test]
fn rapier_slipping_grip_agrees_with_the_reduced_world() {
    let mut reduced = SimConfig::embedded();
    reduced.hammer.mount.slip_torque = Some(5.0);
    let mut reduced_flight = reduced.clone();
    reduced_flight.sim.stepping.coarse_dt /= 4.0;
    let mut rapier = reduced.clone();
    rapier_steps(&mut rapier.sim.stepping);
    let run = |cfg: SimConfig| {
        let p = <hammer_env::strike::StrikeParams as hammer_env::config::ConfigFile>::load(
            &ConfigSource::embedded(),
        )
        .unwrap();
        let plan = hammer_env::strike::StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
        let mut sim = Sim::new(cfg).unwrap();
        let m = hammer_env::strike::run_pd_strike(&mut sim, &plan, p.t_end, None).unwrap();
        (m, sim.mount_slip())
    };
    let ((a, sa), (b, sb), (c, sc)) = (run(reduced_flight), run(rapier), run(reduced));
    eprintln!(
        "slip at the end: reduced {sc:.5} rad (coarse_dt / 4: {sa:.5}), rapier {sb:.5} rad\n\
         reduced at its default steps: {:.2} N, tau {:.3?}",
        c.peak_force_n, c.peak_tau_nm
    );
    assert_close(
        "slipping grip, default strike: reduced with coarse_dt / 4, rapier",
        &a.peak_tau_nm,
        a.peak_force_n,
        &b.peak_tau_nm,
        b.peak_force_n,
    );
    assert!(sa.abs() > 1e-2, "the grip slips: {sa} rad");
    assert!(rel(sb, sa) < 0.02, "slip {sb} vs {sa} rad");
    assert!(
        rel(sb, sc) < 0.02,
        "slip {sb} vs {sc} rad at the default steps"
    );
    assert!(rel(c.peak_force_n, b.peak_force_n) < 0.01, "peak force");
    for i in [1, 3] {
        assert!(
            rel(c.peak_tau_nm[i], b.peak_tau_nm[i]) < 0.02,
            "joint {}: {} vs {} N m at the default steps",
            i + 1,
            c.peak_tau_nm[i],
            b.peak_tau_nm[i]
        );
    }
    assert!(
        b.peak_tau_nm[6] < 1.3 * 5.0,
        "the slider caps joint 7 near the slip torque: {} N m",
        b.peak_tau_nm[6]
    );
}

/// A reset rebuilds the rapier world with its implicit sensor and grip springs: the default
/// strike on a reused simulator equals a fresh one bit for bit.
#[test]
fn the_rapier_grip_strike_is_bit_identical_after_a_reset() {
    use hammer_env::config::ConfigFile;
    use hammer_env::strike::{self, StrikeParams, StrikePlan};
    let mut cfg = SimConfig::embedded();
    cfg.sim.stepping.integrator = Integrator::Rapier;
    let p = StrikeParams::load(&ConfigSource::embedded()).unwrap();
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
    let mut sim = Sim::new(cfg).unwrap();
    let a = strike::run_pd_strike(&mut sim, &plan, p.t_end, None).unwrap();
    let b = strike::run_pd_strike(&mut sim, &plan, p.t_end, None).unwrap();
    let bits = |m: &hammer_env::metrics::StrikeMetrics| -> Vec<u64> {
        m.peak_tau_nm
            .iter()
            .chain([m.peak_force_n, m.impulse_ns, m.impulse_total_ns].iter())
            .map(|v| v.to_bits())
            .collect()
    };
    assert!(
        a.peak_force_n > 500.0,
        "a real impact: {} N",
        a.peak_force_n
    );
    assert_eq!(bits(&a), bits(&b));
}
