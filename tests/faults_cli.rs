//! Regression tests for issue 14's silent wrong answers of the command line (docs/faults.md):
//! each bad input below once exited 0 with an answer other than the one asked for; now it is a
//! clear error (naming the path, file, key or argument) or a documented warning.

#[path = "common/cli.rs"]
mod cli;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(args: &[&dyn AsRef<OsStr>]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hammer"))
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .expect("run hammer")
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

/// A config directory holding the embedded `name`, edited by `edit`.
fn config_with(tag: &str, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let dir = cli::scratch(tag);
    let (_, text) = hammer_env::config::embedded(name).unwrap();
    let edited = edit(&text);
    assert_ne!(edited, text, "{name}: the edit changed nothing");
    std::fs::write(dir.join(name), edited).unwrap();
    dir
}

#[test]
fn config_dir_missing_file_empty_or_misspelled_is_an_error_naming_the_path() {
    let base = cli::scratch("faults-config-dir");
    let missing = base.join("no-such-dir");
    let file = base.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let empty = base.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let misspelled = base.join("misspelled");
    std::fs::create_dir_all(&misspelled).unwrap();
    std::fs::write(misspelled.join("hammr.toml"), "").unwrap();
    for (dir, what) in [
        (&missing, "no such directory"),
        (&file, "not a directory"),
        (&empty, "holds no config file"),
        (&misspelled, "not a config file name"),
    ] {
        for cmd in ["simulate", "tune"] {
            let mut args: Vec<&dyn AsRef<OsStr>> = vec![&cmd, &"--config", dir];
            if cmd == "tune" {
                args.extend([&"--target-force" as &dyn AsRef<OsStr>, &"1000"]);
                args.extend([&"--out" as &dyn AsRef<OsStr>, &base]);
            }
            let err = cli::hammer_fails(&args);
            assert_mentions(&err, &[dir.to_str().unwrap(), what]);
        }
    }
    // The misspelled name is answered with the known names.
    let err = cli::hammer_fails(&[&"experiment", &"exp2", &"--config", &misspelled]);
    assert_mentions(&err, &["hammr.toml", "hammer.toml", "loadcell.toml"]);
    let err = cli::hammer_fails(&[&"calibrate", &"x.toml", &"--config", &empty]);
    assert_mentions(&err, &["empty", "holds no config file"]);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn the_shipped_config_directories_are_accepted() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    for dir in ["", "stiff", "calibrated"] {
        hammer_env::config::ConfigSource::checked_dir(root.join(dir))
            .unwrap_or_else(|e| panic!("configs/{dir}: {e}"));
    }
}

#[test]
fn an_experiment_path_is_read_as_the_file_and_a_name_must_be_bare() {
    // An existing file is the spec itself (here not TOML): the error names that file.
    let err = cli::hammer_fails(&[&"experiment", &"/etc/passwd"]);
    assert!(!err.contains("experiments/"), "{err}");
    assert_mentions(&err, &["/etc/passwd"]);
    // A path that does not exist, and a name that is not bare.
    let err = cli::hammer_fails(&[&"experiment", &"nowhere/exp9.toml"]);
    assert_mentions(&err, &["nowhere/exp9.toml", "no such file"]);
    let err = cli::hammer_fails(&[&"experiment", &"exp 2"]);
    assert_mentions(&err, &["bare name", "\"exp 2\""]);
    let err = cli::hammer_fails(&[&"experiment", &"exp9"]);
    assert_mentions(&err, &["no experiment \"exp9\"", "exp1, exp2, exp3"]);
}

#[test]
fn a_strike_that_never_touches_the_plate_says_so() {
    // The load cell 30 cm below its place: out of the hammer's reach.
    let dir = config_with("faults-no-contact", "loadcell.toml", |t| {
        t.replace(
            "surface_center = [0.65, -0.25, 0.2689]",
            "surface_center = [0.65, -0.25, -0.03]",
        )
    });
    let out = dir.join("out");
    let o = run(&[&"simulate", &"--config", &dir, &"--out", &out]);
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_mentions(&stdout, &["NO CONTACT"]);
    assert_mentions(&stderr, &["warning: no contact"]);
    let s = cli::json(&out.join("summary.json"));
    assert_eq!(s["contact"], false);
    assert!(s["warning"].as_str().unwrap().contains("never touched"));
    // A normal strike records its contact and no warning.
    let ok = dir.join("ok");
    cli::hammer(&[&"simulate", &"--out", &ok]);
    let s = cli::json(&ok.join("summary.json"));
    assert_eq!(s["contact"], true);
    assert!(s.get("warning").is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn experiment_trials_that_never_touch_the_plate_are_warned_and_counted() {
    // The load cell placed up to 30 cm off the planned target: no trial reaches it.
    let dir = cli::scratch("faults-no-contact-exp");
    let (_, text) = hammer_env::config::embedded("experiments/exp2.toml").unwrap();
    let far = text.replace("target_error_m = 0.001", "target_error_m = 0.3");
    assert_ne!(far, text);
    let spec = dir.join("far.toml");
    std::fs::write(&spec, far).unwrap();
    let out = dir.join("out");
    let o = run(&[&"experiment", &spec, &"--trials", &"2", &"--out", &out]);
    assert!(o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_mentions(
        &stderr,
        &["warning: B: 2 of 2 trials never touched the load cell"],
    );
    let s = cli::json(&out.join("summary.json"));
    assert_eq!(s["controllers"]["P1"]["trials_without_contact"], 2);
    // The shipped experiment reaches the plate in every trial.
    let ok = dir.join("ok");
    let o = run(&[&"experiment", &"exp2", &"--trials", &"1", &"--out", &ok]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("never touched"));
    let s = cli::json(&ok.join("summary.json"));
    assert_eq!(s["controllers"]["P1"]["trials_without_contact"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn implausible_physical_parameters_are_named_before_any_strike() {
    for (tag, name, from, to, key) in [
        (
            "mass",
            "hammer.toml",
            "mass = 0.5 ",
            "mass = 1e300 ",
            "head.mass",
        ),
        (
            "stiffness",
            "loadcell.toml",
            "stiffness = 1.0e7",
            "stiffness = 1e30",
            "spring.stiffness",
        ),
    ] {
        let dir = config_with(&format!("faults-range-{tag}"), name, |t| {
            t.replace(from, to)
        });
        let err = cli::hammer_fails(&[&"simulate", &"--config", &dir]);
        let value = to[to.len() - 5..].trim();
        assert_mentions(&err, &[name, key, "plausible range", value]);
        assert!(!err.contains("diverged"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn an_unwritable_out_is_found_before_the_run() {
    let base = cli::scratch("faults-out");
    let file = base.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("sub");
    for args in [
        vec!["simulate", "--out"],
        vec!["experiment", "exp2", "--out"],
        // The default budget: it would run for minutes if the check came after the search.
        vec!["tune", "--target-force", "1000", "--out"],
        vec!["gearbox-demo", "--out"],
    ] {
        let mut all: Vec<&dyn AsRef<OsStr>> = args.iter().map(|a| a as &dyn AsRef<OsStr>).collect();
        all.push(&out);
        let o = run(&all);
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_mentions(&err, &[file.to_str().unwrap()]);
        // Nothing was run: no progress, no table.
        assert!(String::from_utf8_lossy(&o.stdout).is_empty(), "{args:?}");
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn tune_toml_is_validated_up_front_naming_file_and_key() {
    for (tag, from, to, key, what) in [
        (
            "reversed",
            "alpha = [0.0, 12.0]",
            "alpha = [12.0, 0.0]",
            "bounds.alpha",
            "reversed",
        ),
        (
            "tolerance",
            "tolerance = 0.02",
            "tolerance = -1",
            "search.tolerance",
            "found -1",
        ),
        (
            "nan",
            "gamma = [100.0, 1000.0]",
            "gamma = [nan, 1000.0]",
            "bounds.gamma",
            "finite",
        ),
    ] {
        let dir = config_with(&format!("faults-tune-{tag}"), "tune.toml", |t| {
            t.replace(from, to)
        });
        let out = dir.join("out");
        let err = cli::hammer_fails(&[
            &"tune",
            &"--target-force",
            &"1000",
            &"--config",
            &dir,
            &"--out",
            &out,
        ]);
        assert_mentions(&err, &["tune.toml", key, what]);
        assert!(
            !out.join("report.json").exists(),
            "{tag}: a report was written"
        );
        assert!(
            !out.join("cmaes_state.json").exists(),
            "{tag}: a state was written"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn the_budget_bounds_the_search_and_zero_is_refused() {
    let dir = cli::scratch("faults-budget");
    let err = cli::hammer_fails(&[
        &"tune",
        &"--target-force",
        &"1000",
        &"--budget",
        &"0",
        &"--out",
        &dir,
    ]);
    assert_mentions(&err, &["--budget", "at least 1"]);
    for (budget, expect) in [(20u64, 18u64), (9, 9), (5, 0)] {
        let b = budget.to_string();
        let o = run(&[
            &"tune",
            &"--target-force",
            &"1000",
            &"--budget",
            &b,
            &"--refine-iterations",
            &"0",
            &"--out",
            &dir,
        ]);
        let r = cli::json(&dir.join("report.json"));
        let used = r["cmaes"]["evaluations"].as_u64().unwrap();
        assert!(used <= budget, "budget {budget}: {used} CMA-ES strikes");
        assert_eq!(used, expect, "budget {budget}: whole generations of 9");
        if budget < 9 {
            assert!(String::from_utf8_lossy(&o.stderr).contains("below one CMA-ES generation"));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_infeasible_target_writes_no_preset_and_fails() {
    let dir = cli::scratch("faults-infeasible");
    // A preset of an earlier run must not survive as if it were this run's.
    std::fs::write(dir.join("tuned.toml"), "[tuned]\n").unwrap();
    for target in ["1e9", "1e-6"] {
        let o = run(&[
            &"tune",
            &"--target-force",
            &target,
            &"--budget",
            &"9",
            &"--refine-iterations",
            &"0",
            &"--out",
            &dir,
        ]);
        assert!(!o.status.success(), "{target}: exit 0");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_mentions(&err, &["infeasible target", "tuned.toml", "not written"]);
        assert!(!dir.join("tuned.toml").exists(), "{target}");
        assert!(!dir.join("controllers.toml").exists(), "{target}");
        let r = cli::json(&dir.join("report.json"));
        assert_eq!(r["feasible"], false, "{target}");
        assert_eq!(r["best"]["feasible"], false, "{target}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_with_another_target_or_seed_is_refused() {
    let dir = cli::scratch("faults-resume");
    let args = |target: &'static str, seed: &'static str, resume: bool| {
        let mut a: Vec<&'static str> = vec![
            "tune",
            "--target-force",
            target,
            "--seed",
            seed,
            "--budget",
            "9",
            "--refine-iterations",
            "0",
        ];
        if resume {
            a.push("--resume");
        }
        a
    };
    let with_out = |a: Vec<&'static str>| {
        let mut all: Vec<&dyn AsRef<OsStr>> = Vec::new();
        for s in &a {
            all.push(s as &dyn AsRef<OsStr>);
        }
        all.push(&"--out");
        all.push(&dir);
        run(&all)
    };
    with_out(args("1100", "1", false));
    assert!(dir.join("cmaes_state.json").exists());
    let state = cli::json(&dir.join("cmaes_state.json"));
    assert_eq!(state["tune_request"]["seed"], 1);
    for (target, seed, what) in [("1300", "1", "target"), ("1100", "2", "seed")] {
        let o = with_out(args(target, seed, true));
        assert!(!o.status.success(), "{target} {seed}: resumed");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_mentions(
            &err,
            &["cmaes_state.json", "started for another search", what],
        );
    }
    // The same request resumes.
    let o = with_out(args("1100", "1", true));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("another search"), "{err}");
    // A state that records no request (an older version's) is refused, not trusted.
    let mut state = cli::json(&dir.join("cmaes_state.json"));
    state.as_object_mut().unwrap().remove("tune_request");
    std::fs::write(dir.join("cmaes_state.json"), state.to_string()).unwrap();
    let o = with_out(args("1100", "1", true));
    assert!(!o.status.success());
    assert_mentions(
        &String::from_utf8_lossy(&o.stderr),
        &["records no tuning request"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
