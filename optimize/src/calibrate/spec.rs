//! The calibration file: its parameters, target figures, logged strikes and search, parsed and
//! checked, and the map between a parameter's value and its normalized `[0, 1]` coordinate.

use std::path::{Path, PathBuf};

use hammer_env::franka_log::Signal;
use serde::{Deserialize, Serialize};

use super::keys::KeyPath;

/// One searched value and the config keys it sets.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Name in the report.
    pub name: String,
    /// `FILE:dotted.key[index]` of each config value it sets (e.g. `hammer.toml:mount.stiffness`,
    /// `gearbox.toml:joint[6].stiffness`, `experiments/exp1.toml:target.surface_center[2]`).
    pub keys: Vec<String>,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Search the logarithm between the bounds (both positive).
    #[serde(default)]
    pub log: bool,
    /// `"set"` (default): the keys take the value; `"offset"`: the value is added to each key's
    /// value in the base configs.
    #[serde(default)]
    pub mode: Mode,
    /// A constant added to the value for each key, in the order of `keys` (default none): one
    /// parameter for related keys that differ by a known amount (Exp 3's plate 6.4 cm below
    /// Exp 1's).
    #[serde(default)]
    pub key_offsets: Vec<f64>,
    /// Where the bounds come from (kept in the report).
    #[serde(default)]
    pub source: String,
}

/// How a parameter's value reaches its keys.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The keys take the value.
    #[default]
    Set,
    /// The value is added to each key's base value.
    Offset,
}

/// The figure a target compares.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    /// Mean peak `|tau_J - g|` of `joint` over `window` (N m).
    Tau,
    /// Mean peak load-cell force (N).
    Force,
}

/// The window of a `tau` peak.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    /// From the first contact tick for `REACTION_WINDOW_S` (50 ms): the documented rule.
    #[default]
    Reaction,
    /// All of M2 and M3.
    Strike,
}

/// One figure to fit or to predict.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TargetFigure {
    /// Name in the report.
    pub name: String,
    /// Experiment name (`exp1`) or file of the config directory.
    pub experiment: String,
    /// Controller preset.
    pub controller: String,
    /// What is compared.
    pub quantity: Quantity,
    /// 1-based joint (for `tau`).
    #[serde(default)]
    pub joint: Option<usize>,
    /// The window (for `tau`).
    #[serde(default)]
    pub window: Window,
    /// The paper's value (N m, N; or the ratio with `relative_to`).
    pub value: f64,
    /// Compare the ratio of this controller's figure to this controller's (same experiment).
    #[serde(default)]
    pub relative_to: Option<String>,
    /// Weight of the squared relative error (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// Fitted (default) or only predicted.
    #[serde(default = "yes")]
    pub fit: bool,
    /// Why, for a target left out of the fit (kept in the report).
    #[serde(default)]
    pub note: String,
}

fn one() -> f64 {
    1.0
}
fn yes() -> bool {
    true
}

/// `[search]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Search {
    /// CMA-ES seed.
    #[serde(default)]
    pub seed: u64,
    /// Evaluations of the objective (each runs every experiment of the targets).
    pub budget: usize,
    /// Trials per controller and experiment (seeded as the experiment file says).
    #[serde(default = "one_trial")]
    pub trials: usize,
    /// Initial step size in the normalized coordinates.
    #[serde(default = "default_sigma")]
    pub sigma: f64,
}

fn one_trial() -> usize {
    1
}
fn default_sigma() -> f64 {
    0.25
}

/// A logged strike fitted by a trace error.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LogTarget {
    /// Name in the report.
    pub name: String,
    /// The CSV file (a relative path is taken from the calibration file's directory).
    pub file: PathBuf,
    /// The experiment whose setting and plan struck it (`exp2`, or a file of the configs).
    pub experiment: String,
    /// The controller preset that struck it.
    pub controller: String,
    /// The compared signals (default `["tau_J"]`; `force` needs a force column).
    #[serde(default = "default_signals")]
    pub signals: Vec<Signal>,
    /// The compared joints, 1-based (default `[2, 4, 7]`; the force ignores them).
    #[serde(default = "default_joints")]
    pub joints: Vec<usize>,
    /// The compared ticks, from `window_s[0]` to `window_s[1]` about the first contact (s,
    /// default `[-0.01, 0.05]`: the swing's end, the impact and the reaction window).
    #[serde(default = "default_log_window")]
    pub window_s: [f64; 2],
    /// Weight of the log's mean squared normalized error (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// The logged signals' noise, relative to each signal's largest logged magnitude in the
    /// window, independent between samples (default 0.01): sets the standard errors the log
    /// gives the parameters, not the fit.
    #[serde(default = "default_noise")]
    pub noise: f64,
}

fn default_noise() -> f64 {
    0.01
}

fn default_signals() -> Vec<Signal> {
    vec![Signal::TauJ]
}
fn default_joints() -> Vec<usize> {
    vec![2, 4, 7]
}
fn default_log_window() -> [f64; 2] {
    [-0.01, 0.05]
}

/// A calibration file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSpec {
    /// One line for the report.
    #[serde(default)]
    pub description: String,
    /// The search.
    pub search: Search,
    /// The parameters.
    pub parameter: Vec<Parameter>,
    /// The target figures.
    #[serde(default)]
    pub target: Vec<TargetFigure>,
    /// The logged strikes.
    #[serde(default)]
    pub log: Vec<LogTarget>,
}

impl CalibrationSpec {
    /// Parses and checks a calibration file's text (`file` names it in errors, configuration
    /// errors that name the key).
    pub fn parse(file: &Path, text: &str) -> hammer_env::Result<Self> {
        let spec: Self = hammer_env::config::parse(file, text)?;
        let fail = |key: String, m: String| hammer_env::Error::config(file, key.as_str(), m);
        if spec.parameter.is_empty() {
            return Err(fail(
                "parameter".into(),
                "expected at least one [[parameter]]".into(),
            ));
        }
        for (i, p) in spec.parameter.iter().enumerate() {
            if !(p.lower.is_finite() && p.upper.is_finite() && p.lower < p.upper) {
                return Err(fail(
                    format!("parameter[{i}].lower"),
                    format!(
                        "expected finite bounds lower < upper, found [{}, {}]",
                        p.lower, p.upper
                    ),
                ));
            }
            if p.log && p.lower <= 0.0 {
                return Err(fail(
                    format!("parameter[{i}].lower"),
                    format!(
                        "expected positive bounds with log = true, found {}",
                        p.lower
                    ),
                ));
            }
            if !(p.key_offsets.is_empty() || p.key_offsets.len() == p.keys.len())
                || p.key_offsets.iter().any(|o| !o.is_finite())
            {
                return Err(fail(
                    format!("parameter[{i}].key_offsets"),
                    format!(
                        "expected none or one finite offset per key ({}), found {:?}",
                        p.keys.len(),
                        p.key_offsets
                    ),
                ));
            }
            if p.keys.is_empty() {
                return Err(fail(
                    format!("parameter[{i}].keys"),
                    "expected at least one key".into(),
                ));
            }
            for k in &p.keys {
                KeyPath::parse(k).map_err(|m| fail(format!("parameter[{i}].keys"), m))?;
            }
        }
        if !spec.target.iter().any(|t| t.fit) && spec.log.is_empty() {
            return Err(fail(
                "target".into(),
                "expected at least one fitted [[target]] or a [[log]]".into(),
            ));
        }
        for (i, l) in spec.log.iter().enumerate() {
            if l.signals.is_empty()
                || l.joints.is_empty()
                || l.joints.iter().any(|j| !(1..=7).contains(j))
            {
                return Err(fail(
                    format!("log[{i}].joints"),
                    format!(
                        "expected at least one signal and joints in 1..=7, found {:?} and {:?}",
                        l.signals, l.joints
                    ),
                ));
            }
            let [a, b] = l.window_s;
            if !(a.is_finite()
                && b.is_finite()
                && a < b
                && l.weight.is_finite()
                && l.weight >= 0.0
                && l.noise.is_finite()
                && l.noise > 0.0)
            {
                return Err(fail(
                    format!("log[{i}].window_s"),
                    format!(
                        "expected a finite window_s = [from, to] with from < to (s), a \
                         non-negative weight and a positive noise, found {:?}, {} and {}",
                        l.window_s, l.weight, l.noise
                    ),
                ));
            }
        }
        for (i, t) in spec.target.iter().enumerate() {
            if t.quantity == Quantity::Tau && !matches!(t.joint, Some(1..=7)) {
                return Err(fail(
                    format!("target[{i}].joint"),
                    format!(
                        "expected a joint 1..=7 for quantity = \"tau\", found {:?}",
                        t.joint
                    ),
                ));
            }
            if !(t.value.is_finite() && t.value > 0.0 && t.weight.is_finite() && t.weight >= 0.0) {
                return Err(fail(
                    format!("target[{i}].value"),
                    format!(
                        "expected a positive value and a non-negative weight, found {} and {}",
                        t.value, t.weight
                    ),
                ));
            }
        }
        if spec.search.budget == 0
            || spec.search.trials == 0
            || spec.search.sigma.is_nan()
            || spec.search.sigma <= 0.0
        {
            return Err(fail(
                "search".into(),
                "expected budget > 0, trials > 0 and sigma > 0".into(),
            ));
        }
        Ok(spec)
    }

    /// The parameter values at the normalized point `u` (each in `[0, 1]`).
    pub fn values(&self, u: &[f64]) -> Vec<f64> {
        self.parameter
            .iter()
            .zip(u)
            .map(|(p, &u)| {
                if p.log {
                    (p.lower.ln() + u * (p.upper.ln() - p.lower.ln())).exp()
                } else {
                    p.lower + u * (p.upper - p.lower)
                }
            })
            .collect()
    }

    /// The normalized point of the parameter values `v`.
    pub fn normalized(&self, v: &[f64]) -> Vec<f64> {
        self.parameter
            .iter()
            .zip(v)
            .map(|(p, &v)| {
                let u = if p.log {
                    (v.ln() - p.lower.ln()) / (p.upper.ln() - p.lower.ln())
                } else {
                    (v - p.lower) / (p.upper - p.lower)
                };
                u.clamp(0.0, 1.0)
            })
            .collect()
    }
}
