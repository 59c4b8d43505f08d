//! The rigid-mount arm's face on the nail in the reduced world, against the free-head closed
//! forms: over a millisecond-long contact the arm acts as its effective mass at the crown
//! `m_e = 1 / (J_n M^-1 J_n^T)`, so a blow at `v0` sets the nail as a free head of `m_e` does
//! (docs/nail.md); and the set per blow converges as the step shrinks.

use std::sync::Arc;

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_env::model::JointVec;
use hammer_env::nail::{NailConfig, NailContact, NailParams, NailState};
use hammer_env::reduced::{ContactTerms, ReducedWorld};
use hammer_env::sim::SimConfig;
use hammer_env::target::{NailTarget, impulse_step};

#[path = "common/coast.rs"]
mod coast;
use coast::{Coast, Q_COAST};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-15)
}

/// A blow of the coasting arm (no gravity, no torque) at `v0` along the nail's axis onto `p`'s
/// head from 0.1 mm above, stepped at `dt` with the terms re-evaluated every step; returns the
/// set (m), the arm's effective mass (kg), and the peak force (N).
fn arm_blow(p: &NailParams, nail: &mut NailState, v0: f64, dt: f64) -> (f64, f64, f64) {
    let cfg = SimConfig::embedded();
    let mut robot = (*cfg.robot).clone();
    robot.gravity = nalgebra::Vector3::zeros();
    let loaded = Arc::new(robot.with_payload(&cfg.hammer.inertial()));
    let q = JointVec::from_column_slice(&Q_COAST);
    let mut p = *p;
    let coast = Coast::new(&loaded, &cfg.hammer, &q, &p.axis);
    let r = cfg.hammer.head.face_crown_radius;
    // The nail's head 0.1 mm below the crown's lowest point.
    p.entry_point = coast.crown - p.axis * (r + 1.0e-4 + p.length - nail.depth);
    let contact = NailContact::new(&cfg.hammer, &p);
    let geometry = contact.geometry();
    let (m_e, qd) = (coast.m_e, coast.qd(v0));
    let mut world = ReducedWorld::new(&geometry, &q, &qd);
    let depth0 = nail.depth;
    let mut target = NailTarget::new(contact);
    target.state = *nail;
    let mut peak = 0.0f64;
    let mut touched = false;
    for _ in 0..(0.02 / dt) as usize {
        let terms = ContactTerms::new(&loaded, &geometry, &world).unwrap();
        let impulse = impulse_step(&mut world, &terms, &mut target, &JointVec::zeros(), dt);
        peak = peak.max(impulse / dt);
        touched |= impulse > 0.0;
        if touched && impulse == 0.0 {
            break;
        }
    }
    *nail = target.state;
    // The least-energy joint velocity also moves the crown sideways (beyond atan(mu) from the
    // axis here, so the blow counts as glancing), but the default nail's slider caps the force
    // well below what bends it.
    assert!(!nail.bent, "the blow bent the nail: {nail:?}");
    (nail.depth - depth0, m_e, peak)
}

fn default_nail() -> NailParams {
    NailConfig::load(&ConfigSource::embedded())
        .unwrap()
        .params()
        .unwrap()
}

/// The ideal slider (no damping, no breakaway) under the arm: the set of the closed form with the
/// arm's effective mass, within 1.5 %, on the default nail at three depths.
#[test]
fn arm_blow_sets_the_nail_as_its_effective_mass() {
    let mut p = default_nail();
    p.quake_damping = 0.0;
    p.breakaway = 0.0;
    for depth in [0.008, 0.015, 0.022] {
        let mut nail = NailState::new(&p);
        nail.depth = depth;
        let (set, m_e, peak) = arm_blow(&p, &mut nail, 0.65, 2.5e-5);
        let expected = p.closed_form_set(depth, 0.5 * m_e * 0.65 * 0.65);
        eprintln!(
            "depth {depth}: m_e {m_e:.3} kg, set {set:.6} m (closed form {expected:.6}), peak {peak:.1} N"
        );
        assert!(rel(set, expected) < 0.015, "{depth}: {set} vs {expected}");
        assert!(rel(peak, p.driving_resistance(nail.depth)) < 0.01);
    }
}

/// Depth per blow over a series of blows converges as the step shrinks: halving the fine step
/// (25 us) changes each blow's set by under 1 %.
#[test]
fn arm_depth_per_blow_converges_as_the_step_shrinks() {
    let p = default_nail();
    let series = |dt: f64| {
        let mut nail = NailState::new(&p);
        (0..4)
            .map(|_| arm_blow(&p, &mut nail, 0.65, dt).0)
            .collect::<Vec<_>>()
    };
    let (a, b) = (series(2.5e-5), series(1.25e-5));
    eprintln!("set per blow at 25 us: {a:?}\n          at 12.5 us: {b:?}");
    for i in 0..a.len() {
        assert!(rel(a[i], b[i]) < 0.01, "blow {i}: {} vs {}", a[i], b[i]);
    }
}
