//! Malformed, incomplete or physically invalid configs name the file, the key and the expectation.

use std::path::Path;

use hammer_env::config::ConfigSource;
use hammer_env::sim::SimConfig;

fn with_file(name: &str, edit: impl Fn(&str) -> String) -> String {
    let dir = tempdir(name);
    let (_, text) = hammer_env::config::embedded(name).unwrap();
    std::fs::write(dir.join(name), edit(&text)).unwrap();
    let loaded = SimConfig::load(&ConfigSource::dir(&dir));
    let _ = std::fs::remove_dir_all(&dir);
    match loaded {
        Ok(_) => panic!("{name}: the edited config was accepted"),
        Err(e) => e.to_string(),
    }
}

fn tempdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "hammer-cfg-{}-{tag}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

#[test]
fn wrong_type_names_file_key_and_type() {
    let msg = with_file("hammer.toml", |t| {
        t.replace("mass = 0.5 ", "mass = \"heavy\" ")
    });
    assert_mentions(&msg, &["hammer.toml", "head.mass", "expected f64", "line"]);
}

#[test]
fn missing_key_is_named() {
    let msg = with_file("loadcell.toml", |t| {
        t.lines()
            .filter(|l| !l.starts_with("damping"))
            .collect::<Vec<_>>()
            .join("\n")
    });
    assert_mentions(&msg, &["loadcell.toml", "spring", "damping"]);
}

#[test]
fn unknown_key_is_refused() {
    let msg = with_file("sim.toml", |t| {
        t.replace("[stepping]", "[stepping]\nfine_step = 1e-5")
    });
    assert_mentions(&msg, &["sim.toml", "fine_step"]);
}

#[test]
fn negative_mass_and_bad_stiffness_are_refused() {
    let msg = with_file("hammer.toml", |t| t.replace("mass = 0.5 ", "mass = -0.5 "));
    assert_mentions(&msg, &["hammer.toml", "head.mass", "positive", "-0.5"]);
    let msg = with_file("loadcell.toml", |t| {
        t.replace("stiffness = 1.0e7", "stiffness = 0.0")
    });
    assert_mentions(&msg, &["loadcell.toml", "spring.stiffness", "positive"]);
    let msg = with_file("sim.toml", |t| {
        t.replace("fine_dt = 2.5e-5", "fine_dt = 3.0e-4")
    });
    assert_mentions(&msg, &["sim.toml", "stepping.fine_dt", "divides"]);
}

#[test]
fn non_spd_inertia_is_refused() {
    let msg = with_file("fr3.toml", |t| {
        t.replacen(
            "izz = 0.006350098258530016",
            "izz = -0.006350098258530016",
            1,
        )
    });
    assert_mentions(&msg, &["fr3.toml", "link[1].inertia", "positive-definite"]);
}

#[test]
fn messages_are_stable_on_the_embedded_label() {
    let (label, _) = hammer_env::config::embedded("sim.toml").unwrap();
    assert_eq!(label, Path::new("<embedded>/configs/sim.toml"));
}

// Issue 14: out-of-range physical parameters are named up front (file, key, value, range)
// instead of surfacing as "diverged".

#[test]
fn an_implausible_head_mass_is_named_with_its_range() {
    let msg = with_file("hammer.toml", |t| t.replace("mass = 0.5 ", "mass = 1e300 "));
    assert_mentions(
        &msg,
        &["hammer.toml", "head.mass", "plausible range", "20", "1e300"],
    );
}

#[test]
fn an_implausible_load_cell_stiffness_is_named_with_its_range() {
    let msg = with_file("loadcell.toml", |t| {
        t.replace("stiffness = 1.0e7", "stiffness = 1e30")
    });
    assert_mentions(
        &msg,
        &[
            "loadcell.toml",
            "spring.stiffness",
            "plausible range",
            "1e11",
            "1e30",
        ],
    );
}

#[test]
fn an_implausible_sensor_stiffness_is_named_with_its_range() {
    let msg = with_file("gearbox.toml", |t| {
        t.replace("stiffness = 1.0e4", "stiffness = 1e30")
    });
    assert_mentions(
        &msg,
        &["gearbox.toml", "stiffness", "plausible range", "1e30"],
    );
}

#[test]
fn every_shipped_config_directory_parses() {
    use hammer_env::experiment::Experiment;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    for dir in ["", "stiff", "calibrated"] {
        let source = ConfigSource::checked_dir(root.join(dir))
            .unwrap_or_else(|e| panic!("configs/{dir}: {e}"));
        SimConfig::load(&source).unwrap_or_else(|e| panic!("configs/{dir}: {e}"));
        for exp in ["exp1", "exp2", "exp3"] {
            Experiment::load(&source, exp).unwrap_or_else(|e| panic!("configs/{dir} {exp}: {e}"));
        }
    }
}

#[test]
fn a_config_directory_must_exist_and_hold_known_files() {
    let base = tempdir("checked-dir");
    let expect = |dir: &Path, parts: &[&str]| match ConfigSource::checked_dir(dir) {
        Ok(_) => panic!("{} was accepted", dir.display()),
        Err(e) => assert_mentions(&e.to_string(), parts),
    };
    expect(&base.join("missing"), &["missing", "no such directory"]);
    std::fs::write(base.join("file"), "").unwrap();
    expect(&base.join("file"), &["file", "not a directory"]);
    std::fs::create_dir_all(base.join("empty")).unwrap();
    expect(&base.join("empty"), &["empty", "holds no config file"]);
    let typo = base.join("typo");
    std::fs::create_dir_all(&typo).unwrap();
    std::fs::write(typo.join("hammr.toml"), "").unwrap();
    expect(
        &typo,
        &["hammr.toml", "not a config file name", "hammer.toml"],
    );
    // A known file (and hammer tune's tuned.toml, JSON beside it, custom experiments) is fine.
    let ok = base.join("ok");
    std::fs::create_dir_all(ok.join("experiments")).unwrap();
    std::fs::write(ok.join("tuned.toml"), "").unwrap();
    std::fs::write(ok.join("report.json"), "{}").unwrap();
    std::fs::write(ok.join("experiments/mine.toml"), "").unwrap();
    ConfigSource::checked_dir(&ok).unwrap();
    let _ = std::fs::remove_dir_all(&base);
}
