//! `PulseEnvCore`: the one-decision pulse task of `hammer_env::task` for
//! `hammer_gym.envs.pulse_v0.FR3HammerPulseEnv`.
//!
//! The Gymnasium semantics (spaces, seeding from `np_random`, `truncated`) live in Python; this
//! class checks the action, runs the strike with the GIL released and returns fresh arrays.
//! Picklable (`__getnewargs__` rebuilds the task, `__getstate__` is the episode), so that
//! `SubprocVecEnv` and `copy.deepcopy` work.

use std::sync::Arc;

use hammer_env::Error;
use hammer_env::error::check_finite;
use hammer_env::task::{
    ACTION_DIM, PARAM_NAMES, PulseEpisode, PulseOptions, PulseTask, RewardWeights,
};
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::py_shape;
use crate::errors::{catch, to_pyerr};

/// The constructor's arguments, kept for pickling.
#[derive(Clone, Debug)]
struct Args {
    target_force_n: f64,
    target_force_range_n: Option<(f64, f64)>,
    reward_joints: Vec<usize>,
    w_tau: f64,
    w_force: f64,
    randomize: bool,
    sensor_noise: bool,
    privileged_obs: bool,
}

/// The one-decision strike task (Rust core of `FR3HammerPulse-v0`).
///
/// Args:
///     target_force_n: target peak load-cell force (N).
///     target_force_range_n: if given, (lo, hi): the target of each episode is drawn uniformly
///         from it (N) instead.
///     reward_joints: 1-based joints whose peak |tau_J - g| counts in the reward.
///     w_tau: weight of the torque term.
///     w_force: weight of the force-error term.
///     randomize: draw the load-cell height offset and stiffness scale per episode.
///     sensor_noise: noise on the measured q and qd (as the experiment file exp2).
///     privileged_obs: append the height offset (m) and the stiffness scale to the observation.
///
/// Raises:
///     ValueError: an argument is out of range.
#[pyclass(module = "hammer_gym._core", name = "PulseEnvCore")]
pub struct PulseEnvCore {
    task: Arc<PulseTask>,
    args: Args,
    episode: Option<PulseEpisode>,
}

fn float32<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_vec(py, v.iter().map(|&x| x as f32).collect())
}

/// `obj` as a finite action of shape (5,).
fn action(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let array = obj
        .extract::<PyArrayLikeDyn<'_, f64, AllowTypeChange>>()
        .map_err(|e: PyErr| {
            let py = obj.py();
            let reason = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
            let msg = format!("action: expected an array of {ACTION_DIM} floats ({reason})");
            if e.is_instance_of::<PyTypeError>(py) {
                PyTypeError::new_err(msg)
            } else {
                PyValueError::new_err(msg)
            }
        })?;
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

impl PulseEnvCore {
    fn build(args: Args) -> PyResult<Self> {
        let options = PulseOptions {
            target_force_n: args.target_force_n,
            target_force_range_n: args.target_force_range_n.map(|(a, b)| [a, b]),
            reward: RewardWeights {
                w_tau: args.w_tau,
                w_force: args.w_force,
                joints: args.reward_joints.clone(),
            },
            randomize: args.randomize,
            sensor_noise: args.sensor_noise,
            privileged_obs: args.privileged_obs,
            ..Default::default()
        };
        let task = catch(|| PulseTask::new(options))?;
        Ok(Self {
            task: Arc::new(task),
            args,
            episode: None,
        })
    }
}

#[pymethods]
impl PulseEnvCore {
    #[new]
    #[pyo3(signature = (
        target_force_n = 1200.0,
        target_force_range_n = None,
        reward_joints = vec![7],
        w_tau = 1.0,
        w_force = 1.0,
        randomize = false,
        sensor_noise = false,
        privileged_obs = false,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        target_force_n: f64,
        target_force_range_n: Option<(f64, f64)>,
        reward_joints: Vec<usize>,
        w_tau: f64,
        w_force: f64,
        randomize: bool,
        sensor_noise: bool,
        privileged_obs: bool,
    ) -> PyResult<Self> {
        Self::build(Args {
            target_force_n,
            target_force_range_n,
            reward_joints,
            w_tau,
            w_force,
            randomize,
            sensor_noise,
            privileged_obs,
        })
    }

    /// Length of the observation (13, or 15 with privileged entries).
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
        PyArray1::from_slice(py, &self.task.options().bounds.lo)
    }

    /// Upper bounds of the decision variables (SI units, float64 (5,)).
    #[getter]
    fn param_high<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.task.options().bounds.hi)
    }

    /// Starts episode `seed` and returns its observation (float32, fresh).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f32>> {
        let (ep, obs) = self.task.reset(seed);
        self.episode = Some(ep);
        float32(py, &obs)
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
        d.set_item("target_force_N", ep.target_force_n)?;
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
    ///     RuntimeError: called before reset.
    ///     SimulationError: the simulation diverged.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let a = self::action(action)?;
        let Some(ep) = self.episode else {
            return Err(PyRuntimeError::new_err(
                "step() called before reset(): call reset(seed) first",
            ));
        };
        let task = &*self.task;
        let s = py.detach(|| catch(|| task.step(&ep, &a)))?;
        let info = PyDict::new(py);
        info.set_item("reward_tau", s.reward.tau)?;
        info.set_item("reward_force", s.reward.force)?;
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
        info.set_item("target_force_N", ep.target_force_n)?;
        info.set_item("height_offset_m", ep.height_offset_m)?;
        info.set_item("stiffness_scale", ep.stiffness_scale)?;
        info.set_item("seed", ep.seed)?;
        let obs = float32(py, &s.obs).into_any();
        let reward = s.reward.total().into_pyobject(py)?.into_any();
        let terminated = true.into_pyobject(py)?.to_owned().into_any();
        PyTuple::new(py, [obs, reward, terminated, info.into_any()])
    }

    #[allow(clippy::type_complexity)]
    fn __getnewargs__(
        &self,
    ) -> (
        f64,
        Option<(f64, f64)>,
        Vec<usize>,
        f64,
        f64,
        bool,
        bool,
        bool,
    ) {
        let a = &self.args;
        (
            a.target_force_n,
            a.target_force_range_n,
            a.reward_joints.clone(),
            a.w_tau,
            a.w_force,
            a.randomize,
            a.sensor_noise,
            a.privileged_obs,
        )
    }

    fn __getstate__(&self) -> Option<u64> {
        self.episode.map(|e| e.seed)
    }

    fn __setstate__(&mut self, state: Option<u64>) {
        // The episode is a function of the task and its seed.
        self.episode = state.map(|seed| self.task.new_episode(seed));
    }

    fn __repr__(&self) -> String {
        let a = &self.args;
        format!(
            "PulseEnvCore(target_force_n={}, target_force_range_n={}, reward_joints={:?}, \
             w_tau={}, w_force={}, randomize={}, sensor_noise={}, privileged_obs={})",
            a.target_force_n,
            a.target_force_range_n
                .map_or_else(|| "None".to_string(), |(x, y)| format!("({x}, {y})")),
            a.reward_joints,
            a.w_tau,
            a.w_force,
            py_bool(a.randomize),
            py_bool(a.sensor_noise),
            py_bool(a.privileged_obs)
        )
    }
}

fn py_bool(b: bool) -> &'static str {
    if b { "True" } else { "False" }
}
