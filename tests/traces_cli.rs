//! Every CSV the CLI writes parses by column name: one layout for every `trace*.csv` (the PD
//! strike of `hammer simulate`, its `--controller` strike and each experiment trial), header and
//! rows from one column table, the values at round-trip precision (the summary's peak force is
//! the trace's largest `force_peak_N` exactly), and the libfranka logs read back.

#[path = "common/cli.rs"]
mod cli;

use hammer_env::franka_log::FrankaLog;
use hammer_env::trace::trace_header;

use cli::{csv, hammer, json, scratch};

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no {name}"));
    rows.iter().map(|r| r[k]).collect()
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn every_trace_has_one_layout_and_reads_back() {
    let dir = scratch("traces");
    let preset = dir.join("p.toml");
    std::fs::write(
        &preset,
        "[mine]\nalpha = 10.0\nbeta = 60.0\ngamma = 1000.0\nzeta = 100.0\n",
    )
    .unwrap();
    hammer(&[&"simulate", &"--out", &dir.join("pd")]);
    hammer(&[
        &"simulate",
        &"--controller",
        &preset,
        &"--out",
        &dir.join("ctrl"),
    ]);
    hammer(&[
        &"experiment",
        &"exp2",
        &"--trials",
        &"1",
        &"--franka-logs",
        &"--out",
        &dir.join("exp"),
    ]);
    let expected = trace_header();
    for (sub, file) in [
        ("pd", "trace.csv"),
        ("ctrl", "trace.csv"),
        ("exp", "trace_B_1.csv"),
        ("exp", "trace_P1_1.csv"),
    ] {
        let path = dir.join(sub).join(file);
        let (header, rows) = csv(&path);
        assert_eq!(header, expected, "{}", path.display());
        let force = column(&header, &rows, "force_peak_N");
        let ext7 = column(&header, &rows, "tau_ext_hat7");
        assert!(
            ext7.iter().any(|v| v.abs() > 0.5),
            "{}: tau_ext_hat7 empty",
            path.display()
        );
        let summary = json(&dir.join(sub).join("summary.json"));
        let peak = if sub == "exp" {
            None
        } else {
            summary["peak_force_N"].as_f64()
        };
        if let Some(p) = peak {
            assert_eq!(
                max(&force),
                p,
                "{}: the trace's force is the summary's",
                path.display()
            );
        } else {
            assert!(max(&force) > 500.0);
        }
        let mode = column(&header, &rows, "mode");
        if sub == "pd" {
            assert!(mode.iter().all(|&m| m == -1.0));
        } else {
            assert!(mode.contains(&3.0), "M3 reached");
        }
    }
    for c in ["B", "P1"] {
        let log = FrankaLog::read(&dir.join("exp").join(format!("franka_{c}_1.csv"))).unwrap();
        let (header, rows) = csv(&dir.join("exp").join(format!("trace_{c}_1.csv")));
        assert_eq!(log.time, column(&header, &rows, "t_s"));
        assert_eq!(
            log.force.as_ref().unwrap(),
            &column(&header, &rows, "force_N")
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
