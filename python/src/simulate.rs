//! `simulate()`: the simple PD strike of `hammer simulate`, returning its summary.

use std::path::{Path, PathBuf};
use std::time::Instant;

use hammer_env::Error;
use hammer_env::config::ConfigFile;
use hammer_env::config::ConfigSource;
use hammer_env::metrics::StrikeMetrics;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::strike::{self, StrikeParams, StrikePlan};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::catch;

/// Loads the configs, plans and runs the strike; returns the figures and the wall time (s).
fn run(source: &ConfigSource, fine_dt: Option<f64>) -> hammer_env::Result<(StrikeMetrics, f64)> {
    let mut cfg = SimConfig::load(source)?;
    if let Some(dt) = fine_dt {
        cfg.sim.stepping.fine_dt = dt;
        cfg.sim
            .validate(Path::new("fine_dt"))
            .map_err(|e| match e {
                // A bad argument, not a bad file: reported as ValueError by `simulate`.
                Error::Config { message, .. } => Error::InvalidArgument {
                    what: "fine_dt".into(),
                    message,
                },
                other => other,
            })?;
    }
    let params = StrikeParams::load(source)?;
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &params)?;
    let mut sim = Sim::new(cfg)?;
    let start = Instant::now();
    let m = strike::run_pd_strike(&mut sim, &plan, params.t_end, None)?;
    Ok((m, start.elapsed().as_secs_f64()))
}

/// Runs the simple PD strike of `hammer simulate` and returns its summary.
///
/// The FR3 holds the hammer of `hammer.toml` and swings it through the impact posture of
/// `strike.toml` onto the load cell of `loadcell.toml`, under the Table 1 PD gains at 1 kHz
/// through the torque interface of `sim.toml`. Deterministic: the same configs give the same
/// figures (all but `wall_s`). Releases the GIL.
///
/// Args:
///     config_dir: directory whose `*.toml` files replace the embedded defaults file by file
///         (None: the embedded defaults only).
///     fine_dt: the fine physics step around contact (s), overriding `sim.toml`; it must divide
///         the 1 ms control period and not exceed the coarse step.
///
/// Returns:
///     dict with `peak_force_N` (largest load-cell reading, N), `impulse_first_pulse_Ns` (the
///     first load pulse, N s), `impulse_total_Ns` (whole strike, N s), `peak_tau_Nm` (list of 7: per joint the
///     peak of |tau_J - g(q)| from the strike phase on, N m), `contact_time_s` (first reading
///     above 0.5 N, s, or None), `coarse_steps`, `fine_steps`, `contact_steps` (physics steps), `flight_steps`
///     (free-flight steps of the analytic model), `contacts` (the head-plate contacts counted by
///     the head's gap: `touch_s`, `separation_s`, `peak_force_N`), `first_contact` and
///     `first_hit` (per joint `peak_tau_Nm` and `time_s` over the first contact and over the
///     first touch to the next), `wall_s`
///     (wall-clock time of the strike, s) and `contact` (whether the hammer touched the load
///     cell); a strike that never touched it also carries `warning` (as `hammer simulate`'s
///     summary.json does) and warns (UserWarning).
///
/// Raises:
///     FileNotFoundError: config_dir does not exist.
///     ConfigError: a config file is malformed (the message names the file and the key), or
///         config_dir is a regular file, empty or holds a misspelled config file name.
///     ValueError: fine_dt is not a valid step.
///     SimulationError: the strike is infeasible or the simulation diverged.
#[pyfunction]
#[pyo3(signature = (config_dir = None, fine_dt = None))]
pub fn simulate<'py>(
    py: Python<'py>,
    config_dir: Option<PathBuf>,
    fine_dt: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let source = crate::options::config_source(config_dir)?;
    if let Some(dt) = fine_dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "fine_dt: expected a positive step in s, found {dt}"
            )));
        }
    }
    let (m, wall_s) = py
        .detach(|| catch(|| run(&source, fine_dt)))
        .map_err(PyErr::from)?;
    // The CLI's summary.json, key for key (`contact`, and `warning` for a strike that never
    // touched the load cell, which is also a Python warning).
    let summary = hammer_env::trace::summary_json(&m, wall_s);
    if let Some(w) = summary.get("warning").and_then(|w| w.as_str()) {
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyUserWarning>(),
            &std::ffi::CString::new(w).expect("the warning holds no NUL"),
            1,
        )?;
    }
    let d = py
        .import("json")?
        .call_method1("loads", (summary.to_string(),))?
        .cast_into::<PyDict>()?;
    Ok(d)
}
