//! The gearbox coupled to the rapier links: stable at the world's steps for every joint with the
//! FR3 inertias and the Table I gains; the springs carry gravity statically; the external-torque
//! estimate stays near zero in free flight and reacts to the impact within a tick.

use hammer_env::config::ConfigFile;
use hammer_env::config::ConfigSource;
use hammer_env::gearbox::{GearboxSet, Transmission};
use hammer_env::model::{self, JointVec};
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::sim_params::TransmissionModel;

/// The default configs with the gearbox switched on.
fn geared() -> SimConfig {
    let mut cfg = stiff_config();
    cfg.sim.joints.transmission = TransmissionModel::Gearbox;
    cfg
}
use hammer_env::strike::{self, StrikeParams, StrikePlan, TraceRow};

#[path = "common/stiff.rs"]
mod stiff;
use stiff::stiff_config;

fn plan(cfg: &SimConfig) -> (StrikePlan, f64) {
    let p = StrikeParams::load(&ConfigSource::embedded()).unwrap();
    (
        StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap(),
        p.t_end,
    )
}

#[test]
fn a_held_posture_settles_with_the_springs_carrying_gravity() {
    let cfg = geared();
    let (plan, _) = plan(&cfg);
    let mut sim = Sim::new(cfg).unwrap();
    let q0 = plan.q_impact;
    let mut q_start = q0;
    q_start[1] -= 0.2; // away from the load cell
    sim.reset(&q_start, &JointVec::zeros()).unwrap();
    let (kp, kd) = (sim.config().gains.kp(), sim.config().gains.kd());
    let mut last = None;
    for _ in 0..1000 {
        let tau = kp.component_mul(&(q_start - sim.q())) - kd.component_mul(&sim.qd());
        last = Some(sim.tick(&tau).unwrap());
    }
    let out = last.unwrap();
    let g = model::gravity(sim.loaded_model(), &sim.q());
    for i in 0..7 {
        assert!(
            (sim.q()[i] - q_start[i]).abs() < 2e-3,
            "joint {} drifted {} rad",
            i + 1,
            sim.q()[i] - q_start[i]
        );
        assert!(
            sim.qd()[i].abs() < 1e-3,
            "joint {} still moves at {} rad/s",
            i + 1,
            sim.qd()[i]
        );
        assert!(
            (out.tau_j[i] - g[i]).abs() < 0.5,
            "joint {}: tau_J {} vs g {}",
            i + 1,
            out.tau_j[i],
            g[i]
        );
        assert!(
            out.tau_ext[i].abs() < 0.2,
            "joint {}: tau_ext {} at rest",
            i + 1,
            out.tau_ext[i]
        );
    }
}

/// Runs the default strike with only `geared` joints geared (the others rigid).
fn strike_with(joints: &[usize]) -> Vec<TraceRow> {
    let mut cfg = geared();
    let nominal = cfg.gearbox;
    let t: [Transmission; 7] = std::array::from_fn(|i| {
        if joints.contains(&i) {
            *nominal.transmission(i)
        } else {
            Transmission::Rigid
        }
    });
    cfg.gearbox = GearboxSet::new(t).unwrap();
    let (plan, t_end) = plan(&cfg);
    let mut sim = Sim::new(cfg).unwrap();
    let mut rows = Vec::new();
    strike::run_pd_strike(&mut sim, &plan, t_end, Some(&mut rows)).unwrap();
    rows
}

#[test]
fn every_joint_geared_alone_is_stable_through_a_strike() {
    for j in 0..7 {
        let rows = strike_with(&[j]);
        let peak = rows
            .iter()
            .map(|r| (r.out.tau_j[j] - r.out.gravity[j]).abs())
            .fold(0.0, f64::max);
        assert!(
            peak.is_finite() && peak < 200.0,
            "joint {}: peak |tau_J - g| {peak} N m",
            j + 1
        );
        // After the strike has settled, the sensor torque is smooth from tick to tick.
        let tail: Vec<f64> = rows.iter().rev().take(50).map(|r| r.out.tau_j[j]).collect();
        let jump = tail
            .windows(2)
            .map(|w| (w[0] - w[1]).abs())
            .fold(0.0, f64::max);
        assert!(
            jump < 2.0,
            "joint {}: tau_J jumps {jump} N m per tick at the end",
            j + 1
        );
    }
}

#[test]
fn external_torque_estimate_is_quiet_in_flight_and_fires_at_contact() {
    let rows = strike_with(&[0, 1, 2, 3, 4, 5, 6]);
    let contact = rows
        .iter()
        .position(|r| r.out.force_peak > hammer_env::sim::PULSE_THRESHOLD_N)
        .expect("a contact");
    // Skip the start (the head starts 0.1 mm above the plate) and the last 3 ticks before contact.
    let flight = &rows[100..contact - 3];
    let noise = flight
        .iter()
        .map(|r| r.out.tau_ext[6].abs())
        .fold(0.0, f64::max);
    let fire = rows[contact..]
        .iter()
        .position(|r| r.out.tau_ext[6].abs() > 0.1)
        .expect("the estimate fires");
    println!(
        "joint-7 tau_ext: largest in flight {noise:.4} N m; exceeds 0.1 N m {fire} tick(s) after the first contact tick"
    );
    assert!(
        noise < 0.1,
        "the estimate would trigger M3 in flight: {noise} N m"
    );
    assert!(fire <= 1, "the estimate fires {fire} ticks after contact");
}
