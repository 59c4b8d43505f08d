//! The reduced-coordinate world (the default integrator of a rigid mount) against independent
//! references: the rapier world on the same strikes, and the analytic spring impact.

use std::sync::Arc;

use hammer_env::experiment::{Experiment, Variant};
use hammer_env::metrics::StrikeMetrics;
use hammer_env::model::JointVec;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::sim_params::{Integrator, TransmissionModel};

#[path = "common/figures.rs"]
mod figures;
use figures::{assert_same_figures, figures};

#[path = "common/coast.rs"]
mod coast;
use coast::{Coast, Q_COAST};

#[path = "common/stiff.rs"]
mod stiff;
use stiff::{stiff, stiff_config};

fn rel(x: f64, y: f64) -> f64 {
    (x - y).abs() / y.abs().max(1e-9)
}

/// The default strike on both worlds: peak force, first-pulse impulse, every joint's peak torque
/// within 1 %, the whole strike's impulse (the resting contact after the hit) within 2 %.
fn assert_worlds_agree(cfg: SimConfig) {
    let mut rapier = cfg.clone();
    rapier.sim.stepping.integrator = Integrator::Rapier;
    let (a, b) = (figures(cfg), figures(rapier));
    eprintln!(
        "reduced: {:.2} N, {:.4} N s, {:.4} N s whole, tau {:?}\nrapier:  {:.2} N, {:.4} N s, {:.4} N s whole, tau {:?}",
        a.peak_force_n,
        a.impulse_ns,
        a.impulse_total_ns,
        a.peak_tau_nm,
        b.peak_force_n,
        b.impulse_ns,
        b.impulse_total_ns,
        b.peak_tau_nm
    );
    assert_same_figures(&a, &b);
    assert_eq!(
        a.contact_time_s, b.contact_time_s,
        "first contact in the same tick"
    );
    assert!(
        rel(a.impulse_total_ns, b.impulse_total_ns) < 0.02,
        "whole-strike impulse"
    );
}

#[test]
fn reduced_world_matches_rapier_with_gearboxes() {
    assert_worlds_agree(stiff_config());
}

/// Rigid joints, no torque limits and no rate limiter (the MuJoCo reference strike's setting).
#[test]
fn reduced_world_matches_rapier_with_rigid_joints() {
    let mut cfg = stiff_config();
    cfg.sim.joints.transmission = TransmissionModel::Rigid;
    cfg.sim.torque_interface.torque_limits = false;
    cfg.sim.torque_interface.rate_limiter = false;
    assert_worlds_agree(cfg);
}

/// Experiment 3 (the paper's controller with the pulse, the load cell inclined by 15 deg): the
/// first trial of every preset on both worlds.
#[test]
fn reduced_world_matches_rapier_in_experiment_3() {
    let mut e = Experiment::load(&stiff(), "exp3").unwrap();
    let runs = |e: &Experiment| -> Vec<StrikeMetrics> {
        e.presets
            .iter()
            .map(|p| {
                e.run_trial(p, 0, 3, &Variant::nominal(), false)
                    .unwrap()
                    .metrics
            })
            .collect()
    };
    let reduced = runs(&e);
    e.sim.sim.stepping.integrator = Integrator::Rapier;
    let rapier = runs(&e);
    for ((a, b), p) in reduced.iter().zip(&rapier).zip(&e.presets) {
        eprintln!(
            "{}: reduced {:.2} N, tau {:?}; rapier {:.2} N, tau {:?}",
            p.name, a.peak_force_n, a.peak_tau_nm, b.peak_force_n, b.peak_tau_nm
        );
        assert!(
            a.peak_force_n > 100.0,
            "a real impact: {} N",
            a.peak_force_n
        );
        assert!(
            rel(a.peak_force_n, b.peak_force_n) < 0.01,
            "{}: peak force",
            p.name
        );
        for i in [1, 3, 6] {
            assert!(
                rel(a.peak_tau_nm[i], b.peak_tau_nm[i]) < 0.02,
                "{}: joint {}: {} vs {} N m",
                p.name,
                i + 1,
                a.peak_tau_nm[i],
                b.peak_tau_nm[i]
            );
        }
    }
}

/// The arm coasting (no gravity, no torque, rigid joints) onto the plate at `v0` along the normal.
/// Over a millisecond-long contact the arm acts as its effective mass at the crown,
/// `m_e = 1 / (J_n M^-1 J_n^T)`: a perfectly inelastic hit on the plate gives the common speed
/// `v1 = m_e v0 / (m_e + m_p)`, then a half oscillation of `m_e + m_p` on the spring `k`:
/// peak force `v1 sqrt(k (m_e + m_p))`, pulse impulse `2 m_e v0`, duration `pi sqrt((m_e + m_p) / k)`.
fn spring_impact(
    integrator: Integrator,
    blind: bool,
    incline_deg: f64,
) -> (f64, f64, u64, [f64; 3]) {
    let mut cfg = SimConfig::embedded();
    let mut robot = (*cfg.robot).clone();
    robot.gravity = nalgebra::Vector3::zeros();
    cfg.robot = Arc::new(robot);
    cfg.sim.joints.transmission = TransmissionModel::Rigid;
    cfg.sim.torque_interface.gravity_compensation = false;
    cfg.sim.stepping.integrator = integrator;
    cfg.loadcell.spring.damping = 0.0;
    cfg.loadcell.pose.inclination_deg = incline_deg;
    if blind {
        cfg.sim.stepping.lookahead = 0.0;
        cfg.sim.stepping.gap_margin = 0.0;
    }
    let loaded = cfg.robot.with_payload(&cfg.hammer.inertial());
    let q = JointVec::from_column_slice(&Q_COAST);
    let n = cfg.loadcell.normal();
    let coast = Coast::new(&loaded, &cfg.hammer, &q, &n);
    let (crown, m_e) = (coast.crown, coast.m_e);
    let v0 = 0.5;
    let qd = coast.qd(v0);
    let gap0 = 1.0e-3;
    let r = cfg.hammer.head.face_crown_radius;
    let surface = crown - n * (r + gap0);
    cfg.loadcell.pose.surface_center = surface.into();
    let (k, m_p) = (cfg.loadcell.spring.stiffness, cfg.loadcell.plate.mass);
    let mut sim = Sim::new(cfg).unwrap();
    sim.reset(&q, &qd).unwrap();
    let (mut peak, mut impulse, mut ticks_loaded) = (0.0f64, 0.0, 0);
    for _ in 0..6 {
        let out = sim.tick(&JointVec::zeros()).unwrap();
        peak = peak.max(out.force_peak);
        impulse += out.pulse_impulse;
        ticks_loaded += usize::from(out.force_peak > 0.5);
    }
    let v1 = m_e * v0 / (m_e + m_p);
    let expected = [
        v1 * (k * (m_e + m_p)).sqrt(),
        2.0 * m_e * v0,
        std::f64::consts::PI * ((m_e + m_p) / k).sqrt(),
    ];
    eprintln!(
        "{integrator:?}: m_e {m_e:.3} kg; peak {peak:.2} N (analytic {:.2}), impulse {impulse:.5} N s (analytic {:.5}), loaded ticks {ticks_loaded}, duration {:.2} ms",
        expected[0],
        expected[1],
        expected[2] * 1e3
    );
    (peak, impulse, sim.counts().fine_ticks, expected)
}

#[test]
fn reduced_world_reproduces_the_analytic_spring_impact() {
    let (peak, impulse, _, [f, j, _]) = spring_impact(Integrator::Reduced, false, 0.0);
    assert!(rel(peak, f) < 0.01, "peak {peak} N vs {f} N");
    assert!(rel(impulse, j) < 0.01, "impulse {impulse} vs {j} N s");
}

#[test]
fn rapier_world_reproduces_the_analytic_spring_impact() {
    let (peak, impulse, _, [f, j, _]) = spring_impact(Integrator::Rapier, false, 0.0);
    assert!(rel(peak, f) < 0.01, "peak {peak} N vs {f} N");
    assert!(rel(impulse, j) < 0.01, "impulse {impulse} vs {j} N s");
}

/// A contact the lookahead cannot see (no lookahead, no margin: the tick before the impact looks
/// coarse): the coarse tick that would end with the crown below the plate is undone and redone
/// finely, with the same result as the seen contact.
#[test]
fn a_missed_contact_is_redone_finely() {
    let (peak, impulse, fine_ticks, [f, j, _]) = spring_impact(Integrator::Reduced, true, 0.0);
    assert!(fine_ticks >= 1, "the impact ran on fine steps");
    assert!(rel(peak, f) < 0.01, "peak {peak} N vs {f} N");
    assert!(rel(impulse, j) < 0.01, "impulse {impulse} vs {j} N s");
}

/// The same impact on a plate inclined by 15 deg (Experiment 3's angle): the normal, and with it
/// the effective mass, changes; both worlds keep to the analytic figures.
#[test]
fn both_worlds_reproduce_the_analytic_impact_on_an_inclined_plate() {
    for integrator in [Integrator::Reduced, Integrator::Rapier] {
        let (peak, impulse, _, [f, j, _]) = spring_impact(integrator, false, 15.0);
        assert!(
            rel(peak, f) < 0.01,
            "{integrator:?}: peak {peak} N vs {f} N"
        );
        assert!(
            rel(impulse, j) < 0.01,
            "{integrator:?}: impulse {impulse} vs {j} N s"
        );
    }
}

/// Holding the arm's dynamics over 125 us of impulse steps (the default `terms_dt`) against
/// evaluating them every step: the default strike's figures agree to 0.1 %.
#[test]
fn held_dynamics_terms_change_nothing_measurable() {
    let held = SimConfig::embedded();
    let mut every = held.clone();
    every.sim.stepping.terms_dt = 0.0;
    let (a, b) = (figures(held), figures(every));
    assert!(rel(a.peak_force_n, b.peak_force_n) < 1e-3, "peak force");
    assert!(
        rel(a.impulse_ns, b.impulse_ns) < 1e-3,
        "first-pulse impulse"
    );
    assert!(
        rel(a.impulse_total_ns, b.impulse_total_ns) < 1e-3,
        "whole-strike impulse"
    );
    for i in 0..7 {
        assert!(
            rel(a.peak_tau_nm[i], b.peak_tau_nm[i]) < 1e-3,
            "joint {}",
            i + 1
        );
    }
}
