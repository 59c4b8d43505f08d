//! `PulseVecCore`: N strikes of the pulse task in parallel (`hammer_env::task::VecPulseTask`,
//! rayon, the GIL released), the core of `hammer_gym.vector.FR3HammerPulseVectorEnv`.
//!
//! The next episodes' seeds come with the actions (drawn in Python as a single
//! `FR3HammerPulse` draws them), so a batch reproduces single environments bit for bit.

use hammer_env::task::{ACTION_DIM, PulseVecOutput, VecPulseTask};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::py_shape;
use crate::errors::{catch, to_pyerr};

/// N one-decision strikes run in parallel on all cores (rayon, GIL released).
///
/// Args:
///     num_envs: number of environments (>= 1).
///     options: as for ``PulseEnvCore``.
#[pyclass(module = "hammer_gym._core", name = "PulseVecCore")]
pub struct PulseVecCore {
    vec: VecPulseTask,
    options: Py<PyDict>,
}

fn seeds(what: &str, v: &[Bound<'_, PyAny>]) -> PyResult<Vec<u64>> {
    v.iter()
        .enumerate()
        .map(|(i, s)| crate::convert::seed(&format!("{what}[{i}]"), s))
        .collect()
}

#[pymethods]
impl PulseVecCore {
    #[new]
    #[pyo3(signature = (num_envs, options = None))]
    fn new(py: Python<'_>, num_envs: usize, options: Option<Bound<'_, PyDict>>) -> PyResult<Self> {
        let task = crate::pulse::build_task(options.as_ref())?;
        let vec = catch(|| VecPulseTask::new(task, num_envs))?;
        let options = match options {
            Some(d) => d.copy()?.unbind(),
            None => PyDict::new(py).unbind(),
        };
        Ok(Self { vec, options })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.vec.num_envs()
    }

    /// Length of one environment's observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.vec.task().obs_dim()
    }

    /// Whether strikes start from the cached trial at the start of M2 (a fixed task).
    #[getter]
    fn caches_m2_start(&self) -> bool {
        self.vec.task().caches_m2_start()
    }

    /// Starts environment i's episode with ``seeds[i]``; returns the observations (float32
    /// (N, D), fresh).
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seeds = self::seeds("seeds", &seeds)?;
        let (n, d) = (self.vec.num_envs(), self.vec.task().obs_dim());
        let obs = PyArray2::<f32>::zeros(py, [n, d], false);
        {
            let mut w = obs.readwrite();
            let slice = w.as_slice_mut()?;
            let v = &mut self.vec;
            py.detach(|| catch(|| v.reset(&seeds, slice)))?;
        }
        Ok(obs)
    }

    /// Strikes every environment (actions (N, 5), real and finite) in parallel with the GIL
    /// released, then starts the next episodes with ``next_seeds`` (N ints; None: reset before
    /// striking again). Returns fresh arrays ``(obs (N, D) float32: the next episodes'; rewards
    /// (3, N): reward, reward_tau, reward_target; peak_tau_Nm (N, 7); figures (3, N):
    /// peak_force_N, impulse_Ns, contact_time_s (the first contact from the trial's start; NaN
    /// without contact); params (N, 5): alpha, gamma, t_margin, beta, zeta in SI units;
    /// seeds (N,) uint64: the struck episodes')``.
    #[pyo3(signature = (actions, next_seeds = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        next_seeds: Option<Vec<Bound<'py, PyAny>>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.run(py, actions, None, next_seeds)
    }

    /// As :meth:`step` with physical values (N, 5: alpha N m, gamma 1/s, t_margin s, beta N,
    /// zeta 1/s) in place of actions and, with ``speeds_m_s`` (N floats), each strike replanned
    /// at its face speed (from rest). The core of ``FR3HammerPulseHeld-v0``'s batch.
    #[pyo3(signature = (values, speeds_m_s = None, next_seeds = None))]
    fn strike<'py>(
        &mut self,
        py: Python<'py>,
        values: &Bound<'py, PyAny>,
        speeds_m_s: Option<Vec<f64>>,
        next_seeds: Option<Vec<Bound<'py, PyAny>>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.run(py, values, Some(speeds_m_s), next_seeds)
    }

    /// The plan's face speed at impact (m/s).
    #[getter]
    fn base_speed_m_s(&self) -> f64 {
        self.vec.task().base_speed()
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> (usize, Bound<'py, PyDict>) {
        (self.vec.num_envs(), self.options.bind(py).clone())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "PulseVecCore({}, {})",
            self.vec.num_envs(),
            self.options.bind(py).repr()?
        ))
    }
}

impl PulseVecCore {
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        physical: Option<Option<Vec<f64>>>,
        next_seeds: Option<Vec<Bound<'py, PyAny>>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (n, d) = (self.vec.num_envs(), self.vec.task().obs_dim());
        let array = crate::convert::real_array(
            "actions",
            actions,
            &format!("an array of shape ({n}, {ACTION_DIM})"),
        )?;
        if array.shape() != [n, ACTION_DIM] {
            return Err(to_pyerr(hammer_env::Error::Shape {
                what: "actions".into(),
                expected: format!("shape {}", py_shape(&[n, ACTION_DIM])),
                found: py_shape(array.shape()),
            }));
        }
        let a: Vec<f64> = array.as_array().iter().copied().collect();
        let next = next_seeds
            .map(|v| self::seeds("next_seeds", &v))
            .transpose()?;
        let obs = PyArray2::<f32>::zeros(py, [n, d], false);
        let rewards = PyArray2::<f64>::zeros(py, [3, n], false);
        let peak = PyArray2::<f64>::zeros(py, [n, 7], false);
        let figures = PyArray2::<f64>::zeros(py, [3, n], false);
        let params = PyArray2::<f64>::zeros(py, [n, ACTION_DIM], false);
        let struck = PyArray1::<u64>::zeros(py, n, false);
        {
            let (mut o, mut r, mut p, mut f, mut q, mut s) = (
                obs.readwrite(),
                rewards.readwrite(),
                peak.readwrite(),
                figures.readwrite(),
                params.readwrite(),
                struck.readwrite(),
            );
            let (reward, rest) = r.as_slice_mut()?.split_at_mut(n);
            let (reward_tau, reward_target) = rest.split_at_mut(n);
            let (peak_force_n, rest) = f.as_slice_mut()?.split_at_mut(n);
            let (impulse_ns, contact_time_s) = rest.split_at_mut(n);
            let out = PulseVecOutput {
                obs: o.as_slice_mut()?,
                reward,
                reward_tau,
                reward_target,
                peak_tau_nm: p.as_slice_mut()?,
                peak_force_n,
                impulse_ns,
                contact_time_s,
                params: q.as_slice_mut()?,
                seeds: s.as_slice_mut()?,
            };
            let v = &mut self.vec;
            py.detach(|| {
                catch(|| match &physical {
                    None => v.step(&a, next.as_deref(), out),
                    Some(speeds) => v.strike(&a, speeds.as_deref(), next.as_deref(), out),
                })
            })?;
        }
        PyTuple::new(
            py,
            [
                obs.into_any(),
                rewards.into_any(),
                peak.into_any(),
                figures.into_any(),
                params.into_any(),
                struck.into_any(),
            ],
        )
    }
}
