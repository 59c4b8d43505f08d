//! Issue 6's criterion, end to end at the default budget: in the Experiment 2 setting with the
//! fitted gripped model (the embedded default), with the target set to the peak force
//! that P1 delivers, the tuned controller delivers that force within 2 % and its peak joint-7
//! torque is at least 10 % below P1's. (On the uncalibrated defaults the stiff sensor spring sets
//! joint 7's peak and the tuner reaches about -3 %: see the README, "Tuning".)

use hammer_env::config::ConfigSource;
use hammer_optimize::session::{TuneRequest, run};
use hammer_optimize::tune::{Problem, Target, TuneConfig};

#[test]
fn the_tuned_controller_beats_p1_by_ten_percent_at_p1s_force() {
    let source = ConfigSource::embedded();
    let (_, config) = source.load::<TuneConfig>("tune.toml").unwrap();
    let mut weights = [0.0; 7];
    weights[6] = 1.0;
    let probe = Problem::new(&source, config.clone(), Target::ForceN(1000.0), weights).unwrap();
    let p1 = probe.evaluate_params(&probe.base_params());
    let req = TuneRequest {
        source,
        config,
        target: Target::ForceN(p1.peak_force_N),
        weights,
        out: None,
        resume: false,
    };
    let outcome = run(&req, |_| {}).unwrap();
    let best = &outcome.best;
    let force_err = (best.peak_force_N - p1.peak_force_N).abs() / p1.peak_force_N;
    let change = best.peak_tau_Nm[6] / p1.peak_tau_Nm[6] - 1.0;
    eprintln!(
        "P1 {:.1} N, {:.2} N m; tuned {:.1} N ({:.2} % off), {:.2} N m ({:+.1} %)",
        p1.peak_force_N,
        p1.peak_tau_Nm[6],
        best.peak_force_N,
        100.0 * force_err,
        best.peak_tau_Nm[6],
        100.0 * change
    );
    assert!(force_err < 0.02, "force off by {:.2} %", 100.0 * force_err);
    assert!(
        change <= -0.10,
        "joint 7 only {:+.1} % against P1",
        100.0 * change
    );
}
