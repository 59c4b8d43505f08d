//! The analytic FR3 model (`hammer_env::model`) and the rapier forward dynamics, on numpy arrays.
//!
//! Conventions: SI units (m, rad, rad/s, rad/s^2, N m, kg m^2); the world frame is the FR3 base
//! (link0) frame with gravity (0, 0, -9.81) m/s^2; the flange is the FR3 link8 frame.

use std::sync::OnceLock;

use hammer_env::config::ConfigSource;
use hammer_env::model::{self, DOF, RobotModel};
use hammer_env::world;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{joint_vec, matrix, vector};
use crate::errors::{HammerError, SimulationError, catch};

/// The FR3 of the embedded `configs/fr3.toml`, loaded once.
pub fn fr3() -> PyResult<&'static RobotModel> {
    static MODEL: OnceLock<Result<RobotModel, String>> = OnceLock::new();
    MODEL
        .get_or_init(|| RobotModel::load(&ConfigSource::embedded()).map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|e| HammerError::new_err(format!("the embedded FR3 model is invalid: {e}")))
}

/// `values`, the result of `func` on `args`, if finite; else a ValueError naming the function
/// and the arguments: finite but huge inputs (`qd = 1e200` squared) overflow to inf or NaN.
fn finite_result(func: &str, args: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "{func}: {args}: expected values whose result is finite, found a result that \
             overflows ({func}[{i}] = {}); the inputs are far beyond the FR3's range",
            crate::errors::py_float(values[i])
        ))),
    }
}

/// A flange pose as returned to Python: position (3,) and rotation (3, 3).
type Pose<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Pose of the flange (link8) in the world (base) frame.
///
/// Args:
///     q: joint positions (7,), rad.
///
/// Returns:
///     (position, rotation): position (3,) of the flange origin in the world frame (m), and
///     rotation (3, 3) whose columns are the flange axes in the world frame, so that
///     p_world = rotation @ p_flange + position.
///
/// Raises:
///     ValueError: q is not 7 finite numbers.
#[pyfunction]
#[pyo3(signature = (q))]
pub fn forward_kinematics<'py>(py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Pose<'py>> {
    let q = joint_vec("q", q)?;
    let m = fr3()?;
    let pose = catch(|| Ok(model::forward_kinematics(m, &q)))?;
    Ok((
        vector(py, pose.position.as_slice()),
        matrix(py, 3, 3, |i, j| pose.rotation[(i, j)]),
    ))
}

/// Geometric Jacobian of the flange origin, world-aligned.
///
/// Args:
///     q: joint positions (7,), rad.
///
/// Returns:
///     J (6, 7): rows [v; w], the linear velocity of the flange origin (m/s) and the angular
///     velocity of the flange (rad/s), both in world axes, per joint velocity (rad/s):
///     [v; w] = J @ qd.
///
/// Raises:
///     ValueError: q is not 7 finite numbers.
#[pyfunction]
#[pyo3(signature = (q))]
pub fn jacobian<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let q = joint_vec("q", q)?;
    let m = fr3()?;
    let j = catch(|| Ok(model::flange_jacobian(m, &q)))?;
    Ok(matrix(py, 6, DOF, |r, c| j[(r, c)]))
}

/// Gravity torque g(q) of the bare arm.
///
/// Args:
///     q: joint positions (7,), rad.
///
/// Returns:
///     g (7,), N m: the joint torques that hold the arm still at q under gravity
///     (0, 0, -9.81) m/s^2 in the world frame.
///
/// Raises:
///     ValueError: q is not 7 finite numbers.
#[pyfunction]
#[pyo3(signature = (q))]
pub fn gravity<'py>(py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let q = joint_vec("q", q)?;
    let m = fr3()?;
    let g = catch(|| Ok(model::gravity(m, &q)))?;
    Ok(vector(py, g.as_slice()))
}

/// Coriolis and centrifugal torques C(q, qd) qd of the bare arm.
///
/// Args:
///     q: joint positions (7,), rad.
///     qd: joint velocities (7,), rad/s.
///
/// Returns:
///     C(q, qd) @ qd (7,), N m (no gravity).
///
/// Raises:
///     ValueError: q or qd is not 7 finite numbers, or so large that the result overflows.
#[pyfunction]
#[pyo3(signature = (q, qd))]
pub fn coriolis<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, qd) = (joint_vec("q", q)?, joint_vec("qd", qd)?);
    let m = fr3()?;
    let c = catch(|| Ok(model::coriolis(m, &q, &qd)))?;
    finite_result("coriolis", "q, qd", c.as_slice())?;
    Ok(vector(py, c.as_slice()))
}

/// Joint-space mass matrix M(q) of the bare arm (CRBA).
///
/// Args:
///     q: joint positions (7,), rad.
///
/// Returns:
///     M (7, 7), kg m^2 (symmetric positive definite): kinetic energy = 0.5 qd @ M @ qd.
///
/// Raises:
///     ValueError: q is not 7 finite numbers.
#[pyfunction]
#[pyo3(signature = (q))]
pub fn mass_matrix<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let q = joint_vec("q", q)?;
    let m = fr3()?;
    let mm = catch(|| Ok(model::mass_matrix(m, &q)))?;
    Ok(matrix(py, DOF, DOF, |i, j| mm[(i, j)]))
}

/// Inverse dynamics of the bare arm (RNEA): tau = M(q) qdd + C(q, qd) qd + g(q).
///
/// Args:
///     q: joint positions (7,), rad.
///     qd: joint velocities (7,), rad/s.
///     qdd: joint accelerations (7,), rad/s^2.
///
/// Returns:
///     tau (7,), N m: the joint torques (gravity included) that produce qdd.
///
/// Raises:
///     ValueError: an argument is not 7 finite numbers.
#[pyfunction]
#[pyo3(signature = (q, qd, qdd))]
pub fn inverse_dynamics<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    qdd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, qd, qdd) = (
        joint_vec("q", q)?,
        joint_vec("qd", qd)?,
        joint_vec("qdd", qdd)?,
    );
    let m = fr3()?;
    let tau = catch(|| Ok(model::rnea(m, &q, &qd, &qdd)))?;
    finite_result("inverse_dynamics", "q, qd, qdd", tau.as_slice())?;
    Ok(vector(py, tau.as_slice()))
}

/// Forward dynamics of the bare arm (no hammer, no load cell), computed by the rapier world.
///
/// One rapier multibody step of 1e-7 s from (q, qd) under tau: qdd = (qd(h) - qd) / h. It agrees
/// with numpy.linalg.solve(mass_matrix(q), tau - coriolis(q, qd) - gravity(q)) to about 1e-3
/// relative. Releases the GIL.
///
/// Args:
///     q: joint positions (7,), rad.
///     qd: joint velocities (7,), rad/s.
///     tau: joint torques (7,), N m, gravity not compensated.
///
/// Returns:
///     qdd (7,), rad/s^2.
///
/// Raises:
///     ValueError: an argument is not 7 finite numbers.
///     SimulationError: the step gave non-finite accelerations (inputs far too large).
#[pyfunction]
#[pyo3(signature = (q, qd, tau))]
pub fn forward_dynamics<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, qd, tau) = (
        joint_vec("q", q)?,
        joint_vec("qd", qd)?,
        joint_vec("tau", tau)?,
    );
    let m = fr3()?;
    let qdd = py
        .detach(|| catch(|| world::forward_dynamics(m, &q, &qd, &tau)))
        .map_err(PyErr::from)?;
    if let Some(i) = qdd.iter().position(|v| !v.is_finite()) {
        return Err(SimulationError::new_err(format!(
            "forward_dynamics: the rapier step gave a non-finite acceleration (qdd[{i}] = {}); \
             the inputs are beyond what the world can integrate",
            qdd[i]
        )));
    }
    Ok(vector(py, qdd.as_slice()))
}
