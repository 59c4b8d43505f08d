//! `calibrate()`: `hammer calibrate` (CMA-ES over config keys against experiment figures) through
//! the same Rust API ([`hammer_optimize::calibrate::calibrate`]), returning its report.

use std::path::PathBuf;

use hammer_optimize::calibrate::{self as cal, CalibrateRequest, CalibrationSpec};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;

use crate::errors::{Failure, catch};
use crate::tune::optimize_err;

/// Fits config keys to target figures of the experiments (system identification).
///
/// The same run as ``hammer calibrate FILE``: the calibration file declares the parameters (any
/// config key, ``FILE:dotted.key[index]``, with bounds), the targets (per-controller peaks of a
/// joint over the reaction window or all of M2 and M3, the peak force, ratios between
/// controllers; ``fit = false`` to predict only), logged strikes to fit by a trace error
/// (``[[log]]``: the CSV a libfranka user records at 1 kHz; relative paths from the file's
/// directory) and the search (seed, budget, trials, sigma).
/// CMA-ES minimises the weighted squared relative errors; the report gives each target's fit,
/// each parameter with its standard error from the sensitivities and whether the data identify
/// it. Seeded: the same arguments give the same report (all but ``wall_s``). Releases the GIL.
///
/// Args:
///     file: the calibration file (``configs/calibration/paper.toml`` is the paper's).
///     config_dir: directory whose ``*.toml`` files replace the embedded defaults (the base the
///         parameters edit).
///     budget: evaluations at most (None: the file's ``[search].budget``).
///     out: output directory for report.json, config/ (the whole fitted model, for
///         ``config_dir``) and cmaes_state.json, written after every generation (None: nothing
///         is written).
///     resume: continue from ``out/cmaes_state.json`` (refused if it was started from another
///         calibration file).
///
/// Returns:
///     dict: the report (``objective``, ``evaluations``, ``wall_s``, ``parameters``,
///     ``targets``, ``logs``, ``sensitivity``), as report.json.
///
/// Raises:
///     FileNotFoundError: the file, or config_dir, does not exist.
///     ConfigError: the calibration file, a config file or a log is malformed (file and key, or
///         line and column, named).
///     ValueError: a budget of 0.
///     SimulationError: the search could not run (e.g. an unwritable out).
#[pyfunction]
#[pyo3(signature = (file, config_dir = None, budget = None, out = None, resume = false))]
pub fn calibrate<'py>(
    py: Python<'py>,
    file: PathBuf,
    config_dir: Option<PathBuf>,
    budget: Option<usize>,
    out: Option<PathBuf>,
    resume: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if budget == Some(0) {
        return Err(PyValueError::new_err(
            "budget: expected at least 1 evaluation",
        ));
    }
    let source = crate::options::config_source(config_dir)?;
    let spec_text = hammer_env::input::read_to_string(&file, hammer_env::input::InputKind::Config)
        .map_err(|e| match e {
            hammer_env::Error::Io { path, source } => {
                PyFileNotFoundError::new_err(format!("file: {}: {source}", path.display()))
            }
            e => crate::errors::to_pyerr(e),
        })?;
    // Checked here first, so that a malformed file is a ConfigError naming file and key.
    catch(|| CalibrationSpec::parse(&file, &spec_text).map(|_| ())).map_err(PyErr::from)?;
    let _lock = crate::options::lock_out(out.as_deref())?;
    let req = CalibrateRequest {
        source,
        spec_text,
        spec_file: file,
        budget,
        out,
        resume,
    };
    let text = py
        .detach(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                cal::calibrate(&req, |_| {}).map(|o| o.report.to_string())
            }))
        })
        .map_err(|_| PyErr::from(Failure::Panic("in calibrate".into())))?
        .map_err(optimize_err)?;
    py.import("json")?.call_method1("loads", (text,))
}
