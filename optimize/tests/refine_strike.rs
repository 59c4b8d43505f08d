//! The pulse refinement on the real strike (Experiment 2, embedded defaults): the table it
//! returns holds the torque and rate limits, the command the robot receives holds them in every
//! tick, steps are only kept when they improve, and the run reproduces bit for bit.

use hammer_env::config::ConfigSource;
use hammer_env::controller::Mode;
use hammer_optimize::objective::{Problem, Target};
use hammer_optimize::refine::{RefineConfig, refine};
use hammer_optimize::settings::TuneConfig;

fn problem() -> Problem {
    let source = ConfigSource::embedded();
    let (_, cfg) = source.load::<TuneConfig>("tune.toml").unwrap();
    let mut w = [0.0; 7];
    w[6] = 1.0;
    Problem::new(&source, cfg, Target::ForceN(1217.7), w).unwrap()
}

fn small() -> RefineConfig {
    RefineConfig {
        ticks_before: 8,
        ticks_after: 6,
        iterations: 2,
        ..RefineConfig::default()
    }
}

#[test]
fn the_refined_pulse_holds_the_limits_and_only_improves() {
    let p = problem();
    let base = p.evaluate_params(&p.base_params());
    let cfg = small();
    let mut seen = Vec::new();
    let r = refine(&p, &base, &cfg, |s, b| seen.push((s.clone(), b.objective))).unwrap();
    let table = r.best.pulse_table.as_ref().expect("a table pulse");
    assert_eq!(table.values.len(), 14);
    let (peak, step) = table.peak_and_max_step();
    assert!(peak <= 12.0 + 1e-12, "torque limit: {peak}");
    assert!(step <= 1.0 + 1e-12, "rate limit incl. the ends: {step}");
    assert!(r.best.objective <= r.start.objective);
    assert!(r.iterations >= 1 && r.strikes > 14);
    // The best objective never rises, and it is the best accepted trial.
    for w in seen.windows(2) {
        assert!(w[1].1 <= w[0].1);
    }
    // The command sent through the torque interface keeps 12 N m and 1 N m per tick at joint 7.
    let ctrl = p.controller_of(&r.best);
    let trial = p.strike(&ctrl, true).expect("the refined strike runs");
    let mut prev = trial.rows[0].out.tau_cmd[6];
    for row in &trial.rows {
        let tau = row.out.tau_cmd[6];
        assert!(tau.abs() <= 12.0 + 1e-9, "t = {}: {tau}", row.t);
        assert!(
            (tau - prev).abs() <= 1.0 + 1e-6,
            "t = {}: step {}",
            row.t,
            tau - prev
        );
        prev = tau;
    }
    assert!(trial.rows.iter().any(|r| r.mode == Mode::M3));
    // Bit-identical when repeated (the finite differences run in parallel).
    let again = refine(&p, &base, &cfg, |_, _| {}).unwrap();
    assert_eq!(
        serde_json::to_string(&r).unwrap(),
        serde_json::to_string(&again).unwrap()
    );
}
