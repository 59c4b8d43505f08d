//! `DrawsCore`: the draws of a task distribution for the varying-target comparison
//! ([`hammer_optimize::draws::DrawSet`]): each controller at every draw's target force, the
//! single best fixed pulse over the draws and a pulse tuned per draw, with the GIL released.

use hammer_optimize::draws::{DrawSet, DrawsPopulation, DrawsTuned, Values};
use hammer_optimize::objective::Candidate;
use hammer_optimize::settings::TuneConfig;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{matrix, vector};
use crate::errors::{Failure, catch};
use crate::tune::optimize_err;

/// The draws ``seeds`` of the task distribution of ``options`` (the keyword arguments of the
/// pulse environments' cores: ``randomize`` and its ranges, ``target_force_range_N``,
/// ``model``, ``config_dir``, ``experiment``, ``preset``), one tuning problem each
/// (``tune.toml``'s bounds).
///
/// Every method strikes each controller at every draw's target force: the speed iterated on
/// the controller's own strikes until the force is within 0.5 % (at most 5 strikes).
#[pyclass(module = "hammer_gym._core", frozen)]
pub struct DrawsCore {
    set: DrawSet,
}

fn values(what: &str, v: &[f64]) -> PyResult<Values> {
    if v.len() != 5 || v.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: expected 5 finite values (alpha N m, gamma 1/s, t_margin s, beta N, zeta \
             1/s), found {v:?}"
        )));
    }
    Ok(std::array::from_fn(|k| v[k]))
}

/// A dict of arrays of `candidates` (one per draw).
fn table<'py>(py: Python<'py>, c: &[Candidate]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&Candidate) -> f64| c.iter().map(f).collect::<Vec<_>>();
    d.set_item(
        "peak_tau_Nm",
        matrix(py, c.len(), 7, |i, j| c[i].peak_tau_Nm[j]),
    )?;
    d.set_item("peak_force_N", vector(py, &col(&|c| c.peak_force_N)))?;
    d.set_item("speed_m_s", vector(py, &col(&|c| c.params.speed_m_s)))?;
    d.set_item("objective", vector(py, &col(&|c| c.objective)))?;
    d.set_item(
        "feasible",
        c.iter().map(|c| c.feasible).collect::<Vec<bool>>(),
    )?;
    Ok(d)
}

fn tuned<'py>(py: Python<'py>, t: &DrawsTuned) -> PyResult<Bound<'py, PyDict>> {
    let d = table(py, &t.candidates)?;
    d.set_item(
        "values",
        matrix(py, t.values.len(), 5, |i, k| t.values[i][k]),
    )?;
    d.set_item("evaluations", t.evaluations)?;
    Ok(d)
}

/// Calls the optional Python `progress` with `args` (errors in it are ignored: a display).
fn report(progress: &Option<Py<PyAny>>, args: (usize, usize, f64)) {
    if let Some(cb) = progress {
        Python::attach(|py| {
            let _ = cb.call1(py, args);
        });
    }
}

fn run<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, hammer_optimize::Error> + Send,
) -> PyResult<T> {
    py.detach(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
            .map_err(|_| PyErr::from(Failure::Panic("in DrawsCore".into())))
    })?
    .map_err(optimize_err)
}

#[pymethods]
impl DrawsCore {
    #[new]
    #[pyo3(signature = (options, seeds))]
    fn new(py: Python<'_>, options: Bound<'_, PyDict>, seeds: Vec<u64>) -> PyResult<Self> {
        let (task, source) = crate::pulse::build_task_and_source(Some(&options))?;
        let cfg = py
            .detach(|| catch(|| source.load::<TuneConfig>("tune.toml").map(|(_, c)| c)))
            .map_err(PyErr::from)?;
        let mut weights = [0.0; 7];
        for &j in &task.options().reward.joints {
            weights[j - 1] = 1.0;
        }
        let set = run(py, || {
            DrawSet::new(&source, &cfg, task.setup(), &seeds, weights)
        })?;
        Ok(Self { set })
    }

    /// The draws: a list of dicts (``seed``, ``stiffness_scale``, ``height_offset_m``,
    /// ``inclination_offset_deg``, ``target_force_N``).
    fn episodes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.set
            .episodes()
            .iter()
            .map(|ep| {
                let d = PyDict::new(py);
                d.set_item("seed", ep.seed)?;
                d.set_item("stiffness_scale", ep.stiffness_scale)?;
                d.set_item("height_offset_m", ep.height_offset_m)?;
                d.set_item("inclination_offset_deg", ep.inclination_offset_deg)?;
                d.set_item("target_force_N", ep.target)?;
                Ok(d)
            })
            .collect()
    }

    /// Every draw struck with the pulse and lift-up ``values`` at its target force: a dict of
    /// arrays (``peak_tau_Nm`` (N, 7), ``peak_force_N``, ``speed_m_s``, ``objective``,
    /// ``feasible``).
    fn at_target<'py>(&self, py: Python<'py>, values: Vec<f64>) -> PyResult<Bound<'py, PyDict>> {
        let v = self::values("values", &values)?;
        let c = run(py, || Ok(self.set.at_target(&v)))?;
        table(py, &c)
    }

    /// As :meth:`at_target` with one row of ``values`` (N, 5) per draw.
    fn at_target_each<'py>(
        &self,
        py: Python<'py>,
        values: Vec<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let v = values
            .iter()
            .enumerate()
            .map(|(i, r)| self::values(&format!("values[{i}]"), r))
            .collect::<PyResult<Vec<_>>>()?;
        let c = run(py, || self.set.at_target_each(&v))?;
        table(py, &c)
    }

    /// The single best fixed pulse over the draws (CMA-ES, seeded, ``budget`` controllers from
    /// ``start``): as :meth:`at_target` plus ``values`` (1, 5) and ``evaluations``;
    /// ``progress(0, evaluations, best)`` after every generation; ``evaluate_population(draw,
    /// points)``: each generation's strikes elsewhere (``hammer_gym.cluster``; ``draw`` None,
    /// the mean over the draws), the same result.
    #[pyo3(signature = (start, budget, seed, progress = None, evaluate_population = None))]
    fn tune_fixed<'py>(
        &self,
        py: Python<'py>,
        start: Vec<f64>,
        budget: usize,
        seed: u64,
        progress: Option<Py<PyAny>>,
        evaluate_population: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let v = self::values("start", &start)?;
        let pop = evaluate_population.map(python_population);
        let t = run(py, || {
            self.set.tune_fixed(&v, budget, seed, pop.as_ref(), |e, b| {
                report(&progress, (0, e, b))
            })
        })?;
        tuned(py, &t)
    }

    /// A pulse tuned per draw (``budget`` controllers each): ``values`` (N, 5);
    /// ``progress(draw, evaluations, best)``; ``evaluate_population(draw, points)`` as in
    /// :meth:`tune_fixed`, with the draw's index.
    #[pyo3(signature = (start, budget, seed, progress = None, evaluate_population = None))]
    fn tune_each<'py>(
        &self,
        py: Python<'py>,
        start: Vec<f64>,
        budget: usize,
        seed: u64,
        progress: Option<Py<PyAny>>,
        evaluate_population: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let v = self::values("start", &start)?;
        let pop = evaluate_population.map(python_population);
        let t = run(py, || {
            self.set
                .tune_each(&v, budget, seed, pop.as_ref(), |i, e, b| {
                    report(&progress, (i, e, b))
                })
        })?;
        tuned(py, &t)
    }

    /// The objective of each of ``points`` (the unit box of the five values) for ``draw``
    /// (None: the mean over the draws), in order, on this thread: the body of a cluster task
    /// (``hammer_gym.cluster``). Releases the GIL.
    #[pyo3(signature = (draw, points))]
    fn objectives(
        &self,
        py: Python<'_>,
        draw: Option<usize>,
        points: Vec<Vec<f64>>,
    ) -> PyResult<Vec<f64>> {
        if let Some(bad) = points.iter().find(|u| u.len() != 5) {
            return Err(PyValueError::new_err(format!(
                "points: expected 5 values each, found {}",
                bad.len()
            )));
        }
        run(py, || {
            points
                .iter()
                .map(|u| self.set.objective_at(draw, u))
                .collect()
        })
    }
}

/// A Python callable `f(draw: int | None, points: list[list[float]]) -> Sequence[float]` as the
/// draws' population evaluator: called with the GIL held; its exception ends the search.
fn python_population(f: Py<PyAny>) -> DrawsPopulation {
    DrawsPopulation::new(move |draw, points: &[Vec<f64>]| {
        Python::attach(|py| crate::tune::evaluated(py, f.call1(py, (draw, points.to_vec()))))
    })
}
