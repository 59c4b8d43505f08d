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
    assert!(
        stdout.contains("peak_tau_Nm: peak |tau_J - g| within 50 ms of the first contact"),
        "{stdout}"
    );
    let v = json(&dir.join("summary.json"));
    assert_eq!(v["experiment"], "exp2");
    assert_eq!(v["trials"], 2);
    // The file names the rule of each windowed figure.
    let rule = v["windows"]["peak_tau_Nm"].as_str().unwrap();
    assert!(
        rule.contains("first contact") && rule.contains("50 ms"),
        "{rule}"
    );
    assert!(
        v["windows"]["impulse_Ns"]
            .as_str()
            .unwrap()
            .contains("5 ms")
    );
    for c in ["B", "P1"] {
        let s = &v["controllers"][c];
        assert_eq!(s["peak_tau_Nm"]["mean"].as_array().unwrap().len(), 7);
        assert_eq!(s["peak_tau_Nm"]["std"].as_array().unwrap().len(), 7);
        let whole = s["peak_tau_strike_Nm"]["mean"].as_array().unwrap();
        let reaction = s["peak_tau_Nm"]["mean"].as_array().unwrap();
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

/// `--ablate`: every variant's row in `ablation.json`, the locked joint-7 gear leaving nothing of
/// the pulse, and the reference struck at the compared preset's force within 0.5 %, beside the
/// compared preset's nominal trials.
#[test]
fn ablate_writes_every_variant_and_a_force_matched_reference() {
    let dir = scratch("exp-ablate");
    let stdout = hammer(&[
        &"experiment",
        &"exp2",
        &"--ablate",
        &"--trials",
        &"2",
        &"--out",
        &dir,
    ]);
    assert!(stdout.contains("ablations"), "{stdout}");
    let v = json(&dir.join("ablation.json"));
    let rows = v["ablations"].as_array().unwrap();
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r["variant"].as_str().unwrap())
        .collect();
    for n in [
        "nominal",
        "frictionless gear",
        "joint-7 gear locked",
        "rate limiter off",
        "pulse cut at contact",
    ] {
        assert!(names.contains(&n), "{names:?}");
    }
    let row = |prefix: &str| {
        rows.iter()
            .find(|r| r["variant"].as_str().unwrap().starts_with(prefix))
            .unwrap_or_else(|| panic!("no {prefix} row in {names:?}"))
    };
    let f = |r: &serde_json::Value, k: &str, i: usize| r[k][i].as_f64().unwrap();
    let locked = row("joint-7 gear locked");
    assert_eq!(f(locked, "peak_tau7_Nm", 0), f(locked, "peak_tau7_Nm", 1));
    let (nominal, matched) = (row("nominal"), row("B at P1's force ("));
    assert!(matched["change_force_pct"].as_f64().unwrap().abs() <= 0.5);
    assert_eq!(
        f(matched, "peak_tau7_Nm", 1),
        f(nominal, "peak_tau7_Nm", 1),
        "the compared preset's trials are the nominal ones"
    );
    // P1 strikes no harder than B, so B is struck no faster to meet its force (not at all when
    // the forces already agree within the tolerance).
    assert!(
        f(matched, "peak_force_N", 0) <= f(nominal, "peak_force_N", 0),
        "B is struck slower to meet P1's lower force"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
