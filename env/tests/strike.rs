//! The simple PD strike end to end: determinism, convergence in the fine step, the torque
//! interface's limits in the trace, and the plan against the MuJoCo reference strike.

#![allow(clippy::needless_range_loop)] // index loops read best for matrix comparisons

use hammer_env::config::ConfigFile;
use hammer_env::config::ConfigSource;
use hammer_env::metrics::StrikeMetrics;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::sim_params::{Integrator, TransmissionModel};
use hammer_env::strike::{self, StrikeParams, StrikePlan, TraceRow};

/// The default strike with its per-tick trace.
fn run() -> (StrikeMetrics, Vec<TraceRow>) {
    let cfg = SimConfig::embedded();
    let p = StrikeParams::load(&ConfigSource::embedded()).unwrap();
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
    let mut sim = Sim::new(cfg).unwrap();
    let mut rows = Vec::new();
    let m = strike::run_pd_strike(&mut sim, &plan, p.t_end, Some(&mut rows)).unwrap();
    (m, rows)
}

fn bits(rows: &[TraceRow]) -> Vec<u64> {
    rows.iter()
        .flat_map(|r| {
            r.q.iter()
                .chain(r.qd.iter())
                .chain(r.out.tau_j.iter())
                .copied()
                .chain([r.out.force_peak, r.out.impulse])
                .map(f64::to_bits)
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn identical_inputs_give_bit_identical_strikes() {
    let (m1, r1) = run();
    let (m2, r2) = run();
    assert_eq!(bits(&r1), bits(&r2));
    assert_eq!(m1.peak_force_n.to_bits(), m2.peak_force_n.to_bits());
    // A fresh simulator and a reused one agree too.
    let cfg = SimConfig::embedded();
    let p = StrikeParams::load(&ConfigSource::embedded()).unwrap();
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
    let mut sim = Sim::new(cfg).unwrap();
    let mut r3 = Vec::new();
    strike::run_pd_strike(&mut sim, &plan, p.t_end, None).unwrap();
    strike::run_pd_strike(&mut sim, &plan, p.t_end, Some(&mut r3)).unwrap();
    assert_eq!(bits(&r1), bits(&r3), "reset must restore the whole state");
}

#[path = "common/figures.rs"]
mod figures;
use figures::{assert_same_figures, figures};

#[path = "common/stiff.rs"]
mod stiff;
use stiff::stiff_config;

/// Halving the fine step alone: rigid and geared joints on the rigid hammer, geared ones on the
/// gripped hammer (the default).
#[test]
fn peaks_converge_when_the_fine_step_is_halved() {
    // Rigid joints only on the rigid hammer: with the grip, a rigid transmission leaves link 7's
    // own 6e-5 kg m^2 under the 1 kHz joint-7 PD, which saturates it at 12 N m (no rotor inertia,
    // no sensor spring: not a robot).
    let cases = [
        (stiff_config(), TransmissionModel::Rigid),
        (stiff_config(), TransmissionModel::Gearbox),
        (SimConfig::embedded(), TransmissionModel::Gearbox),
    ];
    {
        for (model, transmission) in cases {
            let mut base = model.clone();
            base.sim.joints.transmission = transmission;
            let mut half = base.clone();
            half.sim.stepping.fine_dt /= 2.0;
            assert_same_figures(&figures(base), &figures(half));
        }
    }
}

/// Every step halved at once (free flight 1 ms to 0.5 ms, resting contact 250 us to 125 us,
/// impact 50 us to 25 us): the default (geared) strike's figures move by under 1 %.
#[test]
fn peaks_converge_when_every_step_is_halved() {
    for base in [SimConfig::embedded(), stiff_config()] {
        let mut half = base.clone();
        half.sim.stepping.coarse_dt /= 2.0;
        half.sim.stepping.contact_dt /= 2.0;
        half.sim.stepping.fine_dt /= 2.0;
        assert_same_figures(&figures(base), &figures(half));
    }
}

#[test]
fn commands_respect_the_rate_limiter_and_the_torque_limits() {
    let (_, rows) = run();
    let limits = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
    let mut last = [0.0; 7];
    let mut clipped = false;
    for r in &rows {
        for i in 0..7 {
            let t = r.out.tau_cmd[i];
            assert!(
                (t - last[i]).abs() <= 1.0 + 1e-12,
                "joint {} jumps {} N m at t = {}",
                i + 1,
                t - last[i],
                r.t
            );
            assert!(t.abs() <= limits[i] + 1e-12, "joint {} at {} N m", i + 1, t);
            clipped |= t.abs() >= limits[i] - 1e-9;
            last[i] = t;
        }
    }
    assert!(
        clipped,
        "the default strike drives joint 7 into its limit: the check must bind"
    );
}

#[test]
fn plan_matches_the_mujoco_reference_strike() {
    // The MuJoCo reference strike (scripts/mujoco_strike.py, docs/testing.md): qd_strike (1.18269, 0.32007) rad/s on joints 2 and 4
    // for a face velocity of (0, 0, -0.65) m/s; the face center at (0.65, -0.25, 0.27) m.
    let cfg = SimConfig::embedded();
    let p = StrikeParams::load(&ConfigSource::embedded()).unwrap();
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
    assert!((plan.qd_strike[1] - 1.1826939278983308).abs() < 1e-9);
    assert!((plan.qd_strike[3] - 0.32007201937082913).abs() < 1e-9);
    let face = strike::face_position(&cfg.robot, &cfg.hammer, &plan.q_impact);
    assert!(
        (face - nalgebra::Vector3::new(0.65, -0.25, 0.27)).norm() < 1e-9,
        "{face:?}"
    );
    // Position and velocity are continuous at the phase switch.
    let t1 = plan.strike_start();
    let (qa, va) = plan.eval(t1 - 1e-9);
    let (qb, vb) = plan.eval(t1 + 1e-9);
    assert!((qa - qb).norm() < 1e-7 && (va - vb).norm() < 1e-6);
    assert!(plan.eval(0.0).1.norm() < 1e-12, "starts at rest");
}

/// The rapier integrator's free-flight path (the analytic model, RK4 at the 1 ms coarse step)
/// against rapier stepping
/// the whole approach at 0.2 ms: the same strike to within 1 %. (rapier at its own 1 ms coarse
/// step is the less accurate of the two: it loses 3.9 % of the energy of a fast swing.)
#[test]
fn free_flight_path_matches_rapier_stepped_finely() {
    let mut fast = stiff_config();
    fast.sim.joints.transmission = TransmissionModel::Rigid;
    fast.sim.stepping.integrator = Integrator::Rapier;
    let mut fine = fast.clone();
    fine.sim.stepping.free_flight = false;
    fine.sim.stepping.coarse_dt = 2e-4;
    let (a, b) = (figures(fast), figures(fine));
    assert!(a.flight_steps > 500 && b.flight_steps == 0);
    assert_eq!(a.contact_time_s, b.contact_time_s);
    assert_same_figures(&a, &b);
}
