//! Issue 14: `configs/tune.toml` is validated before any strike: reversed bounds, a negative
//! tolerance and NaN bounds (which once ran and wrote `null`s into report.json and
//! cmaes_state.json) are refused, naming the file and the key.

use std::path::Path;

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_optimize::objective::Target;
use hammer_optimize::session::{self, TuneRequest};
use hammer_optimize::settings::TuneConfig;

fn edited(from: &str, to: &str) -> hammer_env::Result<TuneConfig> {
    let (_, text) = hammer_env::config::embedded("tune.toml").unwrap();
    let edited = text.replace(from, to);
    assert_ne!(edited, text, "{from:?} not in tune.toml");
    let source = ConfigSource::embedded().with_text("tune.toml", edited);
    TuneConfig::load(&source)
}

fn refused(from: &str, to: &str, parts: &[&str]) {
    let msg = match edited(from, to) {
        Ok(_) => panic!("{to:?} was accepted"),
        Err(e) => e.to_string(),
    };
    for p in parts.iter().chain(&["tune.toml"]) {
        assert!(msg.contains(p), "{msg:?} lacks {p:?}");
    }
}

#[test]
fn the_shipped_tune_toml_is_valid() {
    TuneConfig::load(&ConfigSource::embedded()).unwrap();
}

#[test]
fn reversed_nan_and_infinite_bounds_are_refused() {
    refused(
        "alpha = [0.0, 12.0]",
        "alpha = [12.0, 0.0]",
        &["bounds.alpha", "reversed"],
    );
    refused(
        "gamma = [100.0, 1000.0]",
        "gamma = [nan, 1000.0]",
        &["bounds.gamma", "finite"],
    );
    refused(
        "beta = [0.0, 80.0]",
        "beta = [0.0, inf]",
        &["bounds.beta", "finite"],
    );
    refused(
        "speed_ratio = [0.8, 1.2]",
        "speed_ratio = [0.0, 1.2]",
        &["bounds.speed_ratio", "> 0"],
    );
    refused(
        "zeta = [20.0, 300.0]",
        "zeta = [-1.0, 300.0]",
        &["bounds.zeta", ">= 0"],
    );
    // Equal bounds fix a variable: accepted.
    edited("alpha = [0.0, 12.0]", "alpha = [10.0, 10.0]").unwrap();
}

#[test]
fn search_and_refine_settings_are_checked() {
    refused(
        "tolerance = 0.02",
        "tolerance = -1",
        &["search.tolerance", "-1"],
    );
    refused(
        "tolerance = 0.02",
        "tolerance = nan",
        &["search.tolerance", "NaN"],
    );
    refused("budget = 1200", "budget = 0", &["search.budget"]);
    refused("restarts = 2", "restarts = 1000", &["search.restarts"]);
    refused("fd_step = 0.1", "fd_step = -0.1", &["refine.fd_step"]);
    refused("band = 0.9", "band = 2.0", &["refine.band"]);
    refused(
        "trust_radius = 1.0",
        "trust_radius = 10.0",
        &["refine.trust_radius"],
    );
}

#[test]
fn the_library_run_refuses_a_bad_config_before_writing_anything() {
    let (_, text) = hammer_env::config::embedded("tune.toml").unwrap();
    let mut config: TuneConfig = hammer_env::config::parse(Path::new("tune.toml"), &text).unwrap();
    config.bounds.gamma = [f64::NAN, 1000.0];
    let out = std::env::temp_dir().join(format!("hammer-tune-config-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let req = TuneRequest {
        source: ConfigSource::embedded(),
        config,
        target: Target::ForceN(1000.0),
        weights: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        out: Some(out.clone()),
        resume: false,
        population: None,
    };
    let err = session::run(&req, |_| {}).unwrap_err().to_string();
    assert!(err.contains("bounds.gamma"), "{err}");
    assert!(!out.join("report.json").exists());
    assert!(!out.join("cmaes_state.json").exists());
}
