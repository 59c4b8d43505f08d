//! The embedded default is the model fitted to the paper's Experiments 1 and 2 (`hammer calibrate
//! configs/calibration/paper.toml`, docs/calibration.md): its figures over the documented
//! reaction window hold the criteria it was fitted to, and its experiments (like those of the
//! earlier stiff-sensor model, `configs/stiff`) converge in the physics step.

use hammer_env::config::ConfigSource;
use hammer_env::experiment::{Experiment, PresetStats, TrialResult, Variant};
use hammer_env::gearbox::{GearboxConfig, Transmission};
use hammer_env::hammer::MountKind;
use hammer_env::sim::SimConfig;

fn fitted() -> ConfigSource {
    ConfigSource::embedded()
}

fn stiff() -> ConfigSource {
    ConfigSource::dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/stiff"))
}

fn fitted_v1() -> ConfigSource {
    ConfigSource::embedded().with_model("fitted_v1").unwrap()
}

fn fitted_v2() -> ConfigSource {
    ConfigSource::embedded().with_model("fitted_v2").unwrap()
}

fn calibrated() -> ConfigSource {
    ConfigSource::dir(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../configs/calibrated"
    ))
}

/// The superseded `configs/calibrated` (kept for the earlier figures) is `configs/stiff` but for
/// joint 7's spring. Guards against drift: when the stiff gearbox changes, the calibrated copy
/// must follow (it once kept an old, nearly undamped sensor damping on joints 1-6, which is what
/// kept the calibrated strike from converging in the step), and its other files are the stiff
/// ones.
#[test]
fn calibrated_differs_from_stiff_only_in_joint_7s_spring() {
    let dir = |d: &str| {
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs")).join(d)
    };
    for f in [
        "loadcell.toml",
        "controllers.toml",
        "hammer.toml",
        "experiments/exp1.toml",
        "experiments/exp2.toml",
        "experiments/exp3.toml",
    ] {
        let text = |d: &str| std::fs::read_to_string(dir(d).join(f)).unwrap();
        let (cal, stiff) = (text("calibrated"), text("stiff"));
        let body = |t: &str| {
            t.lines()
                .filter(|l| !l.starts_with('#'))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(body(&cal), body(&stiff), "{f}");
    }
    let (_, nominal) = stiff().load::<GearboxConfig>("gearbox.toml").unwrap();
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

/// The default holds the hammer in the gripper; `configs/stiff` is the rigid hammer on the stiff
/// sensor of before.
#[test]
fn the_default_grips_the_hammer_and_stiff_keeps_the_old_model() {
    let d = SimConfig::embedded();
    assert_eq!(d.hammer.mount.kind, MountKind::Compliant);
    assert_eq!(d.hammer.mount.slip_torque, None);
    let s = SimConfig::load(&stiff()).unwrap();
    assert_eq!(s.hammer.mount.kind, MountKind::Rigid);
}

/// The statistics of experiment `name` on `source` (2 trials, the file's seed).
fn stats(source: &ConfigSource, name: &str) -> Vec<(String, PresetStats)> {
    let mut e = Experiment::load(source, name).unwrap();
    e.spec.trials = 2;
    let cmp = e
        .run(e.spec.seed, &Variant::nominal(), false, &mut |_, _| {})
        .unwrap();
    cmp.stats()
}

/// The criteria on the embedded (fitted) model over the reaction window (50 ms from the
/// first contact, fixed before the comparison): Exp 1 A (joints 4 and 7) and B (joint 7), Exp 2
/// B (joint 7) within 30 % of the paper's; B below A at joints 4 and 7, P1 below B at joint 7,
/// with the peak force within 10 %.
#[test]
fn the_fitted_model_reproduces_the_paper_s_baselines_and_directions() {
    let within = |x: f64, paper: f64| (x / paper - 1.0).abs() <= 0.3;
    let source = fitted();
    let e1 = stats(&source, "exp1");
    let (a, b) = (&e1[0].1, &e1[1].1);
    assert_eq!((e1[0].0.as_str(), e1[1].0.as_str()), ("A", "B"));
    let (a7, b7, a4, b4) = (
        a.reaction_mean[6],
        b.reaction_mean[6],
        a.reaction_mean[3],
        b.reaction_mean[3],
    );
    assert!(within(a7, 13.0), "Exp 1 A joint 7 {a7}");
    assert!(within(b7, 11.0), "Exp 1 B joint 7 {b7}");
    assert!(within(a4, 12.0), "Exp 1 A joint 4 {a4}");
    assert!(
        b7 < a7 && b4 < a4,
        "B below A: joint 7 {b7} vs {a7}, joint 4 {b4} vs {a4}"
    );
    assert!(rel(b.force.0, a.force.0) < 0.1);
    let e2 = stats(&source, "exp2");
    let (b, p1) = (&e2[0].1, &e2[1].1);
    assert_eq!((e2[0].0.as_str(), e2[1].0.as_str()), ("B", "P1"));
    assert!(
        within(b.reaction_mean[6], 12.0),
        "Exp 2 B joint 7 {}",
        b.reaction_mean[6]
    );
    assert!(p1.reaction_mean[6] < b.reaction_mean[6]);
    assert!(rel(p1.force.0, b.force.0) < 0.1);
}

/// An embedded model's files are named by that model in labels and errors, and the default's
/// files come through where the model has none.
#[test]
fn each_embedded_model_names_its_own_files() {
    for model in ["fitted_v2", "fitted_v1", "stiff"] {
        let source = ConfigSource::embedded().with_model(model).unwrap();
        let (label, _) = source.read("gearbox.toml").unwrap();
        assert_eq!(
            label,
            std::path::Path::new("<embedded>/configs")
                .join(model)
                .join("gearbox.toml")
        );
    }
    let (label, text) = fitted_v2().read("fr3.toml").unwrap();
    assert_eq!(text, ConfigSource::embedded().read("fr3.toml").unwrap().1);
    assert!(!label.to_string_lossy().contains("fitted_v2"), "{label:?}");
}

/// `model = "fitted_v1"` (`configs/fitted_v1`, `FR3Hammer-v1`'s model) and `model =
/// "fitted_v2"` (`configs/fitted_v2`, `FR3Hammer-v2`'s) keep the earlier defaults (v1 its
/// first-order flight step): their experiments give the figures the docs quoted for them (5
/// trials, reaction window, N m, to the quoted rounding): joint 7, and for v2 Exp 1's joint 4.
#[test]
fn the_earlier_fits_keep_their_figures() {
    type Quoted = [(&'static str, f64, Option<f64>); 2];
    let cases: [(ConfigSource, &str, Quoted); 4] = [
        (
            fitted_v1(),
            "exp1",
            [("A", 14.07, None), ("B", 11.42, None)],
        ),
        (
            fitted_v1(),
            "exp2",
            [("B", 11.44, None), ("P1", 10.28, None)],
        ),
        (
            fitted_v2(),
            "exp1",
            [("A", 13.90, Some(8.26)), ("B", 11.37, Some(2.71))],
        ),
        (
            fitted_v2(),
            "exp2",
            [("B", 11.35, None), ("P1", 10.31, None)],
        ),
    ];
    for (source, name, quoted) in cases {
        let e = Experiment::load(&source, name).unwrap();
        assert_eq!(e.spec.trials, 5);
        let cmp = e
            .run(e.spec.seed, &Variant::nominal(), false, &mut |_, _| {})
            .unwrap();
        for ((preset, s), (p, j7, j4)) in cmp.stats().iter().zip(quoted) {
            assert_eq!(preset, p);
            assert!(
                (s.reaction_mean[6] - j7).abs() < 0.006,
                "{name} {p}: joint 7 {} against the quoted {j7}",
                s.reaction_mean[6]
            );
            if let Some(j4) = j4 {
                assert!(
                    (s.reaction_mean[3] - j4).abs() < 0.006,
                    "{name} {p}: joint 4 {} against the quoted {j4}",
                    s.reaction_mean[3]
                );
            }
        }
    }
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
/// M3 switch not at all on the stiff config (one tick after contact at both steps); on the
/// embedded (gripped) one, M3 fires within 2 ticks of contact and moves by a tick at most.
#[test]
fn experiments_converge_in_the_step() {
    for (config, source) in [("embedded", fitted()), ("stiff", stiff())] {
        for name in ["exp1", "exp2", "exp3"] {
            let (coarse, fine) = (trials(&source, name, 1.0), trials(&source, name, 2.0));
            for ((p, a), (_, b)) in coarse.iter().zip(&fine) {
                check(&format!("{config} {name} {p}"), config == "embedded", a, b);
            }
        }
    }
}

/// P1's effect on joint 7 (its reaction peak against B's, trial 0 of Exp 2) converges in the
/// flight step after the impact: with every step halved and the ringing flight step a quarter of
/// the default's (15.6 us against 62.5 us) it moves by under half a point, on the default and on
/// `fitted_v2`. On `fitted_v2`'s lightly damped grip (ratio 0.045), leaving the ringing steps
/// out (the swing's two flight steps per tick throughout) moves it by over a point, so the test
/// sees a flight step that does not converge; the default's grip (ratio 0.37) rings too little
/// for that (docs/calibration.md, "The flight step after an impact").
#[test]
fn the_pulse_effect_converges_in_the_flight_step() {
    let effect = |source: &ConfigSource, refine: f64, ring: u32| {
        let mut e = Experiment::load(source, "exp2").unwrap();
        refine_steps(&mut e, refine);
        e.sim.sim.stepping.ring_substeps = ring;
        let j7: Vec<f64> = e
            .presets
            .iter()
            .map(|p| {
                e.run_trial(p, 0, 1, &Variant::nominal(), false)
                    .unwrap()
                    .peak_tau_reaction_nm[6]
            })
            .collect();
        assert_eq!(e.presets[1].name, "P1");
        100.0 * (j7[1] / j7[0] - 1.0)
    };
    for (name, source) in [("embedded", fitted()), ("fitted_v2", fitted_v2())] {
        let (default, fine) = (effect(&source, 1.0, 16), effect(&source, 2.0, 32));
        assert!(
            default < -4.0 && (default - fine).abs() < 0.5,
            "{name}: P1/B joint 7 {default:.2} % at the default steps, {fine:.2} % at half of \
             every step"
        );
        if name == "fitted_v2" {
            let without = effect(&source, 1.0, 1);
            assert!(
                (without - fine).abs() > 1.0,
                "{name}: without ringing steps {without:.2} % against {fine:.2} %: the test no \
                 longer sees the first-order flight step"
            );
        }
    }
}

/// The figures of trials `a` and `b` (the same trial at two steps) agree.
fn check(tag: &str, gripped: bool, a: &TrialResult, b: &TrialResult) {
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
    let ticks = |s: f64, c: f64| ((s - c) / 1e-3).round() as i64;
    if gripped {
        // The criterion: within 2 ticks of contact at both steps. The first touch of
        // the gripped head (Exp 3's inclined plate) may land a tick earlier at the finer step,
        // and the switch with it: by one tick at most.
        assert!(
            (1..=2).contains(&ticks(sa, ca))
                && (1..=2).contains(&ticks(sb, cb))
                && ticks(sa, sb).abs() <= 1,
            "{tag}: M3 within 2 ticks of contact, moving a tick at most ({sa} vs {ca}, {sb} vs {cb})"
        );
    } else {
        assert!(
            (sa - ca - 1e-3).abs() < 1e-9 && (sb - cb - 1e-3).abs() < 1e-9,
            "{tag}: M3 one tick after contact ({sa} vs {ca}, {sb} vs {cb})"
        );
    }
}

/// The M3 trigger on the gripped hammer (docs/calibration.md, "The M3 trigger"): the rigid-load
/// estimate `|tau_ext_hat_7|` rings above the paper's 0.1 N m in the swing but stays below the
/// fitted presets' 1 N m, so with 0.1 the switch fires before the hammer reaches the plate.
#[test]
fn the_grip_needs_a_trigger_above_the_paper_s() {
    let e = Experiment::load(&fitted(), "exp1").unwrap();
    let mut a = e.presets[0].clone();
    assert_eq!(a.trigger_nm, 1.0);
    a.trigger_nm = f64::INFINITY;
    let r = e.run_trial(&a, 0, 1, &Variant::nominal(), true).unwrap();
    let contact = r.metrics.contact_time_s.unwrap();
    let swing = r
        .rows
        .iter()
        .filter(|row| row.t < contact)
        .map(|row| row.out.tau_ext[6].abs())
        .fold(0.0, f64::max);
    eprintln!("largest |tau_ext_hat_7| before contact: {swing:.3} N m");
    assert!(swing > 0.1 && swing < 1.0, "{swing} N m");
    a.trigger_nm = 0.1;
    let r = e.run_trial(&a, 0, 1, &Variant::nominal(), false).unwrap();
    let early = r.t_switch.unwrap();
    eprintln!(
        "with 0.1 N m: switch {:.1} ms before contact",
        (contact - early) * 1e3
    );
    assert!(
        early < contact - 0.01,
        "switch {early} s, contact {contact} s"
    );
}

/// Every step of `e`'s stepping divided by `refine`.
fn refine_steps(e: &mut Experiment, refine: f64) {
    let s = &mut e.sim.sim.stepping;
    s.coarse_dt /= refine;
    s.contact_dt /= refine;
    s.fine_dt /= refine;
    s.terms_dt /= refine;
}

/// The step converges at both ends of `FR3HammerPulseAdapt-v0`'s stiffness range (the load
/// cell's stiffness scaled by 0.3 and 3, its damping by the square root): every step divided
/// by 4 moves B's peak force and joint-7 reaction by under 1 %, and P1's effect by under 1
/// point (printed with `--nocapture`; measured: 0.24 %, 0.14 % and 0.14 points at 0.3, 0.71 %,
/// 0.14 % and 0.01 points at 3).
#[test]
fn the_step_converges_at_the_ends_of_the_adapt_stiffness_range() {
    let run = |scale: f64, refine: f64| {
        let mut e = Experiment::load(&fitted(), "exp2").unwrap();
        refine_steps(&mut e, refine);
        let lc = &mut e.sim.loadcell.spring;
        lc.stiffness *= scale;
        lc.damping *= scale.sqrt();
        let r: Vec<TrialResult> = e
            .presets
            .iter()
            .map(|p| e.run_trial(p, 0, 1, &Variant::nominal(), false).unwrap())
            .collect();
        assert_eq!(
            (e.presets[0].name.as_str(), e.presets[1].name.as_str()),
            ("B", "P1")
        );
        let effect = 100.0 * (r[1].peak_tau_reaction_nm[6] / r[0].peak_tau_reaction_nm[6] - 1.0);
        (
            r[0].metrics.peak_force_n,
            r[0].peak_tau_reaction_nm[6],
            effect,
        )
    };
    for scale in [0.3, 3.0] {
        let ((f, t, e), (f4, t4, e4)) = (run(scale, 1.0), run(scale, 4.0));
        eprintln!(
            "stiffness x{scale}: force {:.2} %, joint 7 {:.2} %, P1/B {:.2} points",
            100.0 * rel(f, f4),
            100.0 * rel(t, t4),
            (e - e4).abs()
        );
        assert!(
            rel(f, f4) < 0.01 && rel(t, t4) < 0.01 && (e - e4).abs() < 1.0,
            "stiffness x{scale}: force {f:.1} / {f4:.1} N, joint 7 {t:.3} / {t4:.3} N m, P1/B \
             {e:.2} / {e4:.2} % at the default / every step divided by 4"
        );
    }
}
