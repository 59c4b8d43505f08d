//! `ForceLoop`: the robot's force loop ([`hammer_env::task::ForceLoop`]) on N targets struck
//! together, for the pulse environments' cores (`hammer_gym.envs.pulse_adapt.hold_force`). The
//! strikes stay in Python: the loop says where to strike next and takes the figures struck.

use hammer_env::task::{ForceLoop, ForceLoopParams};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// N targets' force loops ([`ForceLoopParams::robot`]), struck together round by round: a
/// target that is done is struck on with the others but its loop ignores the figure, so N
/// targets struck together give what each struck alone gives.
#[pyclass(module = "hammer_gym._core", name = "ForceLoop")]
pub struct PyForceLoop {
    loops: Vec<ForceLoop>,
    /// The speeds of each round struck so far (rounds x N, m/s).
    tried: Vec<Vec<f64>>,
    max_strikes: usize,
}

#[pymethods]
impl PyForceLoop {
    /// The most strikes of the robot's force loop by default.
    #[classattr]
    const ROBOT_STRIKES: usize = ForceLoopParams::ROBOT_STRIKES;

    /// Loops to `targets` (N, > 0) from `start_speeds` (N, m/s), each until its figure is within
    /// `tolerance` (relative) of its target, at most `max_strikes` strikes.
    #[new]
    #[pyo3(signature = (start_speeds, targets, tolerance, max_strikes = ForceLoopParams::ROBOT_STRIKES))]
    fn new(
        start_speeds: Vec<f64>,
        targets: Vec<f64>,
        tolerance: f64,
        max_strikes: usize,
    ) -> PyResult<Self> {
        if start_speeds.len() != targets.len() {
            return Err(PyValueError::new_err(format!(
                "start_speeds: expected one per target ({}), found {}",
                targets.len(),
                start_speeds.len()
            )));
        }
        if max_strikes == 0 {
            return Err(PyValueError::new_err(
                "max_strikes: expected at least 1, found 0",
            ));
        }
        if tolerance.is_nan() || tolerance < 0.0 {
            return Err(PyValueError::new_err(format!(
                "tolerance: expected a relative error >= 0, found {tolerance}"
            )));
        }
        if let Some(t) = targets.iter().find(|t| !t.is_finite() || **t <= 0.0) {
            return Err(PyValueError::new_err(format!(
                "targets: expected positive finite figures, found {t}"
            )));
        }
        let params = ForceLoopParams::robot(tolerance, max_strikes);
        Ok(Self {
            loops: start_speeds
                .iter()
                .zip(&targets)
                .map(|(&v, &t)| ForceLoop::new(params, v, t))
                .collect(),
            tried: Vec::with_capacity(max_strikes),
            max_strikes,
        })
    }

    /// Whether every target's loop is done.
    #[getter]
    fn done(&self) -> bool {
        self.loops.iter().all(ForceLoop::done)
    }

    /// The speeds of the next round (N, m/s).
    fn speeds(&self) -> Vec<f64> {
        self.loops.iter().map(ForceLoop::speed).collect()
    }

    /// Takes the figures (N) struck at [`Self::speeds`] (not `> 0`: a miss).
    fn observe(&mut self, figures: Vec<f64>) -> PyResult<()> {
        if figures.len() != self.loops.len() {
            return Err(PyValueError::new_err(format!(
                "figures: expected one per target ({}), found {}",
                self.loops.len(),
                figures.len()
            )));
        }
        if self.done() {
            return Err(PyValueError::new_err(
                "observe: every loop is done (check done before striking)",
            ));
        }
        self.tried.push(self.speeds());
        for (l, f) in self.loops.iter_mut().zip(figures) {
            l.observe(f);
        }
        Ok(())
    }

    /// Per target, the index of the strike nearest its target (0 if none hit).
    fn chosen(&self) -> Vec<usize> {
        self.loops.iter().map(|l| l.chosen().unwrap_or(0)).collect()
    }

    /// Per target, the strikes its loop spent.
    fn strikes(&self) -> Vec<usize> {
        self.loops.iter().map(ForceLoop::strikes).collect()
    }

    /// The speeds of each round (max_strikes rows of N, m/s; NaN for rounds not struck).
    fn tried(&self) -> Vec<Vec<f64>> {
        let n = self.loops.len();
        (0..self.max_strikes)
            .map(|k| {
                self.tried
                    .get(k)
                    .cloned()
                    .unwrap_or_else(|| vec![f64::NAN; n])
            })
            .collect()
    }
}
