//! `hammer simulate --controller FILE`: the paper's controller with a preset from a file (here a
//! table pulse with its own strike speed, as `hammer tune` writes), end to end; the same strike
//! as the library's experiment trial; a missing preset is a clear error.

use std::process::Command;

use hammer_env::config::ConfigSource;
use hammer_env::controller::parse_presets;
use hammer_env::experiment::{Experiment, Variant};

const PRESET: &str = "# a tuned-style preset\n[tuned]\nalpha = 0.0\nbeta = 60.0\ngamma = 0.0\n\
    zeta = 100.0\nspeed = 0.62\n\
    pulse = { kind = \"table\", t0 = 0.845, values = [1.0, 2.0, 3.0, 4.0, 3.0, 2.0, 1.0] }\n";

#[test]
fn simulate_with_a_controller_file_writes_the_summary_of_that_strike() {
    let dir = std::env::temp_dir().join(format!("hammer-sim-ctrl-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tuned.toml");
    std::fs::write(&file, PRESET).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hammer"))
        .args(["simulate", "--controller"])
        .arg(&file)
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .expect("run hammer");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("preset [tuned]"), "{stdout}");
    let text = std::fs::read_to_string(dir.join("run/summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["preset"], "tuned");
    assert_eq!(v["experiment"], "exp2");
    assert_eq!(v["peak_tau_Nm"].as_array().unwrap().len(), 7);
    assert!(v["wall_s"].is_f64());
    assert!(dir.join("run/trace.csv").exists());
    // The same strike through the library: bit-identical figures.
    let p = parse_presets(&file, PRESET)
        .unwrap()
        .remove("tuned")
        .unwrap();
    let mut e = Experiment::load(&ConfigSource::embedded(), "exp2").unwrap();
    e.spec.variation.q_noise_rad = 0.0;
    e.spec.variation.qd_noise_rad_s = 0.0;
    e.spec.variation.target_error_m = 0.0;
    let r = e
        .for_preset(&p)
        .unwrap()
        .run_trial(&p, 0, 0, &Variant::nominal(), false)
        .unwrap();
    assert_eq!(v["peak_force_N"].as_f64().unwrap(), r.metrics.peak_force_n);
    for (j, t) in r.metrics.peak_tau_nm.iter().enumerate() {
        assert_eq!(v["peak_tau_Nm"][j].as_f64().unwrap(), *t);
    }
    assert_eq!(v["impulse_Ns"].as_f64().unwrap(), r.impulse_ns);
    // A file with several presets needs --preset unless it has [tuned]; a missing one is named.
    let bad = Command::new(env!("CARGO_BIN_EXE_hammer"))
        .args(["simulate", "--preset", "P9", "--controller"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("P9") && err.contains("tuned"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
