//! Regression tests for issue 30 (faults, round two): plans that cannot reach the target as
//! asked, step sizes and counts without a plausible range, a libfranka log cut mid-row, preset
//! files that clash or whose table pulse never acts, and input files that are not regular
//! files (a FIFO, a link to /dev/zero, a directory).

use std::path::{Path, PathBuf};

use hammer_env::config::{ConfigFile, ConfigSource, embedded};
use hammer_env::experiment::Experiment;
use hammer_env::sim::SimConfig;
use hammer_env::strike::{StrikeParams, StrikePlan, run_pd_strike};
use hammer_env::task::{TaskOptions, TaskSetup};

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hammer-issue30-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(name: &str) -> String {
    embedded(name).unwrap().1
}

/// Experiment 2 with its file edited by `edit`, loaded.
fn exp2_with(edit: impl Fn(&str) -> String) -> hammer_env::Result<Experiment> {
    let name = "experiments/exp2.toml";
    let source = ConfigSource::embedded().with_text(name, edit(&text(name)));
    Experiment::load(&source, "exp2")
}

#[test]
fn a_strike_planned_at_about_zero_speed_or_upward_is_refused_naming_the_file() {
    let v = "v_t = [0.0, 0.0, -0.65, 0.0, 0.0, 0.0]";
    assert!(text("experiments/exp2.toml").contains(v));
    for (bad, found) in [
        ("v_t = [0.0, 0.0, -1e-6, 0.0, 0.0, 0.0]", "1.000e-6 m/s"),
        ("v_t = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "0.000e0 m/s"),
        ("v_t = [0.0, 0.0, 0.65, 0.0, 0.0, 0.0]", "-6.500e-1 m/s"),
    ] {
        let e = exp2_with(|t| t.replace(v, bad)).expect_err(bad).to_string();
        assert_mentions(
            &e,
            &[
                "experiments/exp2.toml",
                "[plan] and [target]",
                "approaches the plate at",
                found,
                "expected at least 0.05 m/s toward the plate",
            ],
        );
    }
    // At the floor it plans.
    exp2_with(|t| t.replace(v, "v_t = [0.0, 0.0, -0.05, 0.0, 0.0, 0.0]")).unwrap();
}

#[test]
fn a_plan_that_touches_the_plate_before_the_strike_phase_is_refused() {
    let s = "standoff = 0.0";
    assert!(text("experiments/exp2.toml").contains(s));
    // The face aimed 20 cm below the plate's surface: at 0.65 m/s over 0.15 s it starts 9.75
    // cm above the target, so under the plate.
    let e = exp2_with(|t| t.replace(s, "standoff = -0.2"))
        .expect_err("below the plate")
        .to_string();
    assert_mentions(
        &e,
        &[
            "experiments/exp2.toml",
            "the planned face reaches the plate at t = 0.000 s",
            "before the strike phase begins at 0.7 s",
        ],
    );
}

#[test]
fn a_preset_speed_or_an_env_strike_speed_of_about_zero_is_refused() {
    let exp = Experiment::load(&ConfigSource::embedded(), "exp2").unwrap();
    let mut p = exp.presets[0].clone();
    p.speed = Some(1e-6);
    let e = exp.for_preset(&p).expect_err("1e-6 m/s").to_string();
    assert_mentions(&e, &["infeasible", "approaches the plate at 1.000e-6 m/s"]);
    p.speed = Some(0.5);
    exp.for_preset(&p).unwrap();

    let options = TaskOptions {
        strike_speed_m_s: Some(1e-6),
        ..TaskOptions::default()
    };
    let e = TaskSetup::new(&ConfigSource::embedded(), options)
        .expect_err("1e-6 m/s")
        .to_string();
    assert_mentions(&e, &["approaches the plate at 1.000e-6 m/s"]);
}

#[test]
fn the_pd_strike_refuses_an_upward_or_still_face_velocity() {
    let name = "strike.toml";
    let v = "face_velocity = [0.0, 0.0, -0.65]";
    assert!(text(name).contains(v));
    for (bad, found) in [
        ("face_velocity = [0.0, 0.0, 0.65]", "-6.500e-1"),
        ("face_velocity = [0.0, 0.0, -1e-6]", "1.000e-6"),
    ] {
        let source = ConfigSource::embedded().with_text(name, text(name).replace(v, bad));
        let params = StrikeParams::load(&source).unwrap();
        let cfg = SimConfig::load(&source).unwrap();
        let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &params).unwrap();
        let mut sim = hammer_env::sim::Sim::new(cfg).unwrap();
        let e = run_pd_strike(&mut sim, &plan, params.t_end, None)
            .expect_err(bad)
            .to_string();
        assert_mentions(&e, &["infeasible", "approaches the plate at", found]);
    }
}

/// `sim.toml` with `from` replaced by `to`, loaded.
fn sim_with(from: &str, to: &str) -> String {
    let name = "sim.toml";
    assert!(text(name).contains(from), "{from}");
    let source = ConfigSource::embedded().with_text(name, text(name).replace(from, to));
    match SimConfig::load(&source) {
        Ok(_) => panic!("{to}: accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_step_size_and_count_has_a_plausible_range() {
    for (from, to, key, expected) in [
        (
            "fine_dt = 2.5e-5",
            "fine_dt = 1e-12",
            "stepping.fine_dt",
            "[1e-7, 0.01]",
        ),
        (
            "coarse_dt = 0.001 ",
            "coarse_dt = 1e-12 ",
            "stepping.coarse_dt",
            "[1e-7, 0.01]",
        ),
        (
            "contact_dt = 2.5e-4",
            "contact_dt = 1e-10",
            "stepping.contact_dt",
            "[1e-7, 0.01]",
        ),
        (
            "ring_substeps = 16",
            "ring_substeps = 1000000000",
            "stepping.ring_substeps",
            "1 to 1024",
        ),
        (
            "hold_ticks = 2",
            "hold_ticks = 4000000000",
            "stepping.hold_ticks",
            "at most 1000",
        ),
        (
            "ring_time = 0.02",
            "ring_time = 1e300",
            "stepping.ring_time",
            "[0, 1]",
        ),
        (
            "terms_dt = 1.25e-4",
            "terms_dt = 1e300",
            "stepping.terms_dt",
            "[0, 0.01]",
        ),
        (
            "lookahead = 2.0",
            "lookahead = 1e300",
            "stepping.lookahead",
            "[0, 1000]",
        ),
        (
            "gap_margin = 0.0005",
            "gap_margin = 1e300",
            "stepping.gap_margin",
            "[0, 1]",
        ),
        (
            "settle_speed = 0.05",
            "settle_speed = 1e300",
            "stepping.settle_speed",
            "[0, 100]",
        ),
    ] {
        let e = sim_with(from, to);
        assert_mentions(&e, &["sim.toml", key, expected]);
    }
}

#[test]
fn a_log_cut_mid_row_is_refused_naming_the_line() {
    let log = hammer_env::franka_log::FrankaLog::parse(
        Path::new("x.csv"),
        &"time,q1\n".replace("q1", &cols()),
    );
    assert!(log.is_err(), "a header only is no log");
    let full = format!("time,{}\n0,{}\n0.001,{}\n", cols(), zeros(), zeros());
    hammer_env::franka_log::FrankaLog::parse(Path::new("x.csv"), &full).unwrap();
    let cut = &full[..full.len() - 3];
    let e = hammer_env::franka_log::FrankaLog::parse(Path::new("x.csv"), cut)
        .expect_err("cut mid-row")
        .to_string();
    assert_mentions(
        &e,
        &[
            "x.csv",
            "line 3",
            "expected each row to end with a newline",
            "ending mid-row",
        ],
    );
}

fn cols() -> String {
    let mut c = Vec::new();
    for s in ["q", "dq", "tau_J", "tau_ext_hat_filtered", "tau_J_d"] {
        for j in 1..=7 {
            c.push(format!("{s}{j}"));
        }
    }
    c.join(",")
}

fn zeros() -> String {
    vec!["0"; 35].join(",")
}

#[test]
fn two_preset_files_of_one_name_or_a_table_pulse_outside_the_trial_are_refused() {
    let d = scratch("presets");
    let (a, b) = (d.join("a.toml"), d.join("b.toml"));
    std::fs::write(
        &a,
        "[learned]\nalpha = 1.0\ngamma = 50.0\nt_margin = 0.0\nbeta = 0.0\nzeta = 0.0\n",
    )
    .unwrap();
    std::fs::copy(&a, &b).unwrap();
    let exp = || Experiment::load(&ConfigSource::embedded(), "exp2").unwrap();
    exp()
        .with_presets(&ConfigSource::embedded(), &[], std::slice::from_ref(&a))
        .unwrap();
    let e = exp()
        .with_presets(&ConfigSource::embedded(), &[], &[a.clone(), b.clone()])
        .expect_err("the same name twice")
        .to_string();
    assert_mentions(&e, &["b.toml", "learned", "also in", "a.toml"]);
    for t0 in ["-0.5", "5.0"] {
        std::fs::write(
            &b,
            format!("[table]\nalpha = 0.0\ngamma = 50.0\nt_margin = 0.0\nbeta = 0.0\nzeta = 0.0\npulse = {{ kind = \"table\", t0 = {t0}, dt = 0.001, values = [1.0, 2.0] }}\n"),
        )
        .unwrap();
        let e = exp()
            .with_presets(&ConfigSource::embedded(), &[], std::slice::from_ref(&b))
            .expect_err(t0)
            .to_string();
        assert_mentions(
            &e,
            &["b.toml", "table.pulse.t0", "within the trial [0, 1.15) s"],
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_config_or_experiment_that_is_a_fifo_a_device_or_a_directory_is_refused() {
    let d = scratch("kinds");
    let fifo = d.join("hammer.toml");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let e = SimConfig::load(&ConfigSource::dir(&d))
        .expect_err("FIFO")
        .to_string();
    assert_mentions(
        &e,
        &[
            "hammer.toml",
            "expected a regular file",
            "found a named pipe (FIFO)",
        ],
    );
    std::fs::remove_file(&fifo).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &fifo).unwrap();
    let e = SimConfig::load(&ConfigSource::dir(&d))
        .expect_err("/dev/zero")
        .to_string();
    assert_mentions(&e, &["hammer.toml", "found a character device"]);
    std::fs::remove_file(&fifo).unwrap();
    let exp = d.join("exp.toml");
    std::fs::create_dir(&exp).unwrap();
    let e = Experiment::load(&ConfigSource::embedded(), exp.to_str().unwrap())
        .expect_err("a directory")
        .to_string();
    assert_mentions(&e, &["exp.toml", "found a directory"]);
    std::fs::remove_dir_all(&d).unwrap();
}
