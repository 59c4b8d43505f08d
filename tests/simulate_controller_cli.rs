//! `hammer simulate --controller FILE`: the paper's controller with a preset from a file (here a
//! table pulse with its own strike speed, as `hammer tune` writes), end to end; the same strike
//! as the library's experiment trial; a missing preset is a clear error.

#[path = "common/cli.rs"]
mod cli;

use hammer_env::config::ConfigSource;
use hammer_env::controller::parse_presets;
use hammer_env::experiment::{Experiment, Variant};

use cli::{hammer, hammer_fails, json, scratch};

const PRESET: &str = "# a tuned-style preset\n[tuned]\nalpha = 0.0\nbeta = 60.0\ngamma = 0.0\n\
    zeta = 100.0\nspeed = 0.62\n\
    pulse = { kind = \"table\", t0 = 0.845, values = [1.0, 2.0, 3.0, 4.0, 3.0, 2.0, 1.0] }\n";

#[test]
fn simulate_with_a_controller_file_writes_the_summary_of_that_strike() {
    let dir = scratch("sim-ctrl");
    let file = dir.join("tuned.toml");
    std::fs::write(&file, PRESET).unwrap();
    let stdout = hammer(&[
        &"simulate",
        &"--controller",
        &file,
        &"--out",
        &dir.join("run"),
    ]);
    assert!(stdout.contains("preset [tuned]"), "{stdout}");
    let v = json(&dir.join("run/summary.json"));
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
    let err = hammer_fails(&[&"simulate", &"--preset", &"P9", &"--controller", &file]);
    assert!(err.contains("P9") && err.contains("tuned"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
