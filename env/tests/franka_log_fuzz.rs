//! Fuzz of `hammer calibrate`'s libfranka log reader (issue 14), a deterministic enumeration over a
//! valid log: every column removed and renamed; a NaN, inf, -inf, empty, non-numeric or huge field
//! at every column of the first, a middle and the last row; a wrong rate (0.5, 1.2, 2 and 4 ms
//! steps), a repeated and an unsorted time at every row; ragged rows (a field dropped or added) at
//! every row; an empty file, a blank one, a header alone, one row, a header of one column.
//!
//! The property: every bad log is refused with an error naming the file, the line (for a row's
//! fault: the line number in the file) and the column (for a column's or a field's fault), never a
//! panic; the valid log and its line-boundary prefixes of at least two rows parse to the same
//! values as the original's rows.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use hammer_env::franka_log::{FrankaLog, Signal};
use hammer_env::model::DOF;

const ROWS: usize = 40;
const FILE: &str = "logs/strike_B_1.csv";

fn valid() -> FrankaLog {
    let wave = |k: usize, j: usize, s: f64| s * ((k as f64) * 0.05 + j as f64).sin();
    FrankaLog {
        file: FILE.into(),
        time: (0..ROWS).map(|k| 0.3 + k as f64 * 1e-3).collect(),
        joints: std::array::from_fn(|s| {
            (0..ROWS)
                .map(|k| std::array::from_fn(|j| wave(k, j, 1.0 + s as f64)))
                .collect()
        }),
        force: Some((0..ROWS).map(|k| 100.0 * k as f64).collect()),
    }
}

fn columns() -> Vec<String> {
    let mut c = vec!["time".to_string()];
    for s in Signal::JOINT_SIGNALS {
        for j in 1..=DOF {
            c.push(format!("{}{j}", s.name()));
        }
    }
    c.push("force".into());
    c
}

/// Parses `text`, never letting a panic through (a panic fails the case).
fn parse(text: &str) -> Result<Result<FrankaLog, String>, String> {
    catch_unwind(AssertUnwindSafe(|| {
        FrankaLog::parse(Path::new(FILE), text).map_err(|e| e.to_string())
    }))
    .map_err(|_| "panicked".to_string())
}

struct Tally {
    cases: usize,
    failures: Vec<String>,
}

impl Tally {
    /// `text` must be refused naming the file and each of `parts`.
    fn refused(&mut self, case: &str, text: &str, parts: &[String]) {
        self.cases += 1;
        match parse(text) {
            Err(p) => self.failures.push(format!("{case}: {p}")),
            Ok(Ok(_)) => self.failures.push(format!("{case}: accepted")),
            Ok(Err(msg)) => {
                for p in parts.iter().map(String::as_str).chain([FILE, "expected"]) {
                    if !msg.contains(p) {
                        self.failures
                            .push(format!("{case}: {msg:?} does not name {p:?}"));
                    }
                }
            }
        }
    }
}

/// The log's lines: header first, row k at line k + 2.
fn lines(log: &FrankaLog) -> Vec<String> {
    log.to_csv().lines().map(String::from).collect()
}

fn join(lines: &[String]) -> String {
    let mut s = lines.join("\n");
    s.push('\n');
    s
}

#[test]
fn every_bad_log_is_refused_naming_file_line_and_column() {
    let log = valid();
    let base = lines(&log);
    let cols = columns();
    assert_eq!(base[0].split(',').count(), cols.len());
    let mut t = Tally {
        cases: 0,
        failures: Vec::new(),
    };
    // The valid log and its prefixes (at line boundaries) of at least two rows.
    for n in 2..=ROWS {
        t.cases += 1;
        match parse(&join(&base[..=n])) {
            Ok(Ok(p)) => {
                assert_eq!(p.time, log.time[..n], "prefix {n}");
                for (a, b) in p.joints.iter().zip(&log.joints) {
                    assert_eq!(a[..], b[..n]);
                }
            }
            other => t.failures.push(format!("prefix of {n} rows: {other:?}")),
        }
    }
    // Each column removed, or renamed (a typo).
    for (c, name) in cols.iter().enumerate() {
        if name == "force" {
            continue; // optional
        }
        let drop = |l: &String| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(c);
            f.join(",")
        };
        let text = join(&base.iter().map(drop).collect::<Vec<_>>());
        t.refused(
            &format!("column {name} removed"),
            &text,
            &[format!("column {name}")],
        );
        let mut renamed = base.clone();
        let mut h: Vec<String> = renamed[0].split(',').map(String::from).collect();
        h[c] = format!("{name}_");
        renamed[0] = h.join(",");
        t.refused(
            &format!("column {name} renamed"),
            &join(&renamed),
            &[format!("column {name}")],
        );
    }
    // A bad field at every column of three rows.
    for k in [0, ROWS / 2, ROWS - 1] {
        for (c, name) in cols.iter().enumerate() {
            for bad in [
                "nan", "NaN", "inf", "-inf", "", "abc", "1e400", "0x10", "1,5",
            ] {
                let mut ls = base.clone();
                let mut f: Vec<String> = ls[k + 1].split(',').map(String::from).collect();
                f[c] = bad.into();
                ls[k + 1] = f.join(",");
                let line = format!("line {}", k + 2);
                // "1,5" adds a field: a ragged row, named by its line.
                let parts = if bad == "1,5" {
                    vec![line]
                } else {
                    vec![format!("{line}, column {name}")]
                };
                t.refused(&format!("row {k} {name} = {bad:?}"), &join(&ls), &parts);
            }
        }
    }
    // Time faults at every row after the first: wrong rates, repeated, unsorted.
    for k in 1..ROWS {
        let line = format!("line {}, column time", k + 2);
        for (what, dt) in [
            ("0.5 ms step", 0.5e-3),
            ("1.2 ms step", 1.2e-3),
            ("2 ms step", 2e-3),
            ("4 ms step", 4e-3),
            ("repeated", 0.0),
            ("unsorted", -1e-3),
        ] {
            let mut l = log.clone();
            let shift = l.time[k - 1] + dt - l.time[k];
            for x in &mut l.time[k..] {
                *x += shift;
            }
            t.refused(
                &format!("row {k} {what}"),
                &l.to_csv(),
                std::slice::from_ref(&line),
            );
        }
        // Two rows swapped.
        let mut ls = base.clone();
        ls.swap(k, k + 1);
        let at = if k == 1 { 3 } else { k + 1 };
        t.refused(
            &format!("rows {} and {} swapped", k - 1, k),
            &join(&ls),
            &[format!("line {at}, column time")],
        );
    }
    // Ragged rows: a field dropped or added, at every row.
    for k in 0..ROWS {
        let line = format!("line {}", k + 2);
        let mut ls = base.clone();
        let cut = ls[k + 1].rfind(',').unwrap();
        ls[k + 1].truncate(cut);
        t.refused(
            &format!("row {k} short"),
            &join(&ls),
            std::slice::from_ref(&line),
        );
        let mut ls = base.clone();
        ls[k + 1].push_str(",0");
        t.refused(&format!("row {k} long"), &join(&ls), &[line]);
    }
    // Whole-file faults.
    for (what, text, part) in [
        ("empty", String::new(), "<header>"),
        ("blank", "\n \n\n".to_string(), "<header>"),
        ("header only", join(&base[..1]), "<rows>"),
        ("one row", join(&base[..2]), "<rows>"),
        ("one column", "time\n0.0\n0.001\n".to_string(), "column q1"),
        (
            "not a CSV",
            "\u{0}\u{1}binary\u{7f}".to_string(),
            "column time",
        ),
    ] {
        t.refused(what, &text, &[part.to_string()]);
    }
    println!(
        "franka log fuzz: {} logs, {} failures",
        t.cases,
        t.failures.len()
    );
    assert!(t.cases > 1400, "{} cases", t.cases);
    assert!(
        t.failures.is_empty(),
        "{} failures:\n{}",
        t.failures.len(),
        t.failures.join("\n")
    );
}
