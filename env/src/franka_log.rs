//! The strike log a libfranka user records at 1 kHz, as CSV: what `hammer calibrate` fits traces
//! to, and what `hammer experiment --franka-logs` writes from the simulator.
//!
//! Columns (by name, in any order; other columns are ignored), one row per control tick, SI units:
//!
//! | column | `franka::RobotState` field | meaning |
//! |---|---|---|
//! | `time` | (the callback's time) | s, strictly increasing at 1 kHz |
//! | `q1..q7` | `q` | measured joint angles (rad) |
//! | `dq1..dq7` | `dq` | measured joint velocities (rad/s) |
//! | `tau_J1..tau_J7` | `tau_J` | measured link-side joint torques, gravity included (N m) |
//! | `tau_J_d1..tau_J_d7` | `tau_J_d` | commanded torques without gravity (N m) |
//! | `tau_ext_hat_filtered1..7` | `tau_ext_hat_filtered` | external-torque estimate (N m) |
//! | `force` (optional) | (a load cell, logged beside) | N, compressive positive |
//!
//! From the simulator (an experiment's trace), a row is a tick: `q`, `dq` at its start,
//! `tau_J`, `tau_J_d` and `tau_ext_hat_filtered` as the tick leaves them, and the load-cell
//! reading at its end.
//!
//! Reading checks every value: a missing column, a ragged or non-numeric row, a non-finite
//! value, a time that does not increase, or a rate other than 1 kHz (every step within 10 % of
//! 1 ms) is an error naming the file, the line and the column.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::experiment::Comparison;
use crate::model::DOF;
use crate::trace::write_atomic;
use crate::trial::ExpRow;

/// The logged signals of one joint, as they are named in the columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
pub enum Signal {
    /// `q` (rad).
    #[serde(rename = "q")]
    Q,
    /// `dq` (rad/s).
    #[serde(rename = "dq")]
    Dq,
    /// `tau_J` (N m).
    #[serde(rename = "tau_J")]
    TauJ,
    /// `tau_J_d` (N m).
    #[serde(rename = "tau_J_d")]
    TauJD,
    /// `tau_ext_hat_filtered` (N m).
    #[serde(rename = "tau_ext_hat_filtered")]
    TauExt,
    /// The load-cell `force` (N; not per joint).
    #[serde(rename = "force")]
    Force,
}

impl Signal {
    /// The per-joint signals, in the column order the writer uses.
    pub const JOINT_SIGNALS: [Signal; 5] = [
        Signal::Q,
        Signal::Dq,
        Signal::TauJ,
        Signal::TauJD,
        Signal::TauExt,
    ];

    /// The column name's stem (`tau_J` for `tau_J1..7`).
    pub fn name(self) -> &'static str {
        match self {
            Signal::Q => "q",
            Signal::Dq => "dq",
            Signal::TauJ => "tau_J",
            Signal::TauJD => "tau_J_d",
            Signal::TauExt => "tau_ext_hat_filtered",
            Signal::Force => "force",
        }
    }
}

/// The control period of a libfranka log (s).
pub const PERIOD_S: f64 = 1e-3;

/// One logged strike.
#[derive(Clone, Debug, PartialEq)]
pub struct FrankaLog {
    /// Where it was read from (or `<simulated>`).
    pub file: PathBuf,
    /// Tick times (s).
    pub time: Vec<f64>,
    /// Per-joint signals, indexed as [`Signal::JOINT_SIGNALS`], then tick, then joint.
    pub joints: [Vec<[f64; DOF]>; 5],
    /// The load-cell force per tick (N), if logged.
    pub force: Option<Vec<f64>>,
}

impl FrankaLog {
    /// The log of an experiment trial's trace (`rows`, as `Trial` keeps them).
    pub fn from_rows(rows: &[ExpRow]) -> Self {
        let col = |f: &dyn Fn(&ExpRow) -> [f64; DOF]| rows.iter().map(f).collect::<Vec<_>>();
        Self {
            file: PathBuf::from("<simulated>"),
            time: rows.iter().map(|r| r.t).collect(),
            joints: [
                col(&|r| r.q.into()),
                col(&|r| r.qd.into()),
                col(&|r| r.out.tau_j.into()),
                col(&|r| r.out.tau_cmd.into()),
                col(&|r| r.out.tau_ext.into()),
            ],
            force: Some(rows.iter().map(|r| r.out.force_end).collect()),
        }
    }

    /// Number of ticks.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether the log has no ticks.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Signal `s` of joint `joint` (1..7; ignored for the force) at tick `k`; `None` for a force
    /// that was not logged.
    pub fn value(&self, s: Signal, joint: usize, k: usize) -> Option<f64> {
        match s {
            Signal::Force => self.force.as_ref().map(|f| f[k]),
            _ => {
                let i = Signal::JOINT_SIGNALS.iter().position(|&x| x == s)?;
                Some(self.joints[i][k][joint - 1])
            }
        }
    }

    /// The first tick whose load-cell force exceeds `threshold_n` (N), if the force was logged.
    pub fn first_contact(&self, threshold_n: f64) -> Option<usize> {
        self.force.as_ref()?.iter().position(|&f| f > threshold_n)
    }

    /// The first tick whose joint-7 external-torque estimate exceeds `trigger_nm` (N m): M3's
    /// trigger, the contact as the robot sees it.
    pub fn first_trigger(&self, trigger_nm: f64) -> Option<usize> {
        self.joints[4]
            .iter()
            .position(|t| t[DOF - 1].abs() > trigger_nm)
    }

    /// The CSV text (header and one row per tick; shortest round-trip numbers).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("time");
        for sig in Signal::JOINT_SIGNALS {
            for j in 1..=DOF {
                let _ = write!(s, ",{}{j}", sig.name());
            }
        }
        if self.force.is_some() {
            s.push_str(",force");
        }
        s.push('\n');
        for k in 0..self.len() {
            let _ = write!(s, "{:e}", self.time[k]);
            for sig in &self.joints {
                for v in sig[k] {
                    let _ = write!(s, ",{v:e}");
                }
            }
            if let Some(f) = &self.force {
                let _ = write!(s, ",{:e}", f[k]);
            }
            s.push('\n');
        }
        s
    }

    /// Reads a log file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = crate::input::read_to_string(path, crate::input::InputKind::Log)?;
        Self::parse(path, &text)
    }

    /// Parses a log's text (`file` names it in errors).
    pub fn parse(file: &Path, text: &str) -> Result<Self> {
        let bad = |key: String, m: String| Error::config(file, key, m);
        // A log cut mid-row (a full disk, a killed logger) ends without its newline, and its
        // last number cut short still parses (`0.123` as `0.12`): refused, naming the line. (A
        // text of no newline at all has no row; the header's checks name what it lacks.)
        if let Some(last) = text
            .rsplit_once('\n')
            .map(|(_, last)| last)
            .filter(|l| !l.trim().is_empty())
        {
            return Err(bad(
                format!("line {}", text.lines().count()),
                format!(
                    "expected each row to end with a newline, found the file ending mid-row \
                     after {last:?} (a row cut short, whose last number may read as another)"
                ),
            ));
        }
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(bad(
                "<header>".into(),
                "expected a CSV header, found an empty file".into(),
            ));
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let find = |name: &str| -> Result<usize> {
            names.iter().position(|n| *n == name).ok_or_else(|| {
                bad(
                    format!("column {name}"),
                    format!("expected a column named {name:?}; the header has {names:?}"),
                )
            })
        };
        let t_col = find("time")?;
        let mut joint_cols = [[0usize; DOF]; 5];
        for (s, cols) in Signal::JOINT_SIGNALS.iter().zip(joint_cols.iter_mut()) {
            for (j, c) in cols.iter_mut().enumerate() {
                *c = find(&format!("{}{}", s.name(), j + 1))?;
            }
        }
        let force_col = names.iter().position(|n| *n == "force");
        let mut log = Self {
            file: file.to_path_buf(),
            time: Vec::new(),
            joints: Default::default(),
            force: force_col.map(|_| Vec::new()),
        };
        let mut fields = Vec::with_capacity(names.len());
        for (i, line) in lines {
            let line_no = i + 1;
            fields.clear();
            fields.extend(line.split(',').map(str::trim));
            if fields.len() != names.len() {
                return Err(bad(
                    format!("line {line_no}"),
                    format!(
                        "expected {} fields as in the header, found {}",
                        names.len(),
                        fields.len()
                    ),
                ));
            }
            let num = |c: usize| -> Result<f64> {
                let v: f64 = fields[c].parse().map_err(|_| {
                    bad(
                        format!("line {line_no}, column {}", names[c]),
                        format!("expected a number, found {:?}", fields[c]),
                    )
                })?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad(
                        format!("line {line_no}, column {}", names[c]),
                        format!("expected a finite number, found {v}"),
                    ))
                }
            };
            let t = num(t_col)?;
            if let Some(&prev) = log.time.last() {
                let dt = t - prev;
                if dt <= 0.0 {
                    return Err(bad(
                        format!("line {line_no}, column time"),
                        format!("expected a time after {prev} s, found {t} s (unsorted)"),
                    ));
                }
                if (dt - PERIOD_S).abs() > 0.1 * PERIOD_S {
                    return Err(bad(
                        format!("line {line_no}, column time"),
                        format!(
                            "expected a 1 kHz log (steps of 1 ms), found a step of {:.4} ms",
                            dt * 1e3
                        ),
                    ));
                }
            }
            log.time.push(t);
            for (sig, cols) in log.joints.iter_mut().zip(&joint_cols) {
                let mut v = [0.0; DOF];
                for (x, &c) in v.iter_mut().zip(cols) {
                    *x = num(c)?;
                }
                sig.push(v);
            }
            if let (Some(f), Some(c)) = (log.force.as_mut(), force_col) {
                f.push(num(c)?);
            }
        }
        if log.time.len() < 2 {
            return Err(bad(
                "<rows>".into(),
                format!("expected at least 2 rows, found {}", log.time.len()),
            ));
        }
        Ok(log)
    }
}

/// Writes every trial of `cmp` (run with its traces kept) as `dir/franka_<preset>_<k>.csv`
/// (`k` from 1); returns the paths.
pub fn write_comparison_logs(cmp: &Comparison, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut paths = Vec::new();
    for (name, trials) in &cmp.results {
        for (k, t) in trials.iter().enumerate() {
            let path = dir.join(format!("franka_{name}_{}.csv", k + 1));
            write_atomic(&path, FrankaLog::from_rows(&t.rows).to_csv().as_bytes())?;
            paths.push(path);
        }
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> String {
        let mut h = String::from("time");
        for s in Signal::JOINT_SIGNALS {
            for j in 1..=DOF {
                h.push_str(&format!(",{}{j}", s.name()));
            }
        }
        h
    }

    fn row(t: f64) -> String {
        let mut r = format!("{t}");
        for k in 0..5 * DOF {
            r.push_str(&format!(",{}", k as f64 * 0.1));
        }
        r
    }

    fn parse(text: &str) -> Result<FrankaLog> {
        FrankaLog::parse(Path::new("log.csv"), text)
    }

    #[test]
    fn a_log_round_trips_and_bad_ones_name_line_and_column() {
        let good = format!("{}\n{}\n{}\n", header(), row(0.0), row(0.001));
        let log = parse(&good).unwrap();
        assert_eq!(log.len(), 2);
        assert_eq!(log.value(Signal::TauJ, 1, 1), Some(14.0 * 0.1));
        assert_eq!(log.force, None);
        let again = parse(&log.to_csv()).unwrap();
        assert_eq!(again.joints, log.joints);
        assert_eq!(again.time, log.time);
        let msg = |text: String| parse(&text).unwrap_err().to_string();
        let m = msg(good.replace(",tau_J3,", ",tau_Jx,"));
        assert!(m.contains("tau_J3") && m.contains("log.csv"), "{m}");
        let m = msg(format!(
            "{}\n{}\n{}\n",
            header(),
            row(0.0),
            row(0.001).replace(",0.5,", ",NaN,")
        ));
        assert!(m.contains("line 3") && m.contains("finite"), "{m}");
        let m = msg(format!("{}\n{}\n{}\n", header(), row(0.001), row(0.0)));
        assert!(m.contains("line 3") && m.contains("unsorted"), "{m}");
        let m = msg(format!("{}\n{}\n{}\n", header(), row(0.0), row(0.004)));
        assert!(m.contains("1 kHz") && m.contains("4.0000 ms"), "{m}");
        let m = msg(format!("{}\n{}\n{},1\n", header(), row(0.0), row(0.001)));
        assert!(m.contains("line 3") && m.contains("fields"), "{m}");
        let m = msg(format!(
            "{}\n{}\n",
            header(),
            row(0.0).replace(",0.2,", ",x,")
        ));
        assert!(m.contains("expected a number"), "{m}");
        assert!(msg(String::new()).contains("empty"));
        assert!(msg(format!("{}\n{}\n", header(), row(0.0))).contains("at least 2 rows"));
    }
}
