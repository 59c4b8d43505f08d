//! Kill tests (issue 14): `hammer tune` and `hammer calibrate` with small budgets, killed with
//! SIGINT and with SIGKILL at seeded random points of their run. After each kill every file in
//! the output directory parses (JSON, TOML, CSV; a temporary file of an interrupted atomic write
//! is the only thing allowed to be torn, and the next run removes it), `--resume` completes, and
//! its output equals an uninterrupted run's byte for byte, except the wall-clock times (`wall_s`):
//! every report field, the tuned preset, the fitted config directory, the optimizer state.
//!
//! `KILL_RUNS` (default 2: a SIGINT and a SIGKILL) and `KILL_SEED` (default 14) choose the kills;
//! `scripts/fuzz.sh` runs more.

#[path = "common/cli.rs"]
mod cli;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A small seeded generator (xorshift64*): the kill points are reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn hammer(args: &[String], out: &Path) -> Command {
    use std::os::unix::process::CommandExt;
    let mut c = Command::new(env!("CARGO_BIN_EXE_hammer"));
    c.args(args)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    // SIGINT's default action in the child even when the tests run with it ignored (a background
    // job of a non-interactive shell, as a CI may start them): else every SIGINT "kill" would be
    // a run left to finish.
    // SAFETY: signal() is async-signal-safe, the only call between fork and exec.
    unsafe {
        c.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            Ok(())
        });
    }
    c
}

/// Runs to the end; panics with its stderr if it fails.
fn run_to_end(args: &[String], out: &Path) -> Duration {
    let start = Instant::now();
    let o = hammer(args, out).output().unwrap();
    assert!(
        o.status.success(),
        "hammer {args:?} --out {}: {}",
        out.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    start.elapsed()
}

/// Every file under `dir` (relative path -> bytes), the lock file left out.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else if e.file_name() != ".hammer.lock" {
                out.insert(
                    p.strip_prefix(base).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    if dir.exists() {
        walk(dir, dir, &mut out);
    }
    out
}

fn is_temporary(p: &Path) -> bool {
    let n = p.file_name().unwrap().to_string_lossy();
    n.starts_with('.') && n.ends_with(".tmp")
}

/// Every file of an interrupted run parses; returns how many were checked.
fn all_parse(dir: &Path) -> usize {
    let mut n = 0;
    for (rel, bytes) in files(dir) {
        if is_temporary(&rel) {
            continue;
        }
        let path = dir.join(&rel);
        let text =
            String::from_utf8(bytes).unwrap_or_else(|_| panic!("{}: not UTF-8", path.display()));
        match rel.extension().and_then(|e| e.to_str()) {
            Some("json") => {
                serde_json::from_str::<serde_json::Value>(&text)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
            Some("toml") => {
                text.parse::<toml::Table>()
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
            Some("csv") => {
                cli::csv(&path);
            }
            _ => panic!("{}: an unexpected file", path.display()),
        }
        n += 1;
    }
    n
}

/// `v` without its wall-clock times.
fn without_wall(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(o) => {
            o.remove("wall_s");
            o.values_mut().for_each(without_wall);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(without_wall),
        _ => {}
    }
}

/// The resumed directory equals the uninterrupted one: the same files, byte for byte (JSON:
/// the same values but `wall_s`).
fn assert_same(reference: &Path, resumed: &Path, what: &str) {
    let (a, b) = (files(reference), files(resumed));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{what}: other files"
    );
    for (rel, x) in &a {
        let y = &b[rel];
        if rel.extension().is_some_and(|e| e == "json") {
            let mut x: serde_json::Value = serde_json::from_slice(x).unwrap();
            let mut y: serde_json::Value = serde_json::from_slice(y).unwrap();
            without_wall(&mut x);
            without_wall(&mut y);
            assert!(x == y, "{what}: {} differs", rel.display());
        } else {
            assert!(x == y, "{what}: {} differs", rel.display());
        }
    }
}

/// Kills `args` at seeded random points, checks the files, resumes and compares.
fn kill_and_resume(tag: &str, args: &[String]) {
    let base = cli::scratch(&format!("kill-{tag}"));
    let reference = base.join("reference");
    let wall = run_to_end(args, &reference);
    let runs = env_or("KILL_RUNS", 2);
    let mut rng = Rng(env_or("KILL_SEED", 14).wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let mut resume = args.to_vec();
    resume.push("--resume".into());
    let (mut parsed, mut finished_early) = (0, 0);
    for k in 0..runs {
        let signal = if k % 2 == 0 {
            libc::SIGINT
        } else {
            libc::SIGKILL
        };
        // Anywhere in the run, up to its end.
        let delay = wall.mul_f64(rng.uniform() * 1.05);
        let dir = base.join(format!("run{k}"));
        let mut child = hammer(args, &dir).spawn().unwrap();
        std::thread::sleep(delay);
        // SAFETY: signals the child this test spawned (not yet waited for, so its pid is ours).
        unsafe {
            libc::kill(child.id() as libc::pid_t, signal);
        }
        let status = child.wait().unwrap();
        if status.success() {
            finished_early += 1;
        }
        parsed += all_parse(&dir);
        run_to_end(&resume, &dir);
        assert!(
            !files(&dir).keys().any(|p| is_temporary(p)),
            "{tag} run {k}: a temporary file was left"
        );
        assert_same(
            &reference,
            &dir,
            &format!("{tag} run {k} (signal {signal} after {delay:?} of {wall:?})"),
        );
    }
    println!(
        "{tag}: {runs} kills ({finished_early} after the run had ended), {parsed} files parsed, every resumed run equal to the uninterrupted one ({wall:?})"
    );
    let _ = std::fs::remove_dir_all(&base);
}

fn strings(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

#[test]
fn tune_killed_anywhere_resumes_to_the_uninterrupted_result() {
    kill_and_resume(
        "tune",
        &strings(&[
            "tune",
            "--target-force",
            "1150",
            "--budget",
            "36",
            "--seed",
            "3",
            "--refine-iterations",
            "1",
        ]),
    );
}

#[test]
fn calibrate_killed_anywhere_resumes_to_the_uninterrupted_result() {
    let dir = cli::scratch("kill-calibrate-spec");
    let spec = dir.join("small.toml");
    std::fs::write(&spec, cli::small_calibration(24)).unwrap();
    kill_and_resume(
        "calibrate",
        &strings(&["calibrate", spec.to_str().unwrap()]),
    );
    let _ = std::fs::remove_dir_all(&dir);
}
