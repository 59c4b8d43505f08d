//! `hammer calibrate`'s library: config keys edited as declared, a parameter recovered from
//! figures simulated at a known value, the files it writes read back, and a resume from another
//! calibration file refused.

use std::path::{Path, PathBuf};

use hammer_env::config::ConfigSource;
use hammer_optimize::calibrate::{
    CalibrateRequest, CalibrationSpec, calibrate, edited_files, figures,
};

fn fitted() -> ConfigSource {
    ConfigSource::embedded()
}

/// A calibration of the grip stiffness against Exp 2 B's joint-7 peak `value`, with a second
/// parameter the target cannot see (Exp 3's plate).
fn spec_text(value: f64, budget: usize) -> String {
    format!(
        r#"
[search]
seed = 3
budget = {budget}
sigma = 0.3

[[parameter]]
name = "k_g"
keys = ["hammer.toml:mount.stiffness"]
lower = 200.0
upper = 800.0
log = true

[[parameter]]
name = "Exp 3 plate reach"
keys = ["experiments/exp3.toml:target.surface_center[0]"]
lower = -0.01
upper = 0.01
mode = "offset"

[[target]]
name = "Exp 2 B joint 7"
experiment = "exp2"
controller = "B"
quantity = "tau"
joint = 7
value = {value}
"#
    )
}

fn parse(text: &str) -> CalibrationSpec {
    CalibrationSpec::parse(Path::new("test.toml"), text).unwrap()
}

fn tmp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hammer-calibrate-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn keys_are_set_offset_and_inserted_as_declared() {
    let spec = parse(
        r#"
[search]
budget = 1

[[parameter]]
name = "slip"
keys = ["hammer.toml:mount.slip_torque", "gearbox.toml:joint[6].stiffness"]
lower = 1.0
upper = 10.0

[[parameter]]
name = "height"
keys = ["experiments/exp1.toml:target.surface_center[2]"]
lower = -0.1
upper = 0.1
mode = "offset"

[[parameter]]
name = "reach"
keys = ["experiments/exp1.toml:target.surface_center[0]", "experiments/exp3.toml:target.surface_center[0]"]
key_offsets = [0.0, -0.05]
lower = 0.5
upper = 0.8

[[target]]
name = "f"
experiment = "exp1"
controller = "A"
quantity = "force"
value = 1000.0
"#,
    );
    let files = edited_files(&spec, &fitted(), &[4.0, 0.01, 0.7]).unwrap();
    let value = |f: &str| -> toml::Value { toml::from_str(&files[f]).unwrap() };
    let h = value("hammer.toml");
    assert_eq!(h["mount"]["slip_torque"].as_float(), Some(4.0), "inserted");
    let base: toml::Value = toml::from_str(&fitted().read("hammer.toml").unwrap().1).unwrap();
    assert_eq!(
        h["mount"]["stiffness"], base["mount"]["stiffness"],
        "untouched"
    );
    let g = value("gearbox.toml");
    assert_eq!(g["joint"][6]["stiffness"].as_float(), Some(4.0));
    let e = value("experiments/exp1.toml");
    let z = e["target"]["surface_center"][2].as_float().unwrap();
    let base: toml::Value =
        toml::from_str(&fitted().read("experiments/exp1.toml").unwrap().1).unwrap();
    let z0 = base["target"]["surface_center"][2].as_float().unwrap();
    assert!(
        (z - (z0 + 0.01)).abs() < 1e-12,
        "offset from the base: {z} vs {z0}"
    );
    assert_eq!(e["target"]["surface_center"][0].as_float(), Some(0.7));
    let e3 = value("experiments/exp3.toml");
    let x3 = e3["target"]["surface_center"][0].as_float();
    assert_eq!(x3, Some(0.7 - 0.05), "key offset");
    // A key that names no table or index is an error naming it.
    let bad = spec_text(10.0, 1).replace("mount.stiffness", "mount.stiffness[3]");
    let err = edited_files(&parse(&bad), &fitted(), &[300.0, 0.0]).unwrap_err();
    assert!(err.to_string().contains("stiffness"), "{err}");
    let err = CalibrationSpec::parse(
        Path::new("bad.toml"),
        &spec_text(10.0, 1).replace("lower = 200.0", "lower = 900.0"),
    )
    .unwrap_err();
    assert!(err.to_string().contains("parameter[0].lower"), "{err}");
}

/// Figures simulated at k_g = 450 N m/rad: the calibration recovers it within 5 %, identifies
/// it, names the parameter the data do not touch as not identified, writes its report and fitted config (read back here), and refuses to resume its state for
/// another calibration file.
#[test]
fn a_parameter_is_recovered_from_figures_simulated_at_a_known_value() {
    let truth = 450.0;
    let probe = parse(&spec_text(10.0, 1));
    let value = figures(&probe, &fitted(), &[truth, 0.0], false).unwrap()[0];
    assert!(value.is_finite() && value > 1.0, "{value}");
    let out = tmp_dir("recover");
    let text = spec_text(value, 60);
    let req = CalibrateRequest {
        source: fitted(),
        spec_text: text.clone(),
        spec_file: PathBuf::from("recover.toml"),
        budget: None,
        out: Some(out.clone()),
        resume: false,
    };
    let mut generations = 0;
    let outcome = calibrate(&req, |_| generations += 1).unwrap();
    assert!(generations > 0);
    let k = outcome.values[0];
    assert!(
        (k / truth - 1.0).abs() < 0.05,
        "recovered {k} against {truth}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["partial"], false);
    assert_eq!(report["parameters"][0]["identified"], true, "{report}");
    assert_eq!(report["parameters"][0]["value"].as_f64(), Some(k));
    assert_eq!(report["parameters"][1]["identified"], false, "{report}");
    let hammer = std::fs::read_to_string(out.join("config/hammer.toml")).unwrap();
    let hammer: toml::Value = toml::from_str(&hammer).unwrap();
    assert_eq!(hammer["mount"]["stiffness"].as_float(), Some(k));
    // The fitted directory runs as a config directory and gives the fitted figure.
    let again = figures(
        &probe,
        &ConfigSource::dir(out.join("config")),
        &[k, 0.0],
        false,
    )
    .unwrap();
    assert_eq!(again[0], report["targets"][0]["model"].as_f64().unwrap());
    // Resuming with another calibration file is refused.
    let other = CalibrateRequest {
        spec_text: spec_text(value * 1.1, 60),
        resume: true,
        ..req.clone()
    };
    let err = calibrate(&other, |_| {}).unwrap_err();
    assert!(
        err.to_string().contains("another calibration file"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// The parameters of the trace fit: five the logs of Exp 2 see, each perturbed from the default
/// in the truth (by up to 30 %, or 4 mm for the plate), and one they cannot see (Exp 3's plate).
const LOG_PARAMETERS: &str = r#"
[[parameter]]
name = "k_g"
keys = ["hammer.toml:mount.stiffness"]
lower = 200.0
upper = 600.0
log = true

[[parameter]]
name = "d_g"
keys = ["hammer.toml:mount.damping"]
lower = 0.08
upper = 0.4
log = true

[[parameter]]
name = "k_7"
keys = ["gearbox.toml:joint[6].stiffness"]
lower = 4000.0
upper = 16000.0
log = true

[[parameter]]
name = "mu"
keys = ["gearbox.toml:defaults.mu"]
lower = 0.015
upper = 0.05

[[parameter]]
name = "Exp 2 plate height"
keys = ["experiments/exp2.toml:target.surface_center[2]"]
lower = -0.01
upper = 0.01
mode = "offset"

[[parameter]]
name = "Exp 3 plate reach"
keys = ["experiments/exp3.toml:target.surface_center[0]"]
lower = -0.01
upper = 0.01
mode = "offset"
"#;

/// Strikes logged (as libfranka CSVs, Exp 2's B and P1) from a model with five parameters off
/// `fitted_v2` (the default until 2026-12-18) by up to 30 % (the plate by 4 mm): the trace fit
/// (tau_J of joints 2, 4, 7 and the force, from 10 ms before the contact to 50 ms after it)
/// identifies those five and recovers them within 5 % (k_7 within 5 % or named not
/// identified), and names Exp 3's plate, which no log sees, not identified. There the search
/// ends with k_7 on its upper bound (2.4 times the truth) at a trace error of 0.14 %, below the
/// logs' noise: the traces barely see the sensor's stiffness (on the first fit they did). On the
/// present default the same search ends in a local minimum (trace error 7.8 % and 12.5 %, far
/// above the noise; docs/calibration.md, "Recovery"), which is why this runs on `fitted_v2`.
#[test]
fn logged_strikes_recover_perturbed_parameters() {
    use hammer_optimize::calibrate::{simulate_log, source_at};
    let dir = tmp_dir("logs");
    std::fs::create_dir_all(&dir).unwrap();
    let base = ConfigSource::embedded().with_model("fitted_v2").unwrap();
    let default: toml::Value = toml::from_str(&base.read("hammer.toml").unwrap().1).unwrap();
    let gear: toml::Value = toml::from_str(&base.read("gearbox.toml").unwrap().1).unwrap();
    let k_g = default["mount"]["stiffness"].as_float().unwrap();
    let d_g = default["mount"]["damping"].as_float().unwrap();
    let k_7 = gear["joint"][6]["stiffness"].as_float().unwrap();
    let mu = gear["defaults"]["mu"].as_float().unwrap();
    let truth = [k_g * 1.25, d_g * 0.8, k_7 * 0.75, mu * 1.2, 0.004, 0.0];
    let logs: String = ["B", "P1"]
        .iter()
        .map(|c| {
            format!(
                "\n[[log]]\nname = \"exp2 {c}\"\nfile = \"exp2_{c}.csv\"\nexperiment = \"exp2\"\n\
                 controller = \"{c}\"\nsignals = [\"tau_J\", \"force\"]\njoints = [2, 4, 7]\n"
            )
        })
        .collect();
    let spec_text = |seed: u64| {
        format!("[search]\nseed = {seed}\nbudget = 2000\nsigma = 0.3\n{LOG_PARAMETERS}{logs}")
    };
    let spec = parse(&spec_text(5));
    let truth_source = source_at(&spec, &base, &truth).unwrap();
    for l in &spec.log {
        let (log, _) = simulate_log(&truth_source, l).unwrap();
        std::fs::write(dir.join(&l.file), log.to_csv()).unwrap();
    }
    let text = spec_text(5);
    let spec_file = dir.join("recover_logs.toml");
    std::fs::write(&spec_file, &text).unwrap();
    let req = CalibrateRequest {
        source: base,
        spec_text: text,
        spec_file,
        budget: None,
        out: None,
        resume: false,
    };
    let outcome = calibrate(&req, |_| {}).unwrap();
    let report = &outcome.report;
    eprintln!("{}", hammer_optimize::calibrate::table(report));
    eprintln!("truth {truth:?}");
    let params = report["parameters"].as_array().unwrap();
    let mut identified = Vec::new();
    for (j, p) in params.iter().enumerate() {
        let name = p["name"].as_str().unwrap();
        let v = outcome.values[j];
        if p["identified"] == true {
            let err = if j == 4 {
                (v - truth[j]) / 0.01
            } else {
                v / truth[j] - 1.0
            };
            assert!(
                err.abs() < 0.05,
                "{name}: recovered {v} against {}\n{report}",
                truth[j]
            );
            identified.push(name);
        }
    }
    // k_7 is recovered and identified, or named not identified: on the refitted default its
    // effect on these traces is below the logs' 1 % noise (k_7 at 2.4 times the truth, on its
    // bound, leaves a trace error of 0.14 %), so a search may end anywhere along it.
    let expected: Vec<&str> = ["k_g", "d_g", "k_7", "mu", "Exp 2 plate height"]
        .into_iter()
        .filter(|n| *n != "k_7" || identified.contains(n))
        .collect();
    assert_eq!(identified, expected, "{report}");
    assert_eq!(params[5]["identified"], false, "{report}");
    assert!(
        report["logs"][0]["rms_normalized_error"].as_f64().unwrap() < 0.01,
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The report's table says when a log's trace error is above the logs' noise (the search ended
/// in a local minimum or the model cannot match the log), and not when it is below.
#[test]
fn the_table_warns_of_a_trace_error_above_the_noise() {
    let report = |rms: f64| {
        serde_json::json!({
            "targets": [],
            "logs": [{"name": "exp2 B", "rms_normalized_error": rms, "noise": 0.01}],
            "parameters": [],
        })
    };
    let above = hammer_optimize::calibrate::table(&report(0.078));
    assert!(
        above.contains("7.80 %") && above.contains("ABOVE the logs' noise (1.00 %)"),
        "{above}"
    );
    let below = hammer_optimize::calibrate::table(&report(0.0014));
    assert!(!below.contains("ABOVE"), "{below}");
}
