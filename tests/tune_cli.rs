//! `hammer tune` end to end with a small budget: the report's documented keys, a `tuned.toml`
//! that `hammer simulate --controller` accepts and reproduces, and `--resume` of a finished run
//! giving the same result.

#[path = "common/cli.rs"]
mod cli;

use std::ffi::OsStr;
use std::path::Path;

/// `hammer ARGS --out DIR`'s stdout (it must succeed).
fn hammer(args: &[&str], dir: &Path) -> String {
    let mut all: Vec<&dyn AsRef<OsStr>> = args.iter().map(|a| a as &dyn AsRef<OsStr>).collect();
    all.extend([&"--out" as &dyn AsRef<OsStr>, &dir]);
    cli::hammer(&all)
}

fn report(dir: &Path) -> serde_json::Value {
    cli::json(&dir.join("report.json"))
}

#[test]
fn tune_writes_report_and_preset_and_resumes() {
    let dir = cli::scratch("tune-cli");
    // P1's own force in the tuned setting, from a one-generation run's baseline.
    hammer(
        &[
            "tune",
            "--target-force",
            "1000",
            "--budget",
            "1",
            "--refine-iterations",
            "0",
        ],
        &dir,
    );
    let p1_force = report(&dir)["baseline"]["peak_force_N"].as_f64().unwrap();
    let target = format!("{p1_force}");
    let args = [
        "tune",
        "--target-force",
        &target,
        "--budget",
        "12",
        "--seed",
        "4",
        "--refine-iterations",
        "1",
    ];
    let stdout = hammer(&args, &dir);
    assert!(stdout.contains("QP (table)"), "{stdout}");
    let r = report(&dir);
    assert_eq!(r["target_force_N"].as_f64().unwrap(), p1_force);
    for key in ["best", "baseline"] {
        for k in ["params", "peak_force_N", "peak_tau_Nm", "objective"] {
            assert!(!r[key][k].is_null(), "{key}.{k}");
        }
    }
    assert!(r["evaluations"].as_u64().unwrap() >= 12);
    assert!(r["wall_s"].as_f64().unwrap() > 0.0);
    assert!(!r["history"].as_array().unwrap().is_empty());
    assert_eq!(r["refine"]["iterations"], 1);
    assert!(r.get("partial").is_none());
    let best_force = r["best"]["peak_force_N"].as_f64().unwrap();
    assert!((best_force / p1_force - 1.0).abs() <= 0.02);
    // The preset reproduces the best strike through `hammer simulate --controller`.
    let sim = dir.join("sim");
    hammer(
        &[
            "simulate",
            "--controller",
            dir.join("tuned.toml").to_str().unwrap(),
        ],
        &sim,
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sim.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["peak_force_N"].as_f64().unwrap(), best_force);
    assert_eq!(s["peak_tau_Nm"], r["best"]["peak_tau_Nm"]);
    // The full presets file carries [tuned] after the paper's.
    let presets = std::fs::read_to_string(dir.join("controllers.toml")).unwrap();
    assert!(presets.contains("[P1]") && presets.contains("[tuned]"));
    // Resuming the finished search gives the same best.
    let mut resumed = args.to_vec();
    resumed.push("--resume");
    hammer(&resumed, &dir);
    assert_eq!(report(&dir)["best"], r["best"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `docs/research/design.md`'s form `hammer tune ... --out FILE.json`: the final report at that path, the other
/// files beside it in `FILE/`.
#[test]
fn an_out_path_ending_in_json_is_the_report() {
    let base = cli::scratch("tune-json");
    let file = base.join("t900.json");
    let file_str = file.to_str().unwrap();
    hammer(
        &[
            "tune",
            "--target-force",
            "900",
            "--budget",
            "6",
            "--refine-iterations",
            "0",
        ],
        Path::new(file_str),
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    for key in [
        "target_force_N",
        "best",
        "baseline",
        "evaluations",
        "wall_s",
    ] {
        assert!(r.get(key).is_some(), "{key} missing");
    }
    assert_eq!(r["target_force_N"].as_f64().unwrap(), 900.0);
    assert!(base.join("t900/tuned.toml").exists());
    assert_eq!(report(&base.join("t900")), r, "the same final report");
    let _ = std::fs::remove_dir_all(&base);
}
