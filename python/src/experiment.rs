//! `experiment()`: `hammer experiment` / `hammer compare` through the same Rust API
//! ([`hammer_env::experiment::Experiment`]), returning the summary.

use std::path::PathBuf;

use hammer_env::experiment::{Experiment, Variant, ablation_table};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::catch;

/// Runs one of the paper's experiments (or a comparison in its setting) and returns its summary.
///
/// The same run as ``hammer experiment NAME`` (and, with ``controllers``, ``hammer compare``):
/// seeded trials per controller with the experiment's trial-to-trial variation (sensor noise, a
/// small load-cell position error), the same trials for every controller. Releases the GIL.
///
/// Args:
///     name: ``"exp1"``, ``"exp2"``, ``"exp3"`` or the path of an experiment ``.toml``.
///     presets: built-in presets to run, in order (None: the experiment's own); the first is the
///         baseline of the relative changes.
///     controllers: ``controllers.toml``-style files whose presets join (e.g. ``hammer tune``'s
///         ``tuned.toml``, or a learned pulse from ``FR3HammerEnv.export_pulse``).
///     config_dir: directory whose ``*.toml`` files replace the embedded defaults file by file.
///     trials: trials per controller (None: the experiment file's).
///     seed: base seed (None: the experiment file's).
///     out: directory for ``summary.json``, the per-trial traces and ``figure.svg`` (None:
///         nothing is written); with ``ablate``, also ``ablation.json``.
///     ablate: also rerun with the gears frictionless, joint 7's gear locked, the rate limiter
///         off, the pulse cut at contact and delayed to the actual contact, and the first preset
///         struck at the last one's force (``hammer experiment --ablate``).
///     franka_logs: with ``out``, also write each trial as the CSV a libfranka user logs at 1 kHz
///         (``franka_<preset>_<k>.csv``), the input of ``calibrate``'s ``[[log]]`` targets.
///
/// Returns:
///     dict: ``summary.json``'s content: ``experiment``, ``trials``, ``seed``, and per controller
///     ``peak_tau_Nm`` (``mean``, ``std``: 7 peaks of ``|tau_J - g|`` from the first contact
///     for 50 ms, N m: the documented window of every reported peak), ``peak_tau_strike_Nm``
///     (the same over M2 and M3), ``peak_tau_ext_Nm``,
///     ``peak_force_N``, ``impulse_Ns``, ``switch_delay_ms``, ``contact_after_T_h_ms``; plus
///     ``table``, the text ``hammer experiment`` prints. With ``ablate``: ``ablations``
///     (``ablation.json``'s rows: per variant the first and last presets' joint-7 and joint-4
///     peaks, forces, impulses and their changes) and ``ablation_table`` (its text).
///
/// Raises:
///     ValueError: an unknown preset, ``trials = 0``.
///     FileNotFoundError: config_dir is not a directory, a controllers file does not exist.
///     ConfigError: a config or controllers file is malformed (file and key in the message).
///     SimulationError: the plan is infeasible or a simulation diverged.
#[pyfunction]
#[pyo3(signature = (name = "exp2", presets = None, controllers = None, config_dir = None, trials = None, seed = None, out = None, ablate = false, franka_logs = false))]
#[allow(clippy::too_many_arguments)] // keyword arguments of one Python function
pub fn experiment<'py>(
    py: Python<'py>,
    name: &str,
    presets: Option<Vec<String>>,
    controllers: Option<Vec<PathBuf>>,
    config_dir: Option<PathBuf>,
    trials: Option<usize>,
    seed: Option<u64>,
    out: Option<PathBuf>,
    ablate: bool,
    franka_logs: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if trials == Some(0) {
        return Err(PyValueError::new_err(
            "trials: expected at least 1 trial per controller, found 0",
        ));
    }
    let source = crate::options::config_source(config_dir)?;
    let _lock = crate::options::lock_out(out.as_deref())?;
    let (presets, controllers) = (presets.unwrap_or_default(), controllers.unwrap_or_default());
    let text = py.detach(|| {
        catch(|| {
            let mut exp =
                Experiment::load(&source, name)?.with_presets(&source, &presets, &controllers)?;
            if let Some(n) = trials {
                exp.spec.trials = n;
            }
            let seed = seed.unwrap_or(exp.spec.seed);
            let cmp = exp.run(seed, &Variant::nominal(), out.is_some(), &mut |_, _| {})?;
            if let Some(dir) = &out {
                cmp.write(dir, &exp.plan.timing)?;
                if franka_logs {
                    hammer_env::franka_log::write_comparison_logs(&cmp, dir)?;
                }
            }
            let mut summary = cmp.summary_json();
            summary["table"] = cmp.table().into();
            if ablate {
                let runs = exp.ablate(seed, cmp, &mut |_, _, _| {})?;
                let (table, json) = ablation_table(&runs);
                if let Some(dir) = &out {
                    hammer_env::trace::write_json(&dir.join("ablation.json"), &json)?;
                }
                summary["ablations"] = json["ablations"].clone();
                summary["ablation_table"] = table.into();
            }
            Ok(summary.to_string())
        })
    })?;
    py.import("json")?.call_method1("loads", (text,))
}
