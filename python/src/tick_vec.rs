//! `TickVecCore`: N episodes of the per-tick task (`hammer_env::task::VecTickTask`) stepped in
//! parallel, for `hammer_gym.vector` and `hammer_gym.sb3`; its checks, arrays and pickling as
//! `TickEnvCore`'s ([`crate::tick`]).

use hammer_env::model::DOF;
use hammer_env::task::{Autoreset, EpisodeSeeds, SlotState, TargetKind, VecOutput, VecTickTask};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::errors::catch;
use crate::tick::{build_task, read_actions};

/// N per-tick strike episodes stepped in parallel on all cores (rayon, GIL released).
///
/// Args:
///     num_envs: number of environments (>= 1).
///     options: as for ``TickEnvCore``.
///     autoreset: "next_step" (Gymnasium 1.x) or "same_step" (Stable-Baselines3).
#[pyclass(module = "hammer_gym._core", name = "TickVecCore")]
pub struct TickVecCore {
    vec: VecTickTask,
    options: Py<PyDict>,
    autoreset: String,
    actions: Vec<f64>,
    out: OutBuffers,
}

/// One environment's state in Python: `(seed_base, seeds_drawn, episode_seed, actions)`.
type SlotTuple = (u64, u64, u64, Vec<f64>);

/// The batch's output buffers (reused; each step copies them into fresh numpy arrays).
struct OutBuffers {
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    /// reward, reward_tau, reward_target (3 x N).
    rewards: Vec<f64>,
    /// terminated, reset (2 x N).
    flags: Vec<bool>,
    peak_tau: Vec<f64>,
    /// peak force, impulse (2 x N).
    figures: Vec<f64>,
    steps: Vec<u64>,
}

impl OutBuffers {
    fn new(n: usize, d: usize) -> Self {
        Self {
            obs: vec![0.0; n * d],
            final_obs: vec![0.0; n * d],
            rewards: vec![0.0; 3 * n],
            flags: vec![false; 2 * n],
            peak_tau: vec![0.0; n * DOF],
            figures: vec![0.0; 2 * n],
            steps: vec![0; n],
        }
    }
}

/// A fresh numpy array of shape `shape` holding `data`.
fn fresh<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    data: &[T],
    shape: [usize; 2],
) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray2::<T>::zeros(py, shape, false);
    a.readwrite().as_slice_mut()?.copy_from_slice(data);
    Ok(a.into_any())
}

fn fresh1<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    data: &[T],
) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::<T>::zeros(py, data.len(), false);
    a.readwrite().as_slice_mut()?.copy_from_slice(data);
    Ok(a.into_any())
}

#[pymethods]
impl TickVecCore {
    #[new]
    #[pyo3(signature = (num_envs, options = None, autoreset = "next_step"))]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        options: Option<Bound<'_, PyDict>>,
        autoreset: &str,
    ) -> PyResult<Self> {
        let mode = match autoreset {
            "next_step" => Autoreset::NextStep,
            "same_step" => Autoreset::SameStep,
            other => {
                return Err(PyValueError::new_err(format!(
                    "autoreset: expected \"next_step\" or \"same_step\", found {other:?}"
                )));
            }
        };
        let task = build_task(options.as_ref())?;
        let vec = catch(|| VecTickTask::new(task, num_envs, mode))?;
        let out = OutBuffers::new(num_envs, vec.task().obs_dim());
        let action_len = num_envs * vec.task().action_dim();
        let options = match options {
            Some(d) => d.copy()?.unbind(),
            None => PyDict::new(py).unbind(),
        };
        Ok(Self {
            vec,
            options,
            autoreset: autoreset.to_string(),
            actions: vec![0.0; action_len],
            out,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.vec.num_envs()
    }

    /// Length of one environment's action (one entry per acting joint).
    #[getter]
    fn action_dim(&self) -> usize {
        self.vec.task().action_dim()
    }

    /// The joints the agent acts on (1-based), in action order.
    #[getter]
    fn action_joints(&self) -> Vec<usize> {
        self.vec.task().options().action_joints.joints().to_vec()
    }

    /// Length of one environment's observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.vec.task().obs_dim()
    }

    /// "force" or "impulse".
    #[getter]
    fn target_kind(&self) -> &'static str {
        match self.vec.task().target_kind() {
            TargetKind::Force => "force",
            TargetKind::Impulse => "impulse",
        }
    }

    /// Resets every environment (in parallel, GIL released): environment i is seeded with
    /// ``seeds[i]`` first if given. Returns the observations (float32 (N, D), fresh).
    #[pyo3(signature = (seeds = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<Bound<'py, PyAny>>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seeds = seeds
            .map(|v| {
                v.iter()
                    .enumerate()
                    .map(|(i, s)| crate::convert::seed(&format!("seeds[{i}]"), s))
                    .collect::<PyResult<Vec<u64>>>()
            })
            .transpose()?;
        let (n, d) = (self.vec.num_envs(), self.vec.task().obs_dim());
        let obs = PyArray2::<f32>::zeros(py, [n, d], false);
        {
            let mut w = obs.readwrite();
            let slice = w.as_slice_mut()?;
            let v = &mut self.vec;
            py.detach(|| catch(|| v.reset(seeds.as_deref(), slice)))?;
        }
        Ok(obs)
    }

    /// Steps every environment (actions of shape (N, A), A the action's length; (N,) too when
    /// A = 1; finite) in parallel with the GIL released. Returns fresh arrays ``(obs (N, D)
    /// float32, rewards (3, N) float64: reward, reward_tau, reward_target; flags (2, N) bool:
    /// terminated, reset; final)`` where ``final`` is None unless an episode ended, else
    /// ``(final_obs (N, D) float32, peak_tau_Nm (N, 7), figures (2, N): peak_force_N,
    /// impulse_Ns; episode_steps (N,) uint64)``, valid where terminated.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (n, d) = (self.vec.num_envs(), self.vec.task().obs_dim());
        let a = self.vec.task().action_dim();
        if a == 1 {
            read_actions(actions, &[&[n, 1], &[n]], &mut self.actions)?;
        } else {
            read_actions(actions, &[&[n, a]], &mut self.actions)?;
        }
        if !self.vec.is_started() {
            return Err(PyRuntimeError::new_err(
                "step() called before reset(): call reset() first",
            ));
        }
        {
            let o = &mut self.out;
            let (reward, rest) = o.rewards.split_at_mut(n);
            let (reward_tau, reward_target) = rest.split_at_mut(n);
            let (terminated, reset) = o.flags.split_at_mut(n);
            let (peak_force_n, impulse_ns) = o.figures.split_at_mut(n);
            let out = VecOutput {
                obs: &mut o.obs,
                reward,
                reward_tau,
                reward_target,
                terminated,
                reset,
                final_obs: &mut o.final_obs,
                peak_tau_nm: &mut o.peak_tau,
                peak_force_n,
                impulse_ns,
                episode_steps: &mut o.steps,
            };
            let (v, a) = (&mut self.vec, &self.actions);
            py.detach(|| catch(|| v.step(a, out)))?;
        }
        let o = &self.out;
        let ended = o.flags[..n].iter().any(|&t| t);
        let last = if ended {
            PyTuple::new(
                py,
                [
                    fresh(py, &o.final_obs, [n, d])?,
                    fresh(py, &o.peak_tau, [n, DOF])?,
                    fresh(py, &o.figures, [2, n])?,
                    fresh1(py, &o.steps)?,
                ],
            )?
            .into_any()
        } else {
            py.None().into_bound(py)
        };
        PyTuple::new(
            py,
            [
                fresh(py, &o.obs, [n, d])?,
                fresh(py, &o.rewards, [3, n])?,
                fresh(py, &o.flags, [2, n])?,
                last,
            ],
        )
    }

    /// Every environment's state, ``[(seed_base, seeds_drawn, episode_seed, actions), ...]``:
    /// its seed stream and its episode in progress as the episode's seed and the actions taken
    /// since its reset. With :meth:`restore`, a batch that steps on as this one, bit for bit.
    /// RuntimeError before the first reset.
    fn state(&self) -> PyResult<Vec<SlotTuple>> {
        if !self.vec.is_started() {
            return Err(PyRuntimeError::new_err(
                "state() called before reset(): call reset() first",
            ));
        }
        let states = catch(|| self.vec.state())?;
        Ok(states
            .into_iter()
            .map(|s| (s.seeds.base, s.seeds.drawn, s.episode_seed, s.actions))
            .collect())
    }

    /// Restores :meth:`state`'s ``state`` (GIL released): each episode replayed from its seed
    /// through its actions. Returns the observations (float32 (N, D), fresh), the same as the
    /// batch whose state it was had. ValueError naming the entry if ``state`` is not a state
    /// of this batch (another length, a seed not its stream's, actions that end the episode);
    /// the batch is then unchanged.
    fn restore<'py>(
        &mut self,
        py: Python<'py>,
        state: Vec<SlotTuple>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let states: Vec<SlotState> = state
            .into_iter()
            .map(|(base, drawn, episode_seed, actions)| SlotState {
                seeds: EpisodeSeeds { base, drawn },
                episode_seed,
                actions,
            })
            .collect();
        let (n, d) = (self.vec.num_envs(), self.vec.task().obs_dim());
        let obs = PyArray2::<f32>::zeros(py, [n, d], false);
        {
            let mut w = obs.readwrite();
            let slice = w.as_slice_mut()?;
            let v = &mut self.vec;
            py.detach(|| catch(|| v.restore(&states, slice)))?;
        }
        Ok(obs)
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> (usize, Bound<'py, PyDict>, String) {
        (
            self.vec.num_envs(),
            self.options.bind(py).clone(),
            self.autoreset.clone(),
        )
    }

    fn __getstate__(&self) -> Vec<(u64, u64)> {
        self.vec.seeds().iter().map(|s| (s.base, s.drawn)).collect()
    }

    /// Restores the seed streams; the environments restart at the next reset or step.
    fn __setstate__(&mut self, state: Vec<(u64, u64)>) -> PyResult<()> {
        let seeds: Vec<EpisodeSeeds> = state
            .into_iter()
            .map(|(base, drawn)| EpisodeSeeds { base, drawn })
            .collect();
        Ok(catch(|| self.vec.set_seeds(&seeds))?)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "TickVecCore({}, {}, autoreset={:?})",
            self.vec.num_envs(),
            self.options.bind(py).repr()?,
            self.autoreset
        ))
    }
}
