//! A free-form joint-7 feedforward pulse: one value per control tick, in place of the paper's
//! exponential pulse of Eq. (14).
//!
//! In `controllers.toml`: `pulse = { kind = "table", t0 = 0.826, dt = 0.001, values = [...] }`.
//! Value `i` (N m, signed like `alpha`: positive lifts the hammer) is added to joint 7's command
//! in the tick that starts at `t0 + i dt`; before `t0` and after the last value the pulse is zero.
//! The torque interface still clips the whole command to the joint's limit (12 N m) and limits
//! its rate (1 N m per tick); `hammer tune`'s refinement keeps the table itself within both
//! limits, including the steps from and back to zero at the ends of the window.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::Check;
use crate::error::Result;

/// The only kind of free-form pulse: a table of per-tick values.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum PulseKind {
    /// One value per control tick.
    Table,
}

/// `pulse = { kind = "table", ... }` of a preset.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PulseToml {
    /// `"table"`.
    pub kind: PulseKind,
    /// Start of the tick of the first value (s).
    pub t0: f64,
    /// Spacing of the values (s; default 0.001, the control period).
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// The joint-7 feedforward per tick (N m, positive in the hammer-lifting direction).
    pub values: Vec<f64>,
}

fn default_dt() -> f64 {
    0.001
}

/// A checked per-tick pulse.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct PulseTable {
    /// Start of the tick of the first value (s).
    pub t0: f64,
    /// Spacing of the values (s).
    pub dt: f64,
    /// The values (N m, lifting direction).
    pub values: Vec<f64>,
}

impl PulseTable {
    /// A table; `t0` and the values must be finite, `dt` positive, `values` non-empty.
    pub fn new(t0: f64, dt: f64, values: Vec<f64>) -> std::result::Result<Self, String> {
        if !t0.is_finite() {
            return Err(format!("t0: expected a finite time in s, found {t0}"));
        }
        if dt.is_nan() || dt <= 0.0 || !dt.is_finite() {
            return Err(format!("dt: expected a positive step in s, found {dt}"));
        }
        if values.is_empty() {
            return Err("values: expected at least one value".into());
        }
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(format!(
                "values[{i}]: expected a finite torque in N m, found {v}"
            ));
        }
        Ok(Self { t0, dt, values })
    }

    /// Checks the `pulse` table of preset `name` read from `file`.
    pub fn from_toml(name: &str, p: &PulseToml, file: &Path) -> Result<Self> {
        Self::new(p.t0, p.dt, p.values.clone())
            .map_err(|m| Check { file }.fail(&format!("{name}.pulse"), m))
    }

    /// The TOML form.
    pub fn to_toml(&self) -> PulseToml {
        PulseToml {
            kind: PulseKind::Table,
            t0: self.t0,
            dt: self.dt,
            values: self.values.clone(),
        }
    }

    /// The index of the value applied in the tick starting at `t` (s), if inside the window.
    pub fn index(&self, t: f64) -> Option<usize> {
        let x = ((t - self.t0) / self.dt).round();
        (x >= 0.0 && (x as usize) < self.values.len()).then_some(x as usize)
    }

    /// The pulse in the tick starting at `t` (N m, lifting direction; zero outside the window).
    pub fn value(&self, t: f64) -> f64 {
        self.index(t).map_or(0.0, |i| self.values[i])
    }

    /// Largest `|value|` (N m) and largest step between neighbours, counting the steps from zero
    /// before the window and back to zero after it (N m per `dt`).
    pub fn peak_and_max_step(&self) -> (f64, f64) {
        let peak = self.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut prev = 0.0;
        let mut step = 0.0f64;
        for v in self.values.iter().chain(std::iter::once(&0.0)) {
            step = step.max((v - prev).abs());
            prev = *v;
        }
        (peak, step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_apply_in_their_ticks_only() {
        let p = PulseTable::new(0.01, 0.001, vec![1.0, 2.0, 3.0]).unwrap();
        assert_eq!(p.value(0.009), 0.0);
        assert_eq!(p.value(0.010), 1.0);
        assert_eq!(p.value(0.011), 2.0);
        assert_eq!(p.value(12.0 * 0.001), 3.0);
        assert_eq!(p.value(0.013), 0.0);
        assert_eq!(p.peak_and_max_step(), (3.0, 3.0));
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(PulseTable::new(0.0, 0.0, vec![1.0]).is_err());
        assert!(PulseTable::new(0.0, 0.001, vec![]).is_err());
        let e = PulseTable::new(0.0, 0.001, vec![0.0, f64::NAN]).unwrap_err();
        assert!(e.contains("values[1]"), "{e}");
    }
}
