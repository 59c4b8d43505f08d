//! `hammer compare FILE...`: a preset file (a table pulse, as a learned or tuned pulse would be
//! exported) against a chosen built-in baseline, end to end: table, summary.json, figure; an
//! unknown baseline is a clear error.

#[path = "common/cli.rs"]
mod cli;

use cli::{hammer, hammer_fails, json, scratch};

const LEARNED: &str = "[learned]\nalpha = 0.0\nbeta = 60.0\ngamma = 0.0\nzeta = 100.0\n\
    pulse = { kind = \"table\", t0 = 0.845, values = [1.0, 2.0, 3.0, 4.0, 5.0, 4.0, 3.0, 2.0, 1.0] }\n";

#[test]
fn compare_runs_a_preset_file_against_the_chosen_baseline() {
    let dir = scratch("compare");
    let file = dir.join("learned.toml");
    std::fs::write(&file, LEARNED).unwrap();
    let stdout = hammer(&[
        &"compare",
        &file,
        &"--presets",
        &"P1",
        &"--trials",
        &"2",
        &"--out",
        &dir.join("run"),
    ]);
    assert!(
        stdout.contains("learned/P1"),
        "relative change against the baseline: {stdout}"
    );
    let v = json(&dir.join("run/summary.json"));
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
    let err = hammer_fails(&[&"compare", &"--presets", &"Q7", &"--trials", &"1", &file]);
    assert!(err.contains("Q7") && err.contains("P1"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
