//! The calibrated model (`configs/calibrated`): it is the embedded model but for joint 7's
//! sensor spring, its joint-7 baselines and effects hold issue 4's criteria, and its experiments
//! (like the embedded ones) converge in the physics step.

use hammer_env::config::ConfigSource;
use hammer_env::experiment::{Experiment, PresetStats, TrialResult, Variant};
use hammer_env::gearbox::{GearboxConfig, Transmission};

fn calibrated() -> ConfigSource {
    ConfigSource::dir(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../configs/calibrated"
    ))
}

/// Guards against drift: when `configs/gearbox.toml` changes, the calibrated copy must follow
/// (it once kept an old, nearly undamped sensor damping on joints 1-6, which is what kept the
/// calibrated strike from converging in the step).
#[test]
fn calibrated_gearbox_differs_from_the_default_only_in_joint_7s_spring() {
    let (_, nominal) = ConfigSource::embedded()
        .load::<GearboxConfig>("gearbox.toml")
        .unwrap();
    let (_, cal) = calibrated().load::<GearboxConfig>("gearbox.toml").unwrap();
    let (nominal, cal) = (nominal.per_joint().unwrap(), cal.per_joint().unwrap());
    for i in 0..6 {
        assert_eq!(nominal[i], cal[i], "joint {}", i + 1);
    }
    let (Transmission::Geared(n7), Transmission::Geared(c7)) = (nominal[6], cal[6]) else {
        panic!("joint 7 is geared in both");
    };
    assert_eq!(c7.stiffness, 325.0);
    assert_eq!(c7.damping, 1.0);
    let mut c7_else = c7;
    c7_else.stiffness = n7.stiffness;
    c7_else.damping = n7.damping;
    assert_eq!(c7_else, n7, "joint 7 differs only in the spring");
}

/// The statistics of experiment `name` on the calibrated configs (2 trials, the file's seed).
fn calibrated_stats(name: &str) -> Vec<(String, PresetStats)> {
    let mut e = Experiment::load(&calibrated(), name).unwrap();
    e.spec.trials = 2;
    let cmp = e
        .run(e.spec.seed, &Variant::nominal(), false, &mut |_, _| {})
        .unwrap();
    cmp.stats()
}

/// Issue 4's criteria that the calibration meets: the joint-7 baselines within 30 % of the
/// paper's (Exp 1 A 13, B 11; Exp 2 B 12 N m), B below A at joint 7 and, within 50 ms of
/// contact, at joint 4, and P1 below B at joint 7 with the peak force changing by under 10 %.
#[test]
fn calibrated_baselines_and_effects_hold_the_paper_s_direction() {
    let within = |x: f64, paper: f64| (x / paper - 1.0).abs() <= 0.3;
    let e1 = calibrated_stats("exp1");
    let (a, b) = (&e1[0].1, &e1[1].1);
    assert_eq!((e1[0].0.as_str(), e1[1].0.as_str()), ("A", "B"));
    assert!(
        within(a.tau_mean[6], 13.0),
        "Exp 1 A joint 7 {}",
        a.tau_mean[6]
    );
    assert!(
        within(b.tau_mean[6], 11.0),
        "Exp 1 B joint 7 {}",
        b.tau_mean[6]
    );
    assert!(b.tau_mean[6] < a.tau_mean[6]);
    assert!(
        b.reaction_mean[3] < a.reaction_mean[3],
        "joint 4 within 50 ms"
    );
    assert!(rel(b.force.0, a.force.0) < 0.1);
    let e2 = calibrated_stats("exp2");
    let (b, p1) = (&e2[0].1, &e2[1].1);
    assert_eq!((e2[0].0.as_str(), e2[1].0.as_str()), ("B", "P1"));
    assert!(
        within(b.tau_mean[6], 12.0),
        "Exp 2 B joint 7 {}",
        b.tau_mean[6]
    );
    assert!(p1.tau_mean[6] < b.tau_mean[6]);
    assert!(rel(p1.force.0, b.force.0) < 0.1);
}

/// Trial 0 (seed 1) of every preset of experiment `name` on `source`, with every physics step
/// divided by `refine`.
fn trials(source: &ConfigSource, name: &str, refine: f64) -> Vec<(String, TrialResult)> {
    let mut e = Experiment::load(source, name).unwrap();
    let s = &mut e.sim.sim.stepping;
    s.coarse_dt /= refine;
    s.contact_dt /= refine;
    s.fine_dt /= refine;
    s.terms_dt /= refine;
    e.presets
        .iter()
        .map(|p| {
            let r = e.run_trial(p, 0, 1, &Variant::nominal(), false).unwrap();
            (p.name.clone(), r)
        })
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Halving every step (coarse 1 ms to 0.5 ms, contact and fine steps too) moves the
/// experiments' peak force and joint-7 peak by under 2 %, joints 2 and 4 by under 5 %, and the
/// M3 switch not at all, on the calibrated and on the embedded configs.
#[test]
fn experiments_converge_in_the_step() {
    for (config, source) in [
        ("calibrated", calibrated()),
        ("embedded", ConfigSource::embedded()),
    ] {
        for name in ["exp1", "exp2", "exp3"] {
            let (coarse, fine) = (trials(&source, name, 1.0), trials(&source, name, 2.0));
            for ((p, a), (_, b)) in coarse.iter().zip(&fine) {
                check(&format!("{config} {name} {p}"), a, b);
            }
        }
    }
}

/// The figures of trials `a` and `b` (the same trial at two steps) agree.
fn check(tag: &str, a: &TrialResult, b: &TrialResult) {
    let (ma, mb) = (&a.metrics, &b.metrics);
    assert!(
        rel(ma.peak_force_n, mb.peak_force_n) < 0.02,
        "{tag}: force {} vs {} N",
        ma.peak_force_n,
        mb.peak_force_n
    );
    for (j, tol) in [(1, 0.05), (3, 0.05), (6, 0.02)] {
        let reaction = (a.peak_tau_reaction_nm[j], b.peak_tau_reaction_nm[j]);
        let whole = (ma.peak_tau_nm[j], mb.peak_tau_nm[j]);
        for (what, (x, y)) in [("peak", whole), ("reaction", reaction)] {
            assert!(
                rel(x, y) < tol,
                "{tag}: joint {} {what} {x} vs {y} N m",
                j + 1
            );
        }
    }
    let (sa, sb) = (a.t_switch.unwrap(), b.t_switch.unwrap());
    let (ca, cb) = (ma.contact_time_s.unwrap(), mb.contact_time_s.unwrap());
    assert!(
        (sa - ca - 1e-3).abs() < 1e-9 && (sb - cb - 1e-3).abs() < 1e-9,
        "{tag}: M3 one tick after contact ({sa} vs {ca}, {sb} vs {cb})"
    );
}
