//! `PulseEnvCore`: the one-decision pulse task of `hammer_env::task` for
//! `hammer_gym.envs.pulse_v0.FR3HammerPulseEnv`.
//!
//! The Gymnasium semantics (spaces, seeding from `np_random`, `truncated`) live in Python; this
//! class checks the action, runs the strike with the GIL released and returns fresh arrays.
//! Picklable (`__getnewargs__` rebuilds the task, `__getstate__` is the episode), so that
//! `SubprocVecEnv` and `copy.deepcopy` work.

use std::sync::Arc;

use hammer_env::Error;
use hammer_env::config::ConfigSource;
use hammer_env::error::check_finite;
use hammer_env::task::{ACTION_DIM, Episode, PARAM_NAMES, PulseOptions, PulseTask, TargetKind};
use numpy::{PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::py_shape;
use crate::errors::{catch, to_pyerr};

/// The one-decision strike task (Rust core of `FR3HammerPulse-v0`).
///
/// Args:
///     options: the environment's options (keys as the keyword arguments of
///         ``FR3HammerPulseEnv``; None: the defaults).
///
/// Raises:
///     TypeError: an unknown key or a value of the wrong type.
///     ValueError: a value out of range.
#[pyclass(module = "hammer_gym._core", name = "PulseEnvCore")]
pub struct PulseEnvCore {
    task: Arc<PulseTask>,
    options: Py<PyDict>,
    episode: Option<Episode>,
    /// Whether the episode's one step has been taken (a further step raises, as the tick env's).
    done: bool,
}

fn float32<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_vec(py, v.iter().map(|&x| x as f32).collect())
}

/// `obj` as a finite action of shape (5,) of real numbers.
fn action(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let array =
        crate::convert::real_array("action", obj, &format!("an array of {ACTION_DIM} floats"))?;
    if array.shape() != [ACTION_DIM] {
        return Err(to_pyerr(Error::Shape {
            what: "action".into(),
            expected: format!("shape {}", py_shape(&[ACTION_DIM])),
            found: py_shape(array.shape()),
        }));
    }
    let v: Vec<f64> = array.as_array().iter().copied().collect();
    check_finite("action", &v).map_err(to_pyerr)?;
    Ok(v)
}

fn target_keys(kind: TargetKind) -> (&'static str, &'static str) {
    match kind {
        TargetKind::Force => ("reward_force", "target_force_N"),
        TargetKind::Impulse => ("reward_impulse", "target_impulse_Ns"),
    }
}

/// The pulse task of an options dict (the single and the batched core's).
pub(crate) fn build_task(options: Option<&Bound<'_, PyDict>>) -> PyResult<PulseTask> {
    Ok(build_task_and_source(options)?.0)
}

/// [`build_task`] and the config source the options name (`config_dir`, `model`).
pub(crate) fn build_task_and_source(
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<(PulseTask, ConfigSource)> {
    let defaults = PulseOptions::default();
    let (task, source) = crate::options::parse(options, defaults.task.clone(), None)?;
    let task = catch(|| {
        PulseTask::with_source(&source, PulseOptions { task, ..defaults })
            .map_err(crate::options::with_python_names)
    })?;
    Ok((task, source))
}

#[pymethods]
impl PulseEnvCore {
    #[new]
    #[pyo3(signature = (options = None))]
    fn new(py: Python<'_>, options: Option<Bound<'_, PyDict>>) -> PyResult<Self> {
        let task = build_task(options.as_ref())?;
        let options = match options {
            Some(d) => d.copy()?.unbind(),
            None => PyDict::new(py).unbind(),
        };
        Ok(Self {
            task: Arc::new(task),
            options,
            episode: None,
            done: false,
        })
    }

    /// Length of the observation (13, or 16 with privileged entries).
    #[getter]
    fn obs_dim(&self) -> usize {
        self.task.obs_dim()
    }

    /// Names of the decision variables, in the action's order.
    #[getter]
    fn param_names(&self) -> Vec<&'static str> {
        PARAM_NAMES.to_vec()
    }

    /// Lower bounds of the decision variables (SI units, float64 (5,)).
    #[getter]
    fn param_low<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.task.bounds().lo)
    }

    /// Upper bounds of the decision variables (SI units, float64 (5,)).
    #[getter]
    fn param_high<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.task.bounds().hi)
    }

    /// Starts episode `seed` and returns its observation (float32, fresh).
    ///
    /// Raises:
    ///     TypeError: `seed` is not an int.
    ///     ValueError: `seed` is outside [0, 2**64).
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let seed = crate::convert::seed("seed", seed)?;
        let (ep, obs) = self.task.reset(seed);
        self.episode = Some(ep);
        self.done = false;
        Ok(float32(py, &obs))
    }

    /// The episode drawn at the last reset (a dict), or None before the first reset.
    fn episode<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(ep) = self.episode else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("seed", ep.seed)?;
        d.set_item("height_offset_m", ep.height_offset_m)?;
        d.set_item("stiffness_scale", ep.stiffness_scale)?;
        d.set_item("inclination_offset_deg", ep.inclination_offset_deg)?;
        d.set_item(target_keys(self.task.options().target_kind).1, ep.target)?;
        Ok(Some(d))
    }

    /// The physical parameters of `action` (float64 (5,): alpha N m, gamma 1/s, t_margin s,
    /// beta N, zeta 1/s).
    fn action_to_params<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = self::action(action)?;
        let v = catch(|| self.task.action_to_values(&a))?;
        Ok(PyArray1::from_slice(py, &v))
    }

    /// Runs the strike of `action` (5,) and returns `(obs, reward, terminated, info)`.
    ///
    /// Releases the GIL for the strike. `info` holds `reward_tau` and `reward_force` (summing
    /// to the reward), the metrics and the physical parameters.
    ///
    /// Raises:
    ///     ValueError: the action is not 5 finite numbers.
    ///     RuntimeError: called before reset, or after the episode's one step (terminated=True).
    ///     SimulationError: the simulation diverged.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let a = self::action(action)?;
        let ep = self.ready()?;
        let task = &*self.task;
        let s = py.detach(|| catch(|| task.step(&ep, &a)))?;
        self.done = true;
        self.step_tuple(py, &ep, &s)
    }

    /// The base preset's own values (float64 (5,): alpha N m, gamma 1/s, t_margin s, beta N,
    /// zeta 1/s), where ``FR3HammerPulseHeld-v0``'s residual action is centred.
    #[getter]
    fn base_values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b = self.task.setup().base();
        PyArray1::from_slice(py, &[b.alpha, b.gamma, b.t_margin, b.beta, b.zeta])
    }

    /// The plan's face speed at impact (m/s): a strike with no speed of its own runs at it.
    #[getter]
    fn base_speed_m_s(&self) -> f64 {
        self.task.base_speed()
    }

    /// The plan's impact time ``T_h`` from the trial's start (s).
    #[getter]
    fn planned_impact_s(&self) -> f64 {
        self.task.experiment().plan.timing.t_h
    }

    /// Runs the episode's strike with the physical values ``values`` (5 floats: alpha N m,
    /// gamma 1/s, t_margin s, beta N, zeta 1/s) and, with ``speed_m_s``, replanned at that
    /// face speed (from rest); returns ``(obs, reward, terminated, info)`` as :meth:`step`
    /// (``info["speed_m_s"]`` the speed struck). The core of ``FR3HammerPulseHeld-v0``.
    ///
    /// Raises:
    ///     ValueError: not 5 finite values, a negative one, or a speed outside (0, 2] m/s.
    ///     RuntimeError: called before reset, or after the episode's one step.
    #[pyo3(signature = (values, speed_m_s = None))]
    fn strike<'py>(
        &mut self,
        py: Python<'py>,
        values: &Bound<'py, PyAny>,
        speed_m_s: Option<f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let a = self::action(values)?;
        let v: [f64; ACTION_DIM] = std::array::from_fn(|k| a[k]);
        let ep = self.ready()?;
        let task = &*self.task;
        let s = py.detach(|| catch(|| task.strike(&ep, &v, speed_m_s)))?;
        self.done = true;
        self.step_tuple(py, &ep, &s)
    }

    /// The text of a ``controllers.toml`` holding the controller of ``values`` and
    /// ``speed_m_s`` (as :meth:`strike` runs it) as preset ``[name]``, after the comment lines.
    #[pyo3(signature = (values, speed_m_s = None, name = "learned", comment = ""))]
    fn preset_file(
        &self,
        values: &Bound<'_, PyAny>,
        speed_m_s: Option<f64>,
        name: &str,
        comment: &str,
    ) -> PyResult<String> {
        let a = self::action(values)?;
        let v: [f64; ACTION_DIM] = std::array::from_fn(|k| a[k]);
        let p = catch(|| self.task.preset(&v, speed_m_s))?;
        Ok(p.preset_file(name, comment))
    }

    /// Points to draw the scene at the planned impact posture (float64 (14, 3), m, world; as
    /// ``TickEnvCore.render_points``).
    fn render_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ep = self.episode.ok_or_else(|| {
            PyRuntimeError::new_err("render() before reset(): call reset() first")
        })?;
        let pts = catch(|| Ok(self.task.render_points(&ep)))?;
        Ok(PyArray2::from_vec2(
            py,
            &pts.iter().map(|p| p.to_vec()).collect::<Vec<_>>(),
        )?)
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> (Bound<'py, PyDict>,) {
        (self.options.bind(py).clone(),)
    }

    fn __getstate__(&self) -> (Option<u64>, bool) {
        (self.episode.map(|e| e.seed), self.done)
    }

    fn __setstate__(&mut self, state: (Option<u64>, bool)) {
        // The episode is a function of the task and its seed.
        self.episode = state.0.map(|seed| self.task.new_episode(seed));
        self.done = state.0.is_some() && state.1;
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("PulseEnvCore({})", self.options.bind(py).repr()?))
    }
}

impl PulseEnvCore {
    fn ready(&self) -> PyResult<Episode> {
        let Some(ep) = self.episode else {
            return Err(PyRuntimeError::new_err(
                "step() called before reset(): call reset(seed) first",
            ));
        };
        if self.done {
            return Err(PyRuntimeError::new_err(
                "step() called after the episode ended (terminated=True; an episode is one \
                 strike): call reset()",
            ));
        }
        Ok(ep)
    }

    fn step_tuple<'py>(
        &self,
        py: Python<'py>,
        ep: &Episode,
        s: &hammer_env::task::PulseStep,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let task = &*self.task;
        let info = PyDict::new(py);
        info.set_item("reward_tau", s.reward.tau)?;
        let (reward_key, target_key) = target_keys(task.options().target_kind);
        info.set_item(reward_key, s.reward.target)?;
        info.set_item("peak_tau_Nm", s.metrics.peak_tau_nm.to_vec())?;
        info.set_item("peak_force_N", s.metrics.peak_force_n)?;
        info.set_item("impulse_Ns", s.metrics.impulse_ns)?;
        info.set_item("contact_time_s", s.metrics.contact_time_s)?;
        info.set_item("t_switch_s", s.metrics.t_switch_s)?;
        info.set_item("alpha_Nm", s.params.alpha)?;
        info.set_item("gamma_per_s", s.params.gamma)?;
        info.set_item("t_margin_s", s.params.t_margin)?;
        info.set_item("beta_N", s.params.beta)?;
        info.set_item("zeta_per_s", s.params.zeta)?;
        info.set_item("speed_m_s", s.params.speed.unwrap_or(task.base_speed()))?;
        info.set_item(target_key, ep.target)?;
        info.set_item("height_offset_m", ep.height_offset_m)?;
        info.set_item("stiffness_scale", ep.stiffness_scale)?;
        info.set_item("inclination_offset_deg", ep.inclination_offset_deg)?;
        info.set_item("seed", ep.seed)?;
        let obs = float32(py, &s.obs).into_any();
        let reward = s.reward.total().into_pyobject(py)?.into_any();
        let terminated = true.into_pyobject(py)?.to_owned().into_any();
        PyTuple::new(py, [obs, reward, terminated, info.into_any()])
    }
}
