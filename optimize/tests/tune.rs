//! `hammer tune`'s problem: seeded runs reproduce bit for bit, an unreachable target is
//! reported infeasible instead of crashing, and a resumed run continues the interrupted one.

use hammer_env::config::ConfigSource;
use hammer_optimize::cmaes::Snapshot;
use hammer_optimize::objective::{Problem, Target};
use hammer_optimize::settings::TuneConfig;

/// P1's own peak force in the tuned setting (Experiment 2, trial variation off).
fn p1_force() -> f64 {
    let p = problem(1, Target::ForceN(1000.0));
    p.evaluate_params(&p.base_params()).peak_force_N
}

fn problem(budget: usize, target: Target) -> Problem {
    let source = ConfigSource::embedded();
    let (_, mut cfg) = source.load::<TuneConfig>("tune.toml").unwrap();
    cfg.search.budget = budget;
    cfg.search.restarts = 0;
    let mut w = [0.0; 7];
    w[6] = 1.0;
    Problem::new(&source, cfg, target, w).unwrap()
}

#[test]
fn seeded_runs_reproduce_and_improve_on_the_base() {
    let f = p1_force();
    let p = problem(24, Target::ForceN(f));
    let base = p.evaluate_params(&p.base_params());
    assert!(
        base.feasible,
        "P1 delivers its own force: {} N",
        base.peak_force_N
    );
    let (a, na) = p.run(None, |_| {}).unwrap();
    let (b, nb) = p.run(None, |_| {}).unwrap();
    assert_eq!(na, nb);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert!(
        a.objective <= base.objective,
        "CMA-ES starts from the base: {} vs {}",
        a.objective,
        base.objective
    );
}

#[test]
fn an_unreachable_target_is_infeasible_not_a_crash() {
    let p = problem(12, Target::ForceN(1.0e6));
    let (best, n) = p.run(None, |_| {}).unwrap();
    assert_eq!(n, 9, "the budget is strict: one generation of 9 fits in 12");
    assert!(!best.feasible && best.objective.is_finite(), "{best:?}");
}

#[test]
fn a_resumed_run_continues_the_interrupted_one() {
    let f = p1_force();
    let full = problem(36, Target::ForceN(f));
    let (direct, _) = full.run(None, |_| {}).unwrap();
    // Interrupt after the first generations: keep the last snapshot the callback saw.
    let part = problem(18, Target::ForceN(f));
    let mut last: Option<Snapshot> = None;
    part.run(None, |p| last = Some(p.optimizer.snapshot()))
        .unwrap();
    let text = serde_json::to_string(&last.unwrap()).unwrap();
    let (resumed, _) = full
        .run(Some(serde_json::from_str(&text).unwrap()), |_| {})
        .unwrap();
    assert_eq!(
        serde_json::to_string(&direct).unwrap(),
        serde_json::to_string(&resumed).unwrap()
    );
}

#[test]
fn tune_config_parses_and_refuses_unknown_keys() {
    let (_, text) = hammer_env::config::embedded("tune.toml").unwrap();
    let bad = text.replace("[search]", "[search]\nbudgett = 3");
    let err = hammer_env::config::parse::<TuneConfig>(std::path::Path::new("tune.toml"), &bad)
        .unwrap_err();
    assert!(err.to_string().contains("budgett"), "{err}");
    let _ = ConfigSource::embedded()
        .load::<TuneConfig>("tune.toml")
        .unwrap();
}
