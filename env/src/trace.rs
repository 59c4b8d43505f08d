//! Writing traces (CSV) and summaries (JSON), atomically (write to a temporary file, rename).

use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde_json::Value;

use crate::error::{Error, Result};
use crate::metrics::StrikeMetrics;
use crate::model::{DOF, JointVec};
use crate::sim::TickOutput;
use crate::strike::TraceRow;
use crate::trial::ExpRow;

/// Writes `bytes` to `path` atomically, creating the parent directory: the bytes go to a
/// temporary file of a name unique to this process and call (`.NAME.PID.N.tmp`, created with
/// `create_new` in the same directory), which is then renamed over `path`. Readers see the old
/// file or the new one whole, never a torn one, also when two writers race (the last rename
/// wins); a failed write removes its temporary file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp_name = format!(
        ".{name}.{}.{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let tmp = dir.map_or_else(|| PathBuf::from(&tmp_name), |d| d.join(&tmp_name));
    let written = (|| {
        let mut f = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_data()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(&tmp, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// An exclusive, non-blocking `flock(2)` on `file`: `Ok(false)` if another open file holds it.
/// (std's `File::try_lock` does the same from Rust 1.89, above this crate's MSRV.)
#[cfg(unix)]
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a file descriptor this `File` owns for the duration of the call.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.kind() == std::io::ErrorKind::WouldBlock {
        Ok(false)
    } else {
        Err(e)
    }
}

/// Elsewhere no lock is taken (the lock file is still created, which checks the directory).
#[cfg(not(unix))]
fn try_lock(_file: &File) -> std::io::Result<bool> {
    Ok(true)
}

/// Removes what killed runs left of their atomic writes in `dir`: the temporary files
/// `.NAME.PID.N.tmp` of [`write_atomic`] whose process `PID` is gone (a run killed between
/// writing a temporary file and renaming it). Called with the directory's lock held, so no live
/// run writes there; subdirectories are searched too (calibrate's `config/`), except those
/// holding a lock file of their own (another run's output directory).
fn remove_stale_temporaries(dir: &Path) {
    fn walk(dir: &Path, depth: usize) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            let Ok(kind) = entry.file_type() else {
                continue;
            };
            if kind.is_dir() {
                if depth < 4 && !path.join(LOCK_FILE).exists() {
                    walk(&path, depth + 1);
                }
            } else if let Some(pid) = temporary_owner(&name) {
                if pid != std::process::id() && !process_alive(pid) {
                    let _ = std::fs::remove_file(&path);
                }
            }
        }
    }
    walk(dir, 0);
}

/// The process id in a temporary file name of [`write_atomic`] (`.NAME.PID.N.tmp`).
fn temporary_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let mut parts = rest.rsplitn(3, '.');
    let (n, pid, file) = (parts.next()?, parts.next()?, parts.next()?);
    if file.is_empty() || n.is_empty() || !n.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

#[cfg(unix)]
fn process_alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 only checks whether the process exists (and may be signalled).
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

/// Elsewhere every owner counts as alive: nothing is removed.
#[cfg(not(unix))]
fn process_alive(_pid: u32) -> bool {
    true
}

/// The name of the lock file [`DirLock`] holds in an output directory.
pub const LOCK_FILE: &str = ".hammer.lock";

/// An exclusive lock on an output directory, held while a run writes it (released on drop, or
/// by the OS when the process ends, also when it is killed): a second run into the same
/// directory is refused at once instead of mixing its files with the first's.
///
/// The lock is an advisory `flock(2)` on `DIR/.hammer.lock` (on Unix; elsewhere none is taken);
/// the file stays behind (empty) and is harmless. Taking it also proves, before a long run, that
/// the directory can be created and written.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Creates `dir` if needed and locks it; [`Error::Locked`] if another run holds it.
    pub fn acquire(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::io(&path, e))?;
        match try_lock(&file) {
            Ok(true) => {}
            Ok(false) => {
                return Err(Error::Locked {
                    dir: dir.to_path_buf(),
                    lock: path,
                });
            }
            Err(e) => return Err(Error::io(&path, e)),
        }
        remove_stale_temporaries(dir);
        // Prove the directory writable now, not after the run.
        let probe = dir.join(format!(".hammer.probe.{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(|e| Error::io(&probe, e))?;
        let _ = std::fs::remove_file(&probe);
        Ok(Self { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Writes pretty JSON atomically.
pub fn write_json(path: &Path, value: &Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("JSON values serialize");
    write_atomic(path, (text + "\n").as_bytes())
}

/// One tick of a trace, from an experiment trial ([`ExpRow`]) or the PD strike of `hammer
/// simulate` ([`TraceRow`]).
#[derive(Clone, Copy, Debug)]
pub struct TraceTick<'a> {
    /// The tick's start (s).
    pub t: f64,
    /// The controller's mode: 0 positioning, 1-3 M1-M3; -1 for the PD strike (no modes).
    pub mode: i8,
    /// Joint positions at the tick's start (rad).
    pub q: &'a JointVec,
    /// Joint velocities at the tick's start (rad/s).
    pub qd: &'a JointVec,
    /// The command before the torque interface (N m, without gravity).
    pub tau_d: &'a JointVec,
    /// What the tick produced.
    pub out: &'a TickOutput,
}

impl<'a> From<&'a ExpRow> for TraceTick<'a> {
    fn from(r: &'a ExpRow) -> Self {
        Self {
            t: r.t,
            mode: r.mode as i8,
            q: &r.q,
            qd: &r.qd,
            tau_d: &r.tau_d,
            out: &r.out,
        }
    }
}

impl<'a> From<&'a TraceRow> for TraceTick<'a> {
    fn from(r: &'a TraceRow) -> Self {
        Self {
            t: r.t,
            mode: -1,
            q: &r.q,
            qd: &r.qd,
            tau_d: &r.tau_d,
            out: &r.out,
        }
    }
}

/// What a column holds: one value, or a joint vector (seven columns `name1..name7`).
enum Cell {
    One(fn(&TraceTick<'_>) -> f64),
    Joints(fn(&TraceTick<'_>) -> JointVec),
}

/// The trace's columns, in order: the one table both the header and the rows are written from.
/// Units: s, rad, rad/s, N m, N; `tau_J` includes gravity, `tau_d` and `tau_cmd` do not.
const COLUMNS: [(&str, Cell); 12] = [
    ("t_s", Cell::One(|r| r.t)),
    ("mode", Cell::One(|r| f64::from(r.mode))),
    ("q", Cell::Joints(|r| *r.q)),
    ("qd", Cell::Joints(|r| *r.qd)),
    ("tau_d", Cell::Joints(|r| *r.tau_d)),
    ("tau_cmd", Cell::Joints(|r| r.out.tau_cmd)),
    ("tau_J", Cell::Joints(|r| r.out.tau_j)),
    ("gravity", Cell::Joints(|r| r.out.gravity)),
    ("tau_ext_hat", Cell::Joints(|r| r.out.tau_ext)),
    ("force_peak_N", Cell::One(|r| r.out.force_peak)),
    ("force_N", Cell::One(|r| r.out.force_end)),
    ("fine", Cell::One(|r| f64::from(u8::from(r.out.fine)))),
];

/// The trace's header names, in order ([`COLUMNS`]).
pub fn trace_header() -> Vec<String> {
    let mut names = Vec::new();
    for (name, cell) in &COLUMNS {
        match cell {
            Cell::One(_) => names.push((*name).to_string()),
            Cell::Joints(_) => names.extend((1..=DOF).map(|i| format!("{name}{i}"))),
        }
    }
    names
}

/// The trace CSV of `ticks`: [`trace_header`], then one row per tick with every value at
/// shortest round-trip precision (a reader recomputes the figures exactly).
pub fn trace_csv<'a>(ticks: impl IntoIterator<Item = TraceTick<'a>>) -> String {
    let mut s = trace_header().join(",");
    s.push('\n');
    for r in ticks {
        for (k, (_, cell)) in COLUMNS.iter().enumerate() {
            let sep = if k == 0 { "" } else { "," };
            match cell {
                Cell::One(f) => {
                    let _ = write!(s, "{sep}{}", f(&r));
                }
                Cell::Joints(f) => {
                    for (i, v) in f(&r).iter().enumerate() {
                        let sep = if k == 0 && i == 0 { "" } else { "," };
                        let _ = write!(s, "{sep}{v:e}");
                    }
                }
            }
        }
        s.push('\n');
    }
    s
}

/// Writes the trace CSV of `ticks` atomically (the layout of every `trace*.csv` the CLI and
/// Python write: `docs/experiments.md`, "Traces").
pub fn write_trace<'a>(path: &Path, ticks: impl IntoIterator<Item = TraceTick<'a>>) -> Result<()> {
    write_atomic(path, trace_csv(ticks).as_bytes())
}

/// `summary.json` of `hammer simulate` (the keys of `docs/research/design.md`, "Interfaces", plus more):
/// [`StrikeMetrics`]'s serde names (the one source of the keys: `hammer_gym.simulate()` returns
/// this object, and `python/tests/test_simulate.py` checks the `StrikeSummary` typed dict
/// against it), plus `contact`, `wall_s` and, without contact, `warning`.
///
/// `contact` is `false` when the hammer never touched the load cell (then the peaks are zero
/// and `warning` says so).
pub fn summary_json(m: &StrikeMetrics, wall_s: f64) -> Value {
    let mut v = serde_json::to_value(m).expect("strike metrics serialize");
    v["contact"] = m.contact_time_s.is_some().into();
    v["wall_s"] = wall_s.into();
    if m.contact_time_s.is_none() {
        v["warning"] = NO_CONTACT_WARNING.into();
    }
    v
}

/// The warning of a strike that never touched the load cell.
pub const NO_CONTACT_WARNING: &str = "no contact: the hammer never touched the load cell (placed out of reach?); the peak force, impulse and torques are zero and mean nothing";
