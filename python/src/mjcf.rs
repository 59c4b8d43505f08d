//! `export_mjcf()` and `strike_plan()`: the scene as MuJoCo XML and the PD strike of
//! `hammer simulate` as arrays, so that the same strike can be stepped in MuJoCo
//! (`scripts/mujoco_strike.py`).

use std::path::PathBuf;

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_env::controller::Gains;
use hammer_env::hammer::HammerParams;
use hammer_env::model::RobotModel;
use hammer_env::sim_params::SimParams;
use hammer_env::strike::{StrikeParams, StrikePlan};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{matrix, vector};
use crate::errors::catch;

fn source(config_dir: Option<PathBuf>, model: Option<&str>) -> PyResult<ConfigSource> {
    let s = crate::options::config_source(config_dir)?;
    match model {
        None => Ok(s),
        Some(m) => Ok(catch(|| s.with_model(m))?),
    }
}

/// The FR3, the hammer and the load cell of the configs as a MuJoCo scene (MJCF XML), as
/// `hammer export-mjcf` writes it.
///
/// Bodies `link0` .. `link7`, `flange`, `hammer`, `plate`; hinges `joint1` .. `joint7` (and
/// `grip` for a gripped hammer), the slide `loadcell`, motors `motor1` .. `motor7`, sites
/// `flange`, `face`, `surface`, keyframe `impact`. Not exported: the gearbox, the joint-torque
/// sensors, the torque interface and the grip's slip (docs/benchmarks.md, "The MuJoCo scene").
///
/// Args:
///     config_dir: directory whose `*.toml` files replace the embedded defaults file by file
///         (None: the embedded defaults only).
///     model: the embedded model under config_dir, "fitted" (default), "fitted_v2",
///         "fitted_v1" or "stiff".
///
/// Returns:
///     The XML document (str), for `mujoco.MjModel.from_xml_string`.
///
/// Raises:
///     FileNotFoundError: config_dir is not a directory.
///     ConfigError: a config file is malformed (the message names the file and the key).
///     ValueError: model is not a known model.
#[pyfunction]
#[pyo3(signature = (config_dir = None, model = None))]
pub fn export_mjcf(config_dir: Option<PathBuf>, model: Option<String>) -> PyResult<String> {
    let s = source(config_dir, model.as_deref())?;
    Ok(catch(|| hammer_env::mjcf::export(&s))?)
}

/// The PD strike of `hammer simulate` (`strike.toml`'s plan, Table I gains of `gains.toml`) at its control ticks.
///
/// Args:
///     config_dir: as for `export_mjcf`.
///     model: as for `export_mjcf`.
///
/// Returns:
///     dict with `t` (n,) tick times (s), `q_des` and `qd_des` (n, 7) the plan at the ticks (rad,
///     rad/s), `kp` and `kd` (7,) the gains (N m/rad, N m s/rad), `control_period` (s), `t_end`
///     (s), `strike_start` (s, start of the constant-velocity phase), `q_impact` and `qd_strike`
///     (7,), and the torque interface of `sim.toml`: `rate_limiter`, `torque_limits`,
///     `gravity_compensation` (bool), `lowpass_cutoff_hz`, `max_delta` (7,) the largest command
///     change per tick (N m) and `tau_max` (7,) (N m).
///
/// Raises:
///     FileNotFoundError, ConfigError, ValueError: as for `export_mjcf`.
///     SimulationError: the strike is infeasible.
#[pyfunction]
#[pyo3(signature = (config_dir = None, model = None))]
pub fn strike_plan<'py>(
    py: Python<'py>,
    config_dir: Option<PathBuf>,
    model: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = source(config_dir, model.as_deref())?;
    let (robot, plan, params, sim, gains) = catch(|| {
        let robot = RobotModel::load(&s)?;
        let hammer = HammerParams::load(&s)?;
        let params = StrikeParams::load(&s)?;
        let sim = SimParams::load(&s)?;
        let plan = StrikePlan::new(&robot, &hammer, &params)?;
        Ok((robot, plan, params, sim, Gains::load(&s)?))
    })?;
    let period = sim.control.period;
    let n = (params.t_end / period).round() as usize;
    let ticks: Vec<(f64, _)> = (0..n)
        .map(|k| {
            let t = k as f64 * period;
            (t, plan.eval(t))
        })
        .collect();
    let (kp, kd) = (gains.kp(), gains.kd());
    let ti = &sim.torque_interface;
    let iface = hammer_env::torque_interface::TorqueInterface::new(&robot, *ti, period);
    let d = PyDict::new(py);
    let t: Vec<f64> = ticks.iter().map(|(t, _)| *t).collect();
    d.set_item("t", PyArray1::from_vec(py, t))?;
    d.set_item("q_des", matrix(py, n, 7, |i, j| ticks[i].1.0[j]))?;
    d.set_item("qd_des", matrix(py, n, 7, |i, j| ticks[i].1.1[j]))?;
    d.set_item("kp", vector(py, kp.as_slice()))?;
    d.set_item("kd", vector(py, kd.as_slice()))?;
    d.set_item("control_period", period)?;
    d.set_item("t_end", params.t_end)?;
    d.set_item("strike_start", plan.strike_start())?;
    d.set_item("q_impact", vector(py, plan.q_impact.as_slice()))?;
    d.set_item("qd_strike", vector(py, plan.qd_strike.as_slice()))?;
    d.set_item("rate_limiter", ti.rate_limiter)?;
    d.set_item("torque_limits", ti.torque_limits)?;
    d.set_item("gravity_compensation", ti.gravity_compensation)?;
    d.set_item("lowpass_cutoff_hz", ti.lowpass_cutoff_hz)?;
    d.set_item("max_delta", vector(py, iface.max_delta.as_slice()))?;
    d.set_item("tau_max", vector(py, iface.tau_max.as_slice()))?;
    Ok(d)
}
