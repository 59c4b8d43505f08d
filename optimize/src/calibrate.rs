//! `hammer calibrate`: system identification of any config keys against target figures of the
//! experiments (per-controller peaks of chosen joints over a named window, the peak force, ratios
//! between controllers), by the project's CMA-ES.
//!
//! A calibration file (`configs/calibration/paper.toml` is the paper's) declares
//! - `[[parameter]]`s: one or more config keys (`FILE:dotted.key[index]`, any file of a config
//!   directory, the experiment files included) set to, or offset by, one value within bounds,
//!   searched in `[0, 1]` (log-scaled between the bounds if `log = true`);
//! - `[[target]]`s: an experiment, a controller, a quantity (`tau` of a joint over a window, or
//!   `force`), the paper's value, optionally as a ratio to another controller's, a weight, and
//!   whether it is fitted (`fit = false`: predicted and reported beside the fit);
//! - `[[log]]`s: logged strikes (the CSV a libfranka user records at 1 kHz,
//!   [`hammer_env::franka_log`]), each with the experiment and controller that struck it, the
//!   compared signals and joints and a window about the first contact: fitted by a trace error;
//! - `[search]`: seed, evaluation budget, trials per controller, initial step size.
//!
//! The objective is the weighted sum of squared relative errors of the fitted targets, plus per
//! log its weight times the mean squared error of the compared samples, each normalized by the
//! largest logged magnitude of its signal and joint in the window. A log is compared with the
//! experiment's trial simulated without trial variation (no sensor noise, the plate where
//! planned), aligned at the first contact: the first tick whose logged force exceeds 0.5 N, or,
//! without a force column, the first whose joint-7 `tau_ext_hat_filtered` passes the
//! controller's trigger (as M3's switch sees it); the simulation is aligned by the same rule. After the
//! search, the sensitivities of the relative errors to each parameter (central differences in the
//! normalized coordinates) give each parameter's standard error for an assumed 5 % uncertainty of
//! the target figures; a parameter whose error exceeds a tenth of its range, or that ends on a
//! bound, is reported as **not identified** by the data. With an output directory, every
//! generation writes the best-so-far report (`report.json`, `"partial": true`), the fitted
//! config files (`config/`) and the optimizer state (`cmaes_state.json`) atomically; `resume`
//! continues from the state if it was started from the same calibration file.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use hammer_env::config::ConfigSource;
use hammer_env::experiment::{Experiment, PresetStats, Variant};
use hammer_env::franka_log::{FrankaLog, PERIOD_S, Signal};
use hammer_env::sim::PULSE_THRESHOLD_N;
use hammer_env::trace::{write_atomic, write_json};
use hammer_env::trial::{Trial, Variation};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::cmaes::{Bounds, CmaEs, Options, Progress, Snapshot};
use crate::error::Error;

/// Assumed relative uncertainty of a target figure, for the standard errors.
pub const TARGET_UNCERTAINTY: f64 = 0.05;
/// A parameter is identified if its standard error is below this fraction of its range.
pub const IDENTIFIED_FRACTION: f64 = 0.1;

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

/// `FILE:a.b[2].c`: a file and the path to a number in it.
#[derive(Clone, Debug, PartialEq)]
struct KeyPath {
    file: String,
    path: Vec<(String, Option<usize>)>,
}

impl KeyPath {
    fn parse(key: &str) -> Result<Self, String> {
        let (file, rest) = key
            .split_once(':')
            .ok_or_else(|| format!("expected FILE:dotted.key, found {key:?}"))?;
        let mut path = Vec::new();
        for seg in rest.split('.') {
            let (name, index) = match seg.split_once('[') {
                Some((n, i)) => {
                    let i = i
                        .strip_suffix(']')
                        .and_then(|i| i.parse::<usize>().ok())
                        .ok_or_else(|| format!("expected name[index] in {key:?}, found {seg:?}"))?;
                    (n, Some(i))
                }
                None => (seg, None),
            };
            if name.is_empty() {
                return Err(format!("empty key segment in {key:?}"));
            }
            path.push((name.to_string(), index));
        }
        Ok(Self {
            file: file.to_string(),
            path,
        })
    }

    /// Sets (or offsets) the number at the path of `doc`, creating a missing last key.
    fn apply(&self, doc: &mut toml::Value, value: f64, mode: Mode) -> Result<(), String> {
        let mut cur = doc;
        let n = self.path.len();
        for (k, (name, index)) in self.path.iter().enumerate() {
            let table = cur
                .as_table_mut()
                .ok_or_else(|| format!("{}: {name} is not in a table", self.file))?;
            let last = k + 1 == n && index.is_none();
            if last && mode == Mode::Set {
                table.insert(name.clone(), toml::Value::Float(value));
                return Ok(());
            }
            cur = table
                .get_mut(name)
                .ok_or_else(|| format!("{}: no key {name}", self.file))?;
            if let Some(i) = index {
                let len = cur.as_array().map_or(0, Vec::len);
                cur = cur
                    .as_array_mut()
                    .and_then(|a| a.get_mut(*i))
                    .ok_or_else(|| {
                        format!("{}: {name}[{i}] out of range (length {len})", self.file)
                    })?;
            }
        }
        let base = match cur {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => return Err(format!("{}: expected a number, found {other}", self.file)),
        };
        *cur = toml::Value::Float(match mode {
            Mode::Set => value,
            Mode::Offset => base + value,
        });
        Ok(())
    }
}

/// The config files of `base` with the parameters at `values`: (file name, text) per edited file.
pub fn edited_files(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
) -> Result<BTreeMap<String, String>, Error> {
    let mut docs: BTreeMap<String, toml::Value> = BTreeMap::new();
    for (p, &v) in spec.parameter.iter().zip(values) {
        for (i, key) in p.keys.iter().enumerate() {
            let v = v + p.key_offsets.get(i).copied().unwrap_or(0.0);
            let kp = KeyPath::parse(key).map_err(|m| hammer_env::Error::InvalidArgument {
                what: format!("parameter {:?}: key {key:?}", p.name),
                message: m,
            })?;
            if !docs.contains_key(&kp.file) {
                let (label, text) = base.read(&kp.file)?;
                let doc: toml::Value = hammer_env::config::parse(&label, &text)?;
                docs.insert(kp.file.clone(), doc);
            }
            let doc = docs.get_mut(&kp.file).expect("inserted");
            kp.apply(doc, v, p.mode)
                .map_err(|m| hammer_env::Error::InvalidArgument {
                    what: format!("parameter {:?}", p.name),
                    message: m,
                })?;
        }
    }
    Ok(docs
        .into_iter()
        .map(|(f, d)| (f, toml::to_string(&d).expect("TOML values serialize")))
        .collect())
}

/// The source `base` with the parameters at `values`.
pub fn source_at(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
) -> Result<ConfigSource, Error> {
    let mut s = base.clone();
    for (f, t) in edited_files(spec, base, values)? {
        s = s.with_text(&f, t);
    }
    Ok(s)
}

/// Every target's model figure at `values` (NaN where a preset had no contact), or the error
/// that made the setup fail (an infeasible posture, a diverged strike). With `fitted_only`, the
/// predictions are not run (NaN): the search needs only the fitted targets' experiments.
pub fn figures(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
    fitted_only: bool,
) -> Result<Vec<f64>, Error> {
    let source = source_at(spec, base, values)?;
    let wanted = |t: &TargetFigure| t.fit || !fitted_only;
    let mut by_exp: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for t in spec.target.iter().filter(|t| wanted(t)) {
        let names = by_exp.entry(t.experiment.as_str()).or_default();
        for c in std::iter::once(&t.controller).chain(t.relative_to.iter()) {
            if !names.contains(c) {
                names.push(c.clone());
            }
        }
    }
    let mut stats: BTreeMap<(&str, String), PresetStats> = BTreeMap::new();
    for (exp, names) in &by_exp {
        let mut e = Experiment::load(&source, exp)?.with_presets(&source, names, &[])?;
        e.spec.trials = spec.search.trials;
        let seed = e.spec.seed;
        let run = e.run(seed, &Variant::nominal(), false, &mut |_, _| {})?;
        for (name, s) in run.stats() {
            stats.insert((exp, name), s);
        }
    }
    let figure = |t: &TargetFigure, controller: &str| -> f64 {
        let s = &stats[&(t.experiment.as_str(), controller.to_string())];
        match t.quantity {
            Quantity::Force => s.force.0,
            Quantity::Tau => {
                let j = t.joint.unwrap_or(7) - 1;
                match t.window {
                    Window::Reaction => s.reaction_mean[j],
                    Window::Strike => s.tau_mean[j],
                }
            }
        }
    };
    Ok(spec
        .target
        .iter()
        .map(|t| {
            if !wanted(t) {
                return f64::NAN;
            }
            let f = figure(t, &t.controller);
            match &t.relative_to {
                Some(r) => f / figure(t, r),
                None => f,
            }
        })
        .collect())
}

/// The weighted relative errors `sqrt(w) (model / target - 1)` of the fitted targets.
fn residuals(spec: &CalibrationSpec, figures: &[f64]) -> Vec<f64> {
    spec.target
        .iter()
        .zip(figures)
        .filter(|(t, _)| t.fit)
        .map(|(t, &f)| t.weight.sqrt() * (f / t.value - 1.0))
        .collect()
}

/// The logs of `spec`, read (a relative path from `spec_dir`) and checked against their
/// targets on `base`: the compared columns present, the first contact found (by the rule of the
/// module's doc, with the controller's trigger of `base`) and the window inside the log.
pub fn load_logs(
    spec: &CalibrationSpec,
    spec_dir: &Path,
    base: &ConfigSource,
) -> Result<Vec<FrankaLog>, Error> {
    let presets = hammer_env::controller::load_presets(base)?;
    spec.log
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let path = if l.file.is_absolute() {
                l.file.clone()
            } else {
                spec_dir.join(&l.file)
            };
            let log = FrankaLog::read(&path)?;
            let bad = |key: &str, m: String| Error::from(hammer_env::Error::config(&path, key, m));
            if l.signals.contains(&Signal::Force) && log.force.is_none() {
                return Err(bad(
                    "column force",
                    format!(
                        "log[{i}] ({:?}) compares the force: expected a force column",
                        l.name
                    ),
                ));
            }
            let trigger = presets
                .get(&l.controller)
                .map(|p| p.trigger_nm)
                .ok_or_else(|| {
                    bad(
                        "controller",
                        format!(
                            "log[{i}]: no preset named {:?} in the configs",
                            l.controller
                        ),
                    )
                })?;
            let Some(c) = contact_tick(&log, log.force.is_some(), trigger) else {
                return Err(bad(
                    "<rows>",
                    format!(
                        "found no contact to align on: no force above {PULSE_THRESHOLD_N} N, or \
                         (without a force column) no |tau_ext_hat_filtered7| above the trigger \
                         {trigger} N m"
                    ),
                ));
            };
            let (from, to) = window_ticks(l);
            if (c as i64 + from) < 0 || (c as i64 + to) >= log.len() as i64 {
                return Err(bad(
                    "<rows>",
                    format!(
                        "log[{i}].window_s {:?} about the contact at {} s reaches outside the \
                         log ({} s to {} s)",
                        l.window_s,
                        log.time[c],
                        log.time[0],
                        log.time[log.len() - 1]
                    ),
                ));
            }
            Ok(log)
        })
        .collect()
}

/// The first contact tick of a log: by the force if `by_force`, else by the joint-7 trigger.
fn contact_tick(log: &FrankaLog, by_force: bool, trigger_nm: f64) -> Option<usize> {
    if by_force {
        log.first_contact(PULSE_THRESHOLD_N)
    } else {
        log.first_trigger(trigger_nm)
    }
}

/// The compared (signal, joint) pairs of a log, in residual order (the force once).
fn log_pairs(l: &LogTarget) -> Vec<(Signal, usize)> {
    l.signals
        .iter()
        .flat_map(|&s| {
            let joints: &[usize] = if s == Signal::Force { &[7] } else { &l.joints };
            joints.iter().map(move |&j| (s, j))
        })
        .collect()
}

/// The number of compared samples of a log (its residuals).
fn log_samples(l: &LogTarget) -> usize {
    let (from, to) = window_ticks(l);
    log_pairs(l).len() * (to - from + 1) as usize
}

/// The window's first and last tick about the contact.
fn window_ticks(l: &LogTarget) -> (i64, i64) {
    let t = |s: f64| (s / PERIOD_S).round() as i64;
    (t(l.window_s[0]), t(l.window_s[1]))
}

/// The simulated counterpart of log target `l` on `source`: the experiment's trial with its
/// preset, without trial variation, as a log, run until the log's window has passed the first
/// contact (or to the trial's end); and the preset's trigger (N m).
pub fn simulate_log(source: &ConfigSource, l: &LogTarget) -> Result<(FrankaLog, f64), Error> {
    let mut e = Experiment::load(source, &l.experiment)?.with_presets(
        source,
        std::slice::from_ref(&l.controller),
        &[],
    )?;
    e.spec.variation = Variation {
        q_noise_rad: 0.0,
        qd_noise_rad_s: 0.0,
        target_error_m: 0.0,
    };
    let preset = e.presets[0].clone();
    let exp = e.for_preset(&preset)?;
    let mut trial = Trial::new(
        exp.sim.clone(),
        &exp.plan,
        &exp.spec.variation,
        preset.clone(),
        e.spec.seed,
        true,
    )?;
    // Both alignment rules (force, trigger) fire within a few ticks of the first contact.
    let tail = l.window_s[1].max(0.0) + 0.01;
    let mut contact = None;
    while !trial.is_done() {
        let row = trial.step(0.0)?;
        if contact.is_none() && row.out.force_peak > PULSE_THRESHOLD_N {
            contact = Some(row.t);
        }
        if contact.is_some_and(|c| row.t > c + tail) {
            break;
        }
    }
    Ok((
        FrankaLog::from_rows(&trial.finish().rows),
        preset.trigger_nm,
    ))
}

/// One log's residuals `sqrt(w / N) (sim - logged) / scale` over its compared samples (appended
/// to `out`; NaN where the simulation has no contact or ends early) and their RMS normalized
/// error.
fn log_residuals(
    l: &LogTarget,
    logged: &FrankaLog,
    sim: &FrankaLog,
    trigger_nm: f64,
    out: &mut Vec<f64>,
) -> f64 {
    let by_force = logged.force.is_some();
    let cl = contact_tick(logged, by_force, trigger_nm).expect("checked by load_logs") as i64;
    let cs = contact_tick(sim, by_force, trigger_nm).map(|c| c as i64);
    let (from, to) = window_ticks(l);
    let n = log_samples(l) as f64;
    let w = (l.weight / n).sqrt();
    let mut sum = 0.0;
    for (s, j) in log_pairs(l) {
        let logged_at = |off: i64| logged.value(s, j, (cl + off) as usize).expect("checked");
        let scale = (from..=to).map(|o| logged_at(o).abs()).fold(1e-9, f64::max);
        for off in from..=to {
            let sim_at = cs
                .map(|c| c + off)
                .filter(|&k| k >= 0 && (k as usize) < sim.len())
                .and_then(|k| sim.value(s, j, k as usize))
                .unwrap_or(f64::NAN);
            let e = (sim_at - logged_at(off)) / scale;
            sum += e * e;
            out.push(w * e);
        }
    }
    (sum / n).sqrt()
}

/// The model at one point: every target's figure ([`figures`]), the residuals of the fitted
/// targets and the logs, and each log's RMS normalized error.
struct Evaluation {
    figures: Vec<f64>,
    residuals: Vec<f64>,
    log_rms: Vec<f64>,
}

fn evaluate(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
    logs: &[FrankaLog],
    fitted_only: bool,
) -> Result<Evaluation, Error> {
    let figures = figures(spec, base, values, fitted_only)?;
    let mut residuals = residuals(spec, &figures);
    let mut log_rms = Vec::with_capacity(logs.len());
    if !logs.is_empty() {
        let source = source_at(spec, base, values)?;
        for (l, logged) in spec.log.iter().zip(logs) {
            let (sim, trigger) = simulate_log(&source, l)?;
            log_rms.push(log_residuals(l, logged, &sim, trigger, &mut residuals));
        }
    }
    Ok(Evaluation {
        figures,
        residuals,
        log_rms,
    })
}

/// The objective: the sum of squared residuals (`+inf` for a failed setup or a missing figure).
fn objective(e: &Result<Evaluation, Error>) -> f64 {
    match e {
        Ok(e) => {
            let v: f64 = e.residuals.iter().map(|r| r * r).sum();
            if v.is_finite() { v } else { f64::INFINITY }
        }
        Err(_) => f64::INFINITY,
    }
}

/// What to calibrate.
#[derive(Clone, Debug)]
pub struct CalibrateRequest {
    /// The base configs (embedded defaults or a directory).
    pub source: ConfigSource,
    /// The calibration file's text and where it came from.
    pub spec_text: String,
    /// Its path (for errors and the report).
    pub spec_file: PathBuf,
    /// Evaluation budget, overriding `[search]`.
    pub budget: Option<usize>,
    /// Output directory (`report.json`, `config/`, `cmaes_state.json`); `None`: nothing written.
    pub out: Option<PathBuf>,
    /// Continue from `out/cmaes_state.json`.
    pub resume: bool,
}

/// The resume file: the optimizer's snapshot and what it was started with.
#[derive(Serialize, Deserialize)]
struct State {
    spec: String,
    snapshot: Snapshot,
}

/// A finished (or interrupted) calibration.
#[derive(Clone, Debug)]
pub struct CalibrateOutcome {
    /// `report.json`.
    pub report: Value,
    /// The fitted parameter values, in the file's order.
    pub values: Vec<f64>,
    /// The fitted config files (name, text).
    pub files: BTreeMap<String, String>,
}

/// Runs a calibration; `progress` after every generation.
pub fn calibrate(
    req: &CalibrateRequest,
    mut progress: impl FnMut(&Progress<'_>),
) -> Result<CalibrateOutcome, Error> {
    let start = Instant::now();
    let mut spec = CalibrationSpec::parse(&req.spec_file, &req.spec_text)?;
    if let Some(b) = req.budget {
        spec.search.budget = b;
    }
    let spec_dir = req.spec_file.parent().unwrap_or(Path::new("."));
    let logs = load_logs(&spec, spec_dir, &req.source)?;
    let n = spec.parameter.len();
    // The search starts at the center of the normalized box, whatever the base configs hold.
    let x0 = vec![0.5; n];
    let options = Options {
        seed: spec.search.seed,
        bounds: Some(Bounds::uniform(n, 0.0, 1.0)),
        max_fevals: Some(spec.search.budget),
        ..Options::default()
    };
    let state_path = req.out.as_ref().map(|d| d.join("cmaes_state.json"));
    let mut es = match (&state_path, req.resume) {
        (Some(p), true) if p.exists() => {
            let text = std::fs::read_to_string(p).map_err(|e| hammer_env::Error::io(p, e))?;
            let state: State = serde_json::from_str(&text).map_err(|e| {
                Error::from(hammer_env::Error::config(
                    p,
                    "<root>",
                    format!("not a calibration state: {e}"),
                ))
            })?;
            if state.spec != req.spec_text {
                return Err(Error::from(hammer_env::Error::config(
                    p,
                    "spec",
                    "the state was started from another calibration file: refusing to resume; \
                     remove it or use another --out",
                )));
            }
            CmaEs::from_snapshot(state.snapshot, Some(&options)).map_err(|e| {
                Error::from(hammer_env::Error::config(
                    p,
                    "snapshot",
                    format!("cannot resume: {e}; remove it or use another --out"),
                ))
            })?
        }
        _ => CmaEs::new(&x0, spec.search.sigma, &options)?,
    };
    if let Some(dir) = &req.out {
        std::fs::create_dir_all(dir).map_err(|e| hammer_env::Error::io(dir, e))?;
    }
    let mut write_error = None;
    let f = |u: &[f64]| objective(&evaluate(&spec, &req.source, &spec.values(u), &logs, true));
    es.run(f, |p| {
        progress(p);
        if let (Some(dir), Some(sp)) = (&req.out, &state_path) {
            let state = State {
                spec: req.spec_text.clone(),
                snapshot: p.optimizer.snapshot(),
            };
            let text = serde_json::to_string(&state).expect("state serializes");
            let values = spec.values(p.best_x);
            let r = write_atomic(sp, text.as_bytes())
                .map_err(Error::from)
                .and_then(|()| write_config(dir, &spec, &req.source, &values))
                .and_then(|()| {
                    write_json(
                        &dir.join("report.json"),
                        &json!({"partial": true, "evaluations": p.evaluations,
                                "best_objective": p.best_f,
                                "values": named(&spec, &values)}),
                    )
                    .map_err(Error::from)
                });
            if let Err(e) = r {
                write_error = Some(e);
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    })?;
    if let Some(e) = write_error {
        return Err(e);
    }
    let best = es.best_x().to_vec();
    let values = spec.values(&best);
    let report = report(
        &spec,
        &req.source,
        &logs,
        &best,
        es.evaluations(),
        start.elapsed().as_secs_f64(),
    )?;
    let files = edited_files(&spec, &req.source, &values)?;
    if let Some(dir) = &req.out {
        write_config(dir, &spec, &req.source, &values)?;
        write_json(&dir.join("report.json"), &report)?;
    }
    Ok(CalibrateOutcome {
        report,
        values,
        files,
    })
}

fn named(spec: &CalibrationSpec, values: &[f64]) -> Value {
    spec.parameter
        .iter()
        .zip(values)
        .map(|(p, v)| (p.name.clone(), json!(v)))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// Writes the fitted configs into `dir/config/`: every config file of `base`, the edited ones
/// with the fitted values, so that the directory is the whole fitted model whatever `base` was.
fn write_config(
    dir: &Path,
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
) -> Result<(), Error> {
    let edited = edited_files(spec, base, values)?;
    for name in hammer_env::config::file_names() {
        let text = match edited.get(name) {
            Some(t) => format!(
                "# Written by `hammer calibrate` (report.json beside this directory): the base\n\
                 # config with the fitted parameters.\n{t}"
            ),
            None => base.read(name)?.1,
        };
        write_atomic(&dir.join("config").join(name), text.as_bytes())?;
    }
    Ok(())
}

/// The report at the normalized point `best`: each target's fit, each parameter with its
/// standard error and whether the data identify it, and the sensitivity matrix.
pub fn report(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    logs: &[FrankaLog],
    best: &[f64],
    evaluations: usize,
    wall_s: f64,
) -> Result<Value, Error> {
    let values = spec.values(best);
    let at_best = evaluate(spec, base, &values, logs, false)?;
    let (figs, r0) = (&at_best.figures, &at_best.residuals);
    // Central differences of the residuals in the normalized coordinates (one-sided at a bound).
    let h = 0.02;
    let n = spec.parameter.len();
    let mut jac = vec![vec![0.0; n]; r0.len()];
    for j in 0..n {
        let (mut up, mut dn) = (best.to_vec(), best.to_vec());
        up[j] = (best[j] + h).min(1.0);
        dn[j] = (best[j] - h).max(0.0);
        let ru = evaluate(spec, base, &spec.values(&up), logs, true)?.residuals;
        let rd = evaluate(spec, base, &spec.values(&dn), logs, true)?.residuals;
        for (row, (u, d)) in jac.iter_mut().zip(ru.iter().zip(&rd)) {
            row[j] = (u - d) / (up[j] - dn[j]);
        }
    }
    // Each residual's uncertainty: a target's TARGET_UNCERTAINTY; a log sample's noise, scaled
    // as its residual is (so a log's weight cancels).
    let mut sigma = vec![TARGET_UNCERTAINTY; spec.target.iter().filter(|t| t.fit).count()];
    for l in &spec.log {
        let rows = log_samples(l);
        let s = (l.weight / rows as f64).sqrt() * l.noise;
        sigma.extend(std::iter::repeat_n(s, rows));
    }
    let fisher = nalgebra::DMatrix::from_fn(n, n, |a, b| {
        jac.iter()
            .zip(&sigma)
            .filter(|(_, s)| **s > 0.0)
            .map(|(row, s)| row[a] * row[b] / (s * s))
            .sum::<f64>()
    });
    let cov = (fisher + nalgebra::DMatrix::identity(n, n) * 1e-12).try_inverse();
    let params: Vec<Value> = spec
        .parameter
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let se = cov
                .as_ref()
                .map_or(f64::INFINITY, |c| c[(j, j)].max(0.0).sqrt());
            let on_bound = best[j] < 0.01 || best[j] > 0.99;
            let identified = se < IDENTIFIED_FRACTION && !on_bound;
            json!({
                "name": p.name, "keys": p.keys, "value": values[j],
                "lower": p.lower, "upper": p.upper, "log": p.log, "source": p.source,
                "normalized": best[j], "standard_error_normalized": se,
                "on_bound": on_bound, "identified": identified,
            })
        })
        .collect();
    let targets: Vec<Value> = spec
        .target
        .iter()
        .zip(figs)
        .map(|(t, &f)| {
            json!({
                "name": t.name, "experiment": t.experiment, "controller": t.controller,
                "relative_to": t.relative_to, "quantity": t.quantity, "joint": t.joint,
                "window": t.window, "paper": t.value, "model": f,
                "relative_error": f / t.value - 1.0, "fit": t.fit, "note": t.note,
            })
        })
        .collect();
    Ok(json!({
        "partial": false,
        "description": spec.description,
        "objective": r0.iter().map(|r| r * r).sum::<f64>(),
        "evaluations": evaluations,
        "wall_s": wall_s,
        "parameters": params,
        "targets": targets,
        "logs": spec.log.iter().zip(&at_best.log_rms).map(|(l, rms)| json!({
            "name": l.name, "file": l.file, "experiment": l.experiment,
            "controller": l.controller, "signals": l.signals, "joints": l.joints,
            "window_s": l.window_s, "weight": l.weight, "noise": l.noise,
            "samples": log_samples(l), "rms_normalized_error": rms,
        })).collect::<Vec<_>>(),
        "sensitivity": {
            "rows": sensitivity_rows(spec),
            "columns": spec.parameter.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
            "d_relative_error_d_normalized": jac,
            "assumed_target_uncertainty": TARGET_UNCERTAINTY,
            "identified_if_standard_error_below": IDENTIFIED_FRACTION,
        },
    }))
}

/// The names of the residuals, in order: the fitted targets', then per log each compared
/// sample's (`name: signal joint at +ms`).
fn sensitivity_rows(spec: &CalibrationSpec) -> Vec<String> {
    let mut rows: Vec<String> = spec
        .target
        .iter()
        .filter(|t| t.fit)
        .map(|t| t.name.clone())
        .collect();
    for l in &spec.log {
        let (from, to) = window_ticks(l);
        for (s, j) in log_pairs(l) {
            let sig = if s == Signal::Force {
                "force".to_string()
            } else {
                format!("{}{j}", s.name())
            };
            for off in from..=to {
                rows.push(format!("{}: {sig} at {:+} ms", l.name, off));
            }
        }
    }
    rows
}

/// The report as a table for the terminal.
pub fn table(report: &Value) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<34} {:>10} {:>10} {:>8}  fit",
        "target", "paper", "model", "error"
    );
    for t in report["targets"].as_array().into_iter().flatten() {
        let _ = writeln!(
            s,
            "{:<34} {:>10.3} {:>10.3} {:>+7.1}%  {}",
            t["name"].as_str().unwrap_or(""),
            t["paper"].as_f64().unwrap_or(f64::NAN),
            t["model"].as_f64().unwrap_or(f64::NAN),
            100.0 * t["relative_error"].as_f64().unwrap_or(f64::NAN),
            if t["fit"].as_bool() == Some(true) {
                "yes"
            } else {
                "predicted"
            }
        );
    }
    for l in report["logs"].as_array().into_iter().flatten() {
        let rms = l["rms_normalized_error"].as_f64().unwrap_or(f64::NAN);
        let noise = l["noise"].as_f64().unwrap_or(f64::NAN);
        // A trace error above the logs' noise: the search ended in a local minimum or the model
        // cannot match the log; the standard errors below are then local only.
        let warning = if rms > noise {
            format!(
                "  ABOVE the logs' noise ({:.2} %): a local minimum or a model that cannot \
                 match; try another seed or a larger budget",
                100.0 * noise
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{:<34} trace RMS error {:>6.2} % of the logged scale{warning}",
            format!("log {}", l["name"].as_str().unwrap_or("")),
            100.0 * rms
        );
    }
    let _ = writeln!(
        s,
        "\n{:<34} {:>12} {:>24}  {:>8} identified",
        "parameter", "value", "bounds", "s.e."
    );
    for p in report["parameters"].as_array().into_iter().flatten() {
        let _ = writeln!(
            s,
            "{:<34} {:>12.5} [{:>10.4}, {:>10.4}]  {:>8.3} {}{}",
            p["name"].as_str().unwrap_or(""),
            p["value"].as_f64().unwrap_or(f64::NAN),
            p["lower"].as_f64().unwrap_or(f64::NAN),
            p["upper"].as_f64().unwrap_or(f64::NAN),
            p["standard_error_normalized"].as_f64().unwrap_or(f64::NAN),
            if p["identified"].as_bool() == Some(true) {
                "yes"
            } else {
                "NO"
            },
            if p["on_bound"].as_bool() == Some(true) {
                " (on a bound)"
            } else {
                ""
            },
        );
    }
    s
}
