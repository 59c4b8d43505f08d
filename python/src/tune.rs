//! `tune()`: `hammer tune` (CMA-ES, then the QP refinement of a free-form pulse) through the same
//! Rust API ([`hammer_optimize::session::run`]), returning its report.

use std::collections::BTreeMap;
use std::path::PathBuf;

use hammer_optimize::objective::{Problem, Target};
use hammer_optimize::population::Population;
use hammer_optimize::session::{self, TuneRequest};
use hammer_optimize::settings::TuneConfig;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::{Failure, HammerError, SimulationError, catch};

/// The one mapping of the optimizer's errors: bad arguments are `ValueError`, the rest
/// `SimulationError` (a simulator failure) or `HammerError`.
pub(crate) fn optimize_err(e: hammer_optimize::Error) -> PyErr {
    use hammer_optimize::Error as E;
    match e {
        E::InvalidParameter { .. } | E::DimensionMismatch { .. } => {
            PyValueError::new_err(e.to_string())
        }
        // The simulator's own error maps as everywhere else (ConfigError, ValueError, ...).
        E::Env(e) => crate::errors::to_pyerr(e),
        E::Infeasible(_) | E::Qp(_) => SimulationError::new_err(e.to_string()),
        other => HammerError::new_err(other.to_string()),
    }
}

/// What a tuning run is built from: the configs (with the overrides), the target and the
/// joints' weights, from `tune()`'s and `TuneObjective`'s keyword arguments (checked here, in
/// one place, so a remote worker's problem is the caller's).
struct Parts {
    source: hammer_env::config::ConfigSource,
    config: TuneConfig,
    target: Target,
    weights: [f64; 7],
}

#[allow(clippy::too_many_arguments)] // keyword arguments of one Python function
fn parts(
    py: Python<'_>,
    target_force: Option<f64>,
    target_impulse: Option<f64>,
    budget: Option<usize>,
    seed: Option<u64>,
    joints: Option<BTreeMap<usize, f64>>,
    config_dir: Option<PathBuf>,
    refine_iterations: Option<usize>,
) -> PyResult<Parts> {
    let target = match (target_force, target_impulse) {
        (Some(f), None) if f.is_finite() && f > 0.0 => Target::ForceN(f),
        (None, Some(j)) if j.is_finite() && j > 0.0 => Target::ImpulseNs(j),
        (None, None) | (Some(_), Some(_)) => {
            return Err(PyValueError::new_err(
                "expected exactly one of target_force (N) and target_impulse (N s)",
            ));
        }
        (f, j) => {
            return Err(PyValueError::new_err(format!(
                "target: expected a positive finite value, found {:?}",
                f.or(j)
            )));
        }
    };
    let mut weights = [0.0; 7];
    match joints {
        None => weights[6] = 1.0,
        Some(m) => {
            for (j, w) in m {
                if !((1..=7).contains(&j) && w.is_finite() && w >= 0.0) {
                    return Err(PyValueError::new_err(format!(
                        "joints: expected {{joint 1..7: weight >= 0}}, found {{{j}: {w}}}"
                    )));
                }
                weights[j - 1] = w;
            }
        }
    }
    if budget == Some(0) {
        return Err(PyValueError::new_err("budget: expected at least 1 strike"));
    }
    let source = crate::options::config_source(config_dir)?;
    // The configs are read here first, so a malformed file is a ConfigError naming file and key.
    let config = py
        .detach(|| {
            catch(|| {
                let (_, mut cfg) = source.load::<TuneConfig>("tune.toml")?;
                hammer_env::experiment::Experiment::load(&source, &cfg.search.experiment)?;
                if let Some(b) = budget {
                    cfg.search.budget = b;
                }
                if let Some(s) = seed {
                    cfg.search.seed = s;
                }
                if let Some(n) = refine_iterations {
                    cfg.refine.iterations = n;
                }
                Ok(cfg)
            })
        })
        .map_err(PyErr::from)?;
    Ok(Parts {
        source,
        config,
        target,
        weights,
    })
}

/// A Python callable `f(points: list[list[float]]) -> Sequence[float]` as the search's
/// population evaluator: called with the GIL held, once per generation; its exception ends the
/// run with its message.
fn python_population(f: Py<PyAny>) -> Population {
    Population::new(move |points: &[Vec<f64>]| {
        Python::attach(|py| evaluated(py, f.call1(py, (points.to_vec(),))))
    })
}

/// What a Python population evaluator returned, as the objectives, or its exception as the
/// error that ends the search.
pub(crate) fn evaluated(
    py: Python<'_>,
    r: PyResult<Py<PyAny>>,
) -> Result<Vec<f64>, hammer_optimize::Error> {
    r.and_then(|v| v.extract::<Vec<f64>>(py)).map_err(|e| {
        hammer_optimize::Error::InvalidParameter {
            name: "evaluate_population",
            reason: format!("the evaluator failed: {e}"),
        }
    })
}

/// Tunes the pulse, lift-up and strike speed of the paper's controller for a target impact.
///
/// The same run as ``hammer tune``: CMA-ES over full simulated strikes in the Experiment 2 setting
/// (bounds and settings in ``tune.toml``), starting from preset P1, then the sequential-QP
/// refinement (clarabel) of a free-form joint-7 pulse, one value per control tick. The objective
/// is the weighted peak ``|tau_J - g|`` of the chosen joints, with the delivered figure held
/// within ``tolerance / 2`` of the target. Seeded: the same arguments give the same report (all
/// but the wall times). Releases the GIL.
///
/// Args:
///     target_force: required peak load-cell force (N); or
///     target_impulse: required impulse over the 5 ms after contact (N s).
///     budget: CMA-ES strikes at most (None: tune.toml's, 1200): a generation that would
///         exceed it is not started (below one generation, 9 strikes, no search runs).
///     seed: CMA-ES seed (None: tune.toml's).
///     out: output directory for report.json, tuned.toml, controllers.toml and
///         cmaes_state.json (None: nothing is written). tuned.toml and controllers.toml only
///         when the target is met (``report["feasible"]``).
///     joints: objective weight per joint, ``{joint (1..7): weight}`` (None: ``{7: 1.0}``).
///     config_dir: directory whose ``*.toml`` files replace the embedded defaults.
///     refine_iterations: linearizations of the QP refinement (None: tune.toml's; 0: none).
///     resume: continue from ``out/cmaes_state.json`` (refused if it was started with another
///         target, seed, joints or tune.toml).
///     evaluate_population: where the search's strikes run (None: this process's threads): a
///         callable given one generation's points (lists of 6 floats in the search's unit box)
///         that returns their objectives in order, e.g. ``hammer_gym.cluster.ray_population``
///         (Ray tasks on a cluster). The report is the same for the same seed.
///
/// Returns:
///     dict: the report (``target_force_N`` or ``target_impulse_Ns``, ``best``, ``baseline``,
///     ``evaluations``, ``wall_s``, ``history``, ``cmaes``, ``refine``, ...), as report.json.
///
/// Raises:
///     ValueError: no or two targets, a non-positive target, a bad weight or budget.
///     FileNotFoundError: config_dir is not a directory.
///     ConfigError: a config file is malformed.
///     SimulationError: the setting cannot be simulated (e.g. an infeasible plan).
#[pyfunction]
#[pyo3(signature = (target_force = None, target_impulse = None, budget = None, seed = None, out = None, joints = None, config_dir = None, refine_iterations = None, resume = false, evaluate_population = None))]
#[allow(clippy::too_many_arguments)] // keyword arguments of one Python function
pub fn tune<'py>(
    py: Python<'py>,
    target_force: Option<f64>,
    target_impulse: Option<f64>,
    budget: Option<usize>,
    seed: Option<u64>,
    out: Option<PathBuf>,
    joints: Option<BTreeMap<usize, f64>>,
    config_dir: Option<PathBuf>,
    refine_iterations: Option<usize>,
    resume: bool,
    evaluate_population: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let Parts {
        source,
        config,
        target,
        weights,
    } = parts(
        py,
        target_force,
        target_impulse,
        budget,
        seed,
        joints,
        config_dir,
        refine_iterations,
    )?;
    let _lock = crate::options::lock_out(out.as_deref())?;
    let req = TuneRequest {
        source,
        config,
        target,
        weights,
        out,
        resume,
        population: evaluate_population.map(python_population),
    };
    let text = py
        .detach(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                session::run(&req, |_| {}).map(|o| o.report.to_string())
            }))
        })
        .map_err(|_| PyErr::from(Failure::Panic("in tune".into())))?
        .map_err(optimize_err)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The objective of `tune()`'s search, for a worker that evaluates its strikes elsewhere (a
/// Ray task: `hammer_gym.cluster`). Built from the same keyword arguments as `tune()` (those
/// that shape the problem), so a worker scores a point exactly as the caller's own search would.
#[pyclass(module = "hammer_gym._core", frozen)]
pub struct TuneObjective {
    problem: Problem,
}

#[pymethods]
impl TuneObjective {
    #[new]
    #[pyo3(signature = (target_force = None, target_impulse = None, joints = None, config_dir = None))]
    fn new(
        py: Python<'_>,
        target_force: Option<f64>,
        target_impulse: Option<f64>,
        joints: Option<BTreeMap<usize, f64>>,
        config_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let p = parts(
            py,
            target_force,
            target_impulse,
            None,
            None,
            joints,
            config_dir,
            None,
        )?;
        let problem = py
            .detach(|| Problem::new(&p.source, p.config, p.target, p.weights))
            .map_err(optimize_err)?;
        Ok(Self { problem })
    }

    /// The objective at each of ``points`` (the search's unit box, 6 values each), in order, on
    /// this thread (a worker is given one CPU). Releases the GIL.
    fn objectives(&self, py: Python<'_>, points: Vec<Vec<f64>>) -> PyResult<Vec<f64>> {
        let n = self.problem.encode(&self.problem.start_params()).len();
        if let Some(bad) = points.iter().find(|u| u.len() != n) {
            return Err(PyValueError::new_err(format!(
                "points: expected {n} values each, found {}",
                bad.len()
            )));
        }
        py.detach(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                points
                    .iter()
                    .map(|u| self.problem.objective_at(u))
                    .collect()
            }))
        })
        .map_err(|_| PyErr::from(Failure::Panic("in TuneObjective.objectives".into())))
    }
}
