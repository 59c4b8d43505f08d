//! `hammer compare FILE...`: a preset file (a table pulse, as a learned or tuned pulse would be
//! exported) against a chosen built-in baseline, end to end: table, summary.json, figure; an
//! unknown baseline is a clear error.

use std::process::Command;

const LEARNED: &str = "[learned]\nalpha = 0.0\nbeta = 60.0\ngamma = 0.0\nzeta = 100.0\n\
    pulse = { kind = \"table\", t0 = 0.845, values = [1.0, 2.0, 3.0, 4.0, 5.0, 4.0, 3.0, 2.0, 1.0] }\n";

#[test]
fn compare_runs_a_preset_file_against_the_chosen_baseline() {
    let dir = std::env::temp_dir().join(format!("hammer-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("learned.toml");
    std::fs::write(&file, LEARNED).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hammer"))
        .arg("compare")
        .arg(&file)
        .args(["--presets", "P1", "--trials", "2", "--out"])
        .arg(dir.join("run"))
        .output()
        .expect("run hammer");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("learned/P1"),
        "relative change against the baseline: {stdout}"
    );
    let text = std::fs::read_to_string(dir.join("run/summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["trials"], 2);
    let ctrl = v["controllers"].as_object().unwrap();
    assert_eq!(ctrl.len(), 2, "P1 and learned only: {ctrl:?}");
    assert!(ctrl.contains_key("P1") && ctrl.contains_key("learned"));
    assert_eq!(
        ctrl["learned"]["peak_tau_Nm"]["mean"]
            .as_array()
            .unwrap()
            .len(),
        7
    );
    assert!(dir.join("run/figure.svg").exists());
    let bad = Command::new(env!("CARGO_BIN_EXE_hammer"))
        .args(["compare", "--presets", "Q7", "--trials", "1"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("Q7") && err.contains("P1"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
