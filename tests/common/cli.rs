//! The CLI tests' shared pieces: a fresh scratch directory and the `hammer` binary run with
//! arguments, succeeding (its stdout) or failing (its stderr).

#![allow(dead_code)] // each test crate uses its own subset

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

/// An empty directory `hammer-NAME-PID` in the system temp folder.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hammer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&dyn AsRef<OsStr>]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hammer"))
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .expect("run hammer")
}

/// Runs `hammer ARGS`, asserts it succeeds and returns its stdout.
pub fn hammer(args: &[&dyn AsRef<OsStr>]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs `hammer ARGS`, asserts it fails and returns its stderr.
pub fn hammer_fails(args: &[&dyn AsRef<OsStr>]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "expected a failure");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The JSON file at `path`.
pub fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Reads a CSV the CLI wrote and checks it: a header of unique names, every row as many fields,
/// every field a finite number. Returns the header and the rows.
pub fn csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut unique = header.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(
        unique.len(),
        header.len(),
        "{}: repeated names",
        path.display()
    );
    let rows: Vec<Vec<f64>> = lines
        .enumerate()
        .map(|(i, l)| {
            let row: Vec<f64> = l
                .split(',')
                .map(|v| {
                    let x: f64 = v.parse().unwrap_or_else(|_| {
                        panic!("{}: line {}: {v:?} is not a number", path.display(), i + 2)
                    });
                    assert!(x.is_finite(), "{}: line {}", path.display(), i + 2);
                    x
                })
                .collect();
            assert_eq!(
                row.len(),
                header.len(),
                "{}: line {}",
                path.display(),
                i + 2
            );
            row
        })
        .collect();
    assert!(!rows.is_empty(), "{}: no rows", path.display());
    (header, rows)
}

/// A small calibration file (`hammer calibrate`): the grip stiffness fitted to Exp 2 B's joint
/// 7 with a budget of `budget` evaluations, for the kill and resume tests.
pub fn small_calibration(budget: usize) -> String {
    format!(
        r#"
[search]
seed = 3
budget = {budget}
sigma = 0.3

[[parameter]]
name = "k_g"
keys = ["hammer.toml:mount.stiffness"]
lower = 200.0
upper = 800.0
log = true

[[target]]
name = "Exp 2 B joint 7"
experiment = "exp2"
controller = "B"
quantity = "tau"
joint = 7
value = 11.0
"#
    )
}
