//! Regression test for issue 14's race: two runs writing one output directory at once. The
//! directory is locked while a run writes it (the second run is refused with a clear message)
//! and every file is written through a unique temporary name, so the result is never torn or a
//! mix of both runs.

#[path = "common/cli.rs"]
mod cli;

use std::path::Path;
use std::process::{Command, Stdio};

/// The largest `force_peak_N` of `trace.csv` (N).
fn trace_peak(path: &Path) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "force_peak_N").unwrap();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "a torn trace row: {l:?}");
            cells[col].parse::<f64>().unwrap()
        })
        .fold(0.0, f64::max)
}

#[test]
fn two_runs_into_one_directory_never_mix_or_tear() {
    let dir = cli::scratch("concurrent-out");
    // Two strikes that differ (the fine step), so that a mix of their files would show.
    let fine_dt = ["1e-5", "2e-5"];
    let mut refused = 0;
    for round in 0..4 {
        let children: Vec<_> = fine_dt
            .iter()
            .map(|dt| {
                Command::new(env!("CARGO_BIN_EXE_hammer"))
                    .args(["simulate", "--fine-dt", dt, "--out"])
                    .arg(&dir)
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let outputs: Vec<_> = children
            .into_iter()
            .map(|c| c.wait_with_output().unwrap())
            .collect();
        let mut ok = 0;
        for o in &outputs {
            if o.status.success() {
                ok += 1;
            } else {
                let err = String::from_utf8_lossy(&o.stderr);
                assert!(
                    err.contains("another hammer run is writing this output directory"),
                    "round {round}: {err}"
                );
                refused += 1;
            }
        }
        assert!(ok >= 1, "round {round}: neither run succeeded");
        // The directory holds one run's files, whole: the summary's peak is its trace's.
        let summary = cli::json(&dir.join("summary.json"));
        let peak = summary["peak_force_N"].as_f64().unwrap();
        let from_trace = trace_peak(&dir.join("trace.csv"));
        assert!(
            (from_trace / peak - 1.0).abs() < 1e-5,
            "round {round}: summary {peak} N against trace {from_trace} N (mixed runs)"
        );
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp") || n.contains("probe"))
            .collect();
        assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    }
    // Whether the runs overlapped depends on the scheduler; refusals are counted, not required.
    eprintln!("{refused} of 8 runs refused while the other wrote");
    let _ = std::fs::remove_dir_all(&dir);
    a_held_lock_refuses_a_second_run_with_a_clear_message();
}

/// Part of the test above, run after it in the same thread: a lock held in this process would
/// be inherited, between fork and exec, by the children another test thread spawns.
fn a_held_lock_refuses_a_second_run_with_a_clear_message() {
    let dir = cli::scratch("locked-out");
    let held = hammer_env::trace::DirLock::acquire(&dir).unwrap();
    let err = cli::hammer_fails(&[&"simulate", &"--out", &dir]);
    assert!(
        err.contains(dir.to_str().unwrap())
            && err.contains("another hammer run is writing this output directory"),
        "{err}"
    );
    drop(held);
    cli::hammer(&[&"simulate", &"--out", &dir]);
    let _ = std::fs::remove_dir_all(&dir);
}
