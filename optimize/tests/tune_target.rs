//! Issue 6's criterion, end to end at the default budget: in the Experiment 2 setting, with the
//! target set to the peak force that P1 delivers, the tuned controller delivers that force within
//! 2 % and its peak joint-7 torque is well below P1's: at least 10 % on the first fit
//! (`model = "fitted_v1"`, where the criterion was set, and whose first-order flight step
//! overstated the pulse's effect), at least 8 % on the embedded default (where `hammer tune`
//! reaches -10.4 %, and -8.9 % on the previous default `fitted_v2`: docs/tuning.md). (On the stiff
//! defaults the stiff sensor spring sets joint 7's peak and the tuner reaches about -3 %.)

use hammer_env::config::ConfigSource;
use hammer_optimize::objective::{Problem, Target};
use hammer_optimize::session::{TuneRequest, run};
use hammer_optimize::settings::TuneConfig;

#[test]
fn the_tuned_controller_beats_p1_at_p1s_force() {
    let first_fit = ConfigSource::embedded().with_model("fitted_v1").unwrap();
    for (name, source, needed) in [
        ("fitted_v1", first_fit, -0.10),
        ("embedded", ConfigSource::embedded(), -0.08),
    ] {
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
            population: None,
        };
        let outcome = run(&req, |_| {}).unwrap();
        let best = &outcome.best;
        let force_err = (best.peak_force_N - p1.peak_force_N).abs() / p1.peak_force_N;
        let change = best.peak_tau_Nm[6] / p1.peak_tau_Nm[6] - 1.0;
        eprintln!(
            "{name}: P1 {:.1} N, {:.2} N m; tuned {:.1} N ({:.2} % off), {:.2} N m ({:+.1} %)",
            p1.peak_force_N,
            p1.peak_tau_Nm[6],
            best.peak_force_N,
            100.0 * force_err,
            best.peak_tau_Nm[6],
            100.0 * change
        );
        assert!(
            force_err < 0.02,
            "{name}: force off by {:.2} %",
            100.0 * force_err
        );
        assert!(
            change <= needed,
            "{name}: joint 7 only {:+.1} % against P1 (needed {:+.0} %)",
            100.0 * change,
            100.0 * needed
        );
    }
}
