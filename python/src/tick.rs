//! `TickEnvCore`: the per-tick task of `hammer_env::task` for `hammer_gym.envs.tick_v0` (one
//! episode), and the helpers it shares with the batch, `TickVecCore` ([`crate::tick_vec`]).
//!
//! Gymnasium and SB3 semantics (spaces, infos) live in Python; these classes check the actions,
//! step with the GIL released in one call, write into fresh numpy arrays and pickle (the
//! options dict, the seed streams and, for a running episode, its seed and actions, replayed on
//! load: an episode is a function of both).

use std::path::PathBuf;

use hammer_env::model::DOF;
use hammer_env::task::{EpisodeSeeds, TargetKind, TickEpisode, TickOptions, TickTask};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::py_shape;
use crate::errors::catch;

/// Builds the task of an options dict.
pub(crate) fn build_task(options: Option<&Bound<'_, PyDict>>) -> PyResult<TickTask> {
    let mut tick = TickOptions::default();
    let (task, source) = crate::options::parse(options, tick.task.clone(), Some(&mut tick))?;
    tick.task = task;
    Ok(catch(|| {
        TickTask::with_source(&source, tick).map_err(crate::options::with_python_names)
    })?)
}

fn target_key(kind: TargetKind) -> &'static str {
    match kind {
        TargetKind::Force => "reward_force",
        TargetKind::Impulse => "reward_impulse",
    }
}

/// Reads a float array of `n` finite entries (any shape with `n` entries where `shapes` allows)
/// into `out`; float32 and float64 arrays are read without a copy.
pub(crate) fn read_actions(
    obj: &Bound<'_, PyAny>,
    shapes: &[&[usize]],
    out: &mut [f64],
) -> PyResult<()> {
    let expected = shapes
        .iter()
        .map(|s| py_shape(s))
        .collect::<Vec<_>>()
        .join(" or ");
    let bad_shape = |found: &[usize]| {
        PyValueError::new_err(format!(
            "action: expected shape {expected}, found {}",
            py_shape(found)
        ))
    };
    macro_rules! fill {
        ($arr:expr) => {{
            let a = $arr;
            if !shapes.iter().any(|s| *s == a.shape()) {
                return Err(bad_shape(a.shape()));
            }
            for (o, v) in out.iter_mut().zip(a.as_array().iter()) {
                *o = *v as f64;
            }
        }};
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        fill!(a);
    } else {
        // float64 in place; lists, scalars, other dtypes through numpy (real numbers only).
        let what = format!("an array of floats of shape {expected}");
        fill!(crate::convert::real_array("action", obj, &what)?);
    }
    if let Some(i) = out.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "action: expected finite values, found {} at index {i}",
            crate::errors::py_float(out[i])
        )));
    }
    Ok(())
}

fn episode_dict<'py>(
    py: Python<'py>,
    task: &TickTask,
    e: &TickEpisode,
) -> PyResult<Bound<'py, PyDict>> {
    let ep = e.episode();
    let d = PyDict::new(py);
    d.set_item("seed", crate::convert::uint64(py, ep.seed)?)?;
    let key = match task.target_kind() {
        TargetKind::Force => "target_force_N",
        TargetKind::Impulse => "target_impulse_Ns",
    };
    d.set_item(key, ep.target)?;
    d.set_item("height_offset_m", ep.height_offset_m)?;
    d.set_item("stiffness_scale", ep.stiffness_scale)?;
    d.set_item("inclination_offset_deg", ep.inclination_offset_deg)?;
    d.set_item("t_s", e.trial().time())?;
    Ok(d)
}

/// The per-tick strike task, one episode (Rust core of `FR3Hammer-v0`).
///
/// Args:
///     options: the environment's options (keys as the keyword arguments of
///         ``FR3HammerEnv``; None: the defaults).
///
/// Raises:
///     TypeError: an unknown key or a value of the wrong type.
///     ValueError: a value out of range.
#[pyclass(module = "hammer_gym._core", name = "TickEnvCore")]
pub struct TickEnvCore {
    task: TickTask,
    options: Py<PyDict>,
    seeds: EpisodeSeeds,
    seeded: bool,
    episode: Option<TickEpisode>,
}

impl TickEnvCore {
    fn start(&mut self, py: Python<'_>, seed: u64) -> PyResult<()> {
        let task = &self.task;
        let e = py.detach(|| catch(|| task.reset(seed)))?;
        self.episode = Some(e);
        Ok(())
    }

    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let e = self
            .episode
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("no episode: call reset() first"))?;
        let obs = PyArray1::<f32>::zeros(py, self.task.obs_dim(), false);
        {
            let mut w = obs.readwrite();
            let slice = w.as_slice_mut()?;
            catch(|| self.task.observe(e, slice))?;
        }
        Ok(obs)
    }
}

#[pymethods]
impl TickEnvCore {
    #[new]
    #[pyo3(signature = (options = None))]
    fn new(py: Python<'_>, options: Option<Bound<'_, PyDict>>) -> PyResult<Self> {
        let task = build_task(options.as_ref())?;
        let options = match options {
            Some(d) => d.copy()?.unbind(),
            None => PyDict::new(py).unbind(),
        };
        Ok(Self {
            task,
            options,
            seeds: EpisodeSeeds::default(),
            seeded: false,
            episode: None,
        })
    }

    /// Length of the observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.task.obs_dim()
    }

    /// Names of the observation entries, in order.
    #[getter]
    fn obs_names(&self) -> Vec<&'static str> {
        self.task.obs_names()
    }

    /// Length of the action: one entry per acting joint.
    #[getter]
    fn action_dim(&self) -> usize {
        self.task.action_dim()
    }

    /// The joints the agent acts on (1-based), in action order.
    #[getter]
    fn action_joints(&self) -> Vec<usize> {
        self.task.options().action_joints.joints().to_vec()
    }

    /// Action +-1 maps to this extra torque on every acting joint but 7 (N m).
    #[getter]
    fn post_tau_max_nm(&self) -> f64 {
        self.task.options().post_tau_max_nm
    }

    /// Most steps an episode can take.
    #[getter]
    fn max_steps(&self) -> usize {
        self.task.max_steps()
    }

    /// Action +-1 maps to this extra joint-7 torque (N m).
    #[getter]
    fn tau7_max_nm(&self) -> f64 {
        self.task.options().tau7_max_nm
    }

    /// "force" or "impulse".
    #[getter]
    fn target_kind(&self) -> &'static str {
        match self.task.target_kind() {
            TargetKind::Force => "force",
            TargetKind::Impulse => "impulse",
        }
    }

    /// Whether the environment has been seeded.
    #[getter]
    fn seeded(&self) -> bool {
        self.seeded
    }

    /// Seeds the stream of episode seeds (Gymnasium's ``reset(seed=...)``).
    ///
    /// Raises:
    ///     TypeError: `seed` is not an int.
    ///     ValueError: `seed` is outside [0, 2**64).
    fn seed(&mut self, seed: &Bound<'_, PyAny>) -> PyResult<()> {
        self.seeds = EpisodeSeeds::new(crate::convert::seed("seed", seed)?);
        self.seeded = true;
        Ok(())
    }

    /// Starts the next episode (simulating the approach, GIL released) and returns its first
    /// observation (float32, fresh).
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let seed = self.seeds.next_seed();
        self.start(py, seed)?;
        self.observation(py)
    }

    /// The episode drawn at the last reset (a dict), or None before the first reset.
    fn episode<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.episode
            .as_ref()
            .map(|e| episode_dict(py, &self.task, e))
            .transpose()
    }

    /// One control tick with the extra torques of `action` (shape (A,), one entry per acting
    /// joint, in [-1, 1]; A = 1, joint 7, by default): `(obs, reward, terminated, info)`.
    /// Releases the GIL.
    ///
    /// Raises:
    ///     ValueError: the action is not A finite numbers of shape (A,).
    ///     RuntimeError: called before reset or after the episode ended.
    ///     SimulationError: the simulation diverged.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let task = &self.task;
        let n = task.action_dim();
        let mut buf = [0.0; DOF];
        let a = &mut buf[..n];
        read_actions(action, &[&[n]], a)?;
        let e = match self.episode.as_mut() {
            None => {
                return Err(PyRuntimeError::new_err(
                    "step() called before reset(): call reset() first",
                ));
            }
            Some(e) if e.is_done() => {
                return Err(PyRuntimeError::new_err(
                    "step() called after the episode ended (terminated=True): call reset()",
                ));
            }
            Some(e) => e,
        };
        let obs = PyArray1::<f32>::zeros(py, task.obs_dim(), false);
        let s = {
            let mut w = obs.readwrite();
            let slice = w.as_slice_mut()?;
            py.detach(|| catch(|| task.step_actions(e, a, slice)))?
        };
        let extra = task.last_extra(e);
        let info = PyDict::new(py);
        info.set_item("reward_tau", s.reward.tau)?;
        info.set_item(target_key(task.target_kind()), s.reward.target)?;
        info.set_item("tau7_extra_Nm", extra[DOF - 1])?;
        if !task.options().action_joints.is_joint_7_only() {
            info.set_item("extra_tau_Nm", extra.to_vec())?;
        }
        info.set_item("t_s", e.trial().time())?;
        if let Some(m) = s.metrics {
            info.set_item("peak_tau_Nm", m.peak_tau_nm.to_vec())?;
            info.set_item("peak_tau_reaction_Nm", m.peak_tau_reaction_nm.to_vec())?;
            info.set_item("peak_force_N", m.peak_force_n)?;
            info.set_item("impulse_Ns", m.impulse_ns)?;
            info.set_item("contact_time_s", m.contact_time_s)?;
            info.set_item("t_switch_s", m.t_switch_s)?;
            info.set_item("episode_steps", m.steps)?;
            let c = PyDict::new(py);
            c.set_item("flight", m.counts.flight)?;
            c.set_item("coarse", m.counts.coarse)?;
            c.set_item("fine", m.counts.fine)?;
            c.set_item("fine_ticks", m.counts.fine_ticks)?;
            c.set_item("contact", m.counts.contact)?;
            info.set_item("physics_steps", c)?;
        }
        let reward = s.reward.total().into_pyobject(py)?.into_any();
        let terminated = s.terminated.into_pyobject(py)?.to_owned().into_any();
        PyTuple::new(py, [obs.into_any(), reward, terminated, info.into_any()])
    }

    /// Points to draw the scene (float64 (14, 3), m, world): base, links 1-7, flange, head
    /// center, face center, load-cell surface center, the tip of its unit normal, and the
    /// plate's half extents (x, y) and thickness as the last row.
    fn render_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let e = self.episode.as_ref().ok_or_else(|| {
            PyRuntimeError::new_err("render() before reset(): call reset() first")
        })?;
        let pts = catch(|| Ok(self.task.render_points(e)))?;
        Ok(PyArray2::from_vec2(
            py,
            &pts.iter().map(|p| p.to_vec()).collect::<Vec<_>>(),
        )?)
    }

    /// Writes the current episode's extra joint-7 torques as controller preset `name` to
    /// `path` (a `controllers.toml` with one table, written atomically): the environment's
    /// preset with a table pulse, for `hammer compare` and `hammer experiment --controller`.
    ///
    /// Raises:
    ///     RuntimeError: no episode, or an episode without a step yet.
    ///     OSError: the file could not be written.
    #[pyo3(signature = (path, name = "learned"))]
    fn write_pulse_preset(&self, py: Python<'_>, path: PathBuf, name: &str) -> PyResult<()> {
        let e = self
            .episode
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("no episode: call reset() and step() first"))?;
        if e.steps() == 0 {
            return Err(PyRuntimeError::new_err(
                "the episode has taken no step: there is no pulse to export",
            ));
        }
        let task = &self.task;
        py.detach(|| {
            catch(|| {
                let p = task.pulse_preset(e, name)?;
                let ep = e.episode();
                let comment = format!(
                    "Exported from hammer_gym/FR3Hammer-v0 ({}): the extra joint-7 torques of\n\
                     episode seed {} (load-cell height offset {} m, inclination offset {} deg,\n\
                     stiffness x {}) as a table pulse on top of preset {:?}.",
                    task.experiment().name,
                    ep.seed,
                    ep.height_offset_m,
                    ep.inclination_offset_deg,
                    ep.stiffness_scale,
                    task.setup().base().name
                );
                hammer_env::trace::write_atomic(&path, p.preset_file(name, &comment).as_bytes())
            })
        })?;
        Ok(())
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> (Bound<'py, PyDict>,) {
        (self.options.bind(py).clone(),)
    }

    #[allow(clippy::type_complexity)]
    fn __getstate__(&self) -> (u64, u64, bool, Option<(u64, Vec<f64>)>) {
        (
            self.seeds.base,
            self.seeds.drawn,
            self.seeded,
            self.episode
                .as_ref()
                .map(|e| (e.episode().seed, e.actions().to_vec())),
        )
    }

    #[allow(clippy::type_complexity)]
    fn __setstate__(
        &mut self,
        py: Python<'_>,
        state: (u64, u64, bool, Option<(u64, Vec<f64>)>),
    ) -> PyResult<()> {
        let (base, drawn, seeded, episode) = state;
        self.seeds = EpisodeSeeds { base, drawn };
        self.seeded = seeded;
        self.episode = None;
        if let Some((seed, actions)) = episode {
            let task = &self.task;
            // Replays the episode: it is a function of its seed and its actions.
            let e = py.detach(|| {
                catch(|| {
                    let mut obs = vec![0.0; task.obs_dim()];
                    task.replay("state", seed, &actions, &mut obs)
                })
            })?;
            self.episode = Some(e);
        }
        Ok(())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("TickEnvCore({})", self.options.bind(py).repr()?))
    }
}
