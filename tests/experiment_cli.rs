//! `hammer experiment`: runs with no arguments beyond the name and writes the documented files.

#[path = "common/cli.rs"]
mod cli;

use cli::{hammer, hammer_fails, json, scratch};

#[test]
fn experiment_writes_summary_traces_and_figure() {
    let dir = scratch("exp-cli");
    let stdout = hammer(&[
        &"experiment",
        &"exp2",
        &"--trials",
        &"2",
        &"--seed",
        &"9",
        &"--out",
        &dir,
    ]);
    assert!(stdout.contains("P1/B"), "{stdout}");
    assert!(stdout.contains("reaction: peak"), "{stdout}");
    let v = json(&dir.join("summary.json"));
    assert_eq!(v["experiment"], "exp2");
    assert_eq!(v["trials"], 2);
    for c in ["B", "P1"] {
        let s = &v["controllers"][c];
        assert_eq!(s["peak_tau_Nm"]["mean"].as_array().unwrap().len(), 7);
        assert_eq!(s["peak_tau_Nm"]["std"].as_array().unwrap().len(), 7);
        let whole = s["peak_tau_Nm"]["mean"].as_array().unwrap();
        let reaction = s["peak_tau_reaction_Nm"]["mean"].as_array().unwrap();
        for (r, w) in reaction.iter().zip(whole) {
            let (r, w) = (r.as_f64().unwrap(), w.as_f64().unwrap());
            assert!(r > 0.0 && r <= w, "reaction peak {r} vs whole {w}");
        }
        assert!(s["peak_force_N"]["mean"].as_f64().unwrap() > 100.0);
        assert!(s["peak_force_N"]["std"].is_f64());
        assert!(s["impulse_Ns"]["mean"].as_f64().unwrap() > 0.0);
        assert!(s["impulse_Ns"]["std"].is_f64());
        for k in 1..=2 {
            assert!(dir.join(format!("trace_{c}_{k}.csv")).exists());
        }
    }
    let svg = std::fs::read_to_string(dir.join("figure.svg")).unwrap();
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
    // An unknown experiment is a clear error.
    assert!(hammer_fails(&[&"experiment", &"exp9"]).contains("exp9"));
    let _ = std::fs::remove_dir_all(&dir);
}
