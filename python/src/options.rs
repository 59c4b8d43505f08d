//! The options dict of the environment cores: Python keyword names (units in the names) to
//! `hammer_env::task` options. Unknown keys and wrong types are errors that name the key, what
//! was expected and what was found.

use std::path::PathBuf;

use hammer_env::Error;
use hammer_env::config::ConfigSource;
use hammer_env::task::{TargetKind, TaskOptions, TickOptions};
use pyo3::conversion::FromPyObjectOwned;
use pyo3::exceptions::{PyFileNotFoundError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Keys both environments take.
pub const TASK_KEYS: [&str; 19] = [
    "target_force_N",
    "target_impulse_Ns",
    "target_force_range_N",
    "target_impulse_range_Ns",
    "strike_speed_m_s",
    "reward_joints",
    "tau_weight",
    "target_weight",
    "randomize",
    "height_offset_m",
    "inclination_deg",
    "stiffness_scale_range",
    "sensor_noise",
    "privileged_obs",
    "replan_resets_plate",
    "preset",
    "experiment",
    "config_dir",
    "model",
];

/// Keys only the tick environments (`FR3Hammer-v0`, `FR3HammerClosedLoop-v0`) take.
pub const TICK_KEYS: [&str; 9] = [
    "window_before_s",
    "max_after_s",
    "settle_ticks",
    "tau7_max_Nm",
    "action_joints",
    "post_tau_max_Nm",
    "peak_window",
    "reward_joint_weights",
    "target_band",
];

/// The config source of a `config_dir` argument: the embedded defaults, or a directory whose
/// files override them file by file, checked as strictly as the CLI's `--config`
/// ([`ConfigSource::checked_dir`]): a missing directory is `FileNotFoundError`; a regular file,
/// an empty directory or one holding a misspelled config file name (`hammr.toml`) is a
/// `ConfigError` naming the path, never a silent run on the embedded defaults.
pub fn config_source(config_dir: Option<PathBuf>) -> PyResult<ConfigSource> {
    match config_dir {
        None => Ok(ConfigSource::embedded()),
        Some(dir) if !dir.exists() => Err(PyFileNotFoundError::new_err(format!(
            "config_dir: no such directory: {}; expected a directory holding at least one config file",
            dir.display()
        ))),
        Some(dir) => ConfigSource::checked_dir(dir).map_err(crate::errors::to_pyerr),
    }
}

/// Locks the output directory `out` (created if needed) as the CLI's `--out` is
/// ([`hammer_env::trace::DirLock`]): a second writer (a CLI run or another call) is refused
/// while this one writes it, and an unwritable directory fails before any work.
pub fn lock_out(out: Option<&std::path::Path>) -> PyResult<Option<hammer_env::trace::DirLock>> {
    out.map(hammer_env::trace::DirLock::acquire)
        .transpose()
        .map_err(crate::errors::to_pyerr)
}

fn get<'py, T: FromPyObjectOwned<'py>>(
    key: &str,
    v: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<T> {
    v.extract::<T>().map_err(|_| {
        let found = v
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".into());
        let repr = v.repr().map(|r| r.to_string()).unwrap_or_default();
        PyTypeError::new_err(format!("{key}: expected {what}, found {found} {repr}"))
    })
}

/// `v` as a real number (not a bool, not complex) for option `key`.
fn real(key: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    crate::convert::real(key, v, what)
}

/// `v` as a pair `(lo, hi)` of real numbers for option `key`.
fn pair(key: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<(f64, f64)> {
    let items: Vec<Bound<'_, PyAny>> = get(key, v, what)?;
    let [lo, hi] = items.as_slice() else {
        return Err(PyValueError::new_err(format!(
            "{key}: expected {what}, found {} values",
            items.len()
        )));
    };
    Ok((real(key, lo, what)?, real(key, hi, what)?))
}

/// `v` as a sequence of joint numbers (integers, not bools or floats such as 7.9).
fn joints(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    let what = "a sequence of joint numbers (int, 1..7)";
    if v.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{key}: expected {what}, found str {}",
            v.repr()?
        )));
    }
    let items: Vec<Bound<'_, PyAny>> = get(key, v, what)?;
    items
        .iter()
        .map(|j| {
            let n = crate::convert::integer(key, j, what)?;
            usize::try_from(n)
                .map_err(|_| PyValueError::new_err(format!("{key}: expected {what}, found {n}")))
        })
        .collect()
}

/// Parses `dict` into the shared options (starting from `defaults`) and, for the tick
/// environment (`tick = Some(..)`), its own options; returns them with the config source
/// (`model`: the embedded model, "fitted" by default, "fitted_v2", "fitted_v1" or "stiff";
/// `config_dir`: a directory of config files overriding it, file by file). Keys of the other environment and unknown keys raise
/// `TypeError` with the accepted keys.
pub fn parse(
    dict: Option<&Bound<'_, PyDict>>,
    mut task: TaskOptions,
    mut tick: Option<&mut TickOptions>,
) -> PyResult<(TaskOptions, ConfigSource)> {
    let mut source = ConfigSource::embedded();
    let mut model = None::<String>;
    let Some(d) = dict else {
        return Ok((task, source));
    };
    let (mut force, mut impulse) = (None::<f64>, None::<f64>);
    let (mut force_range, mut impulse_range) = (None::<(f64, f64)>, None::<(f64, f64)>);
    for (k, v) in d.iter() {
        let key: String = get("option name", &k, "a str")?;
        let k = key.as_str();
        if v.is_none() && k != "strike_speed_m_s" {
            continue;
        }
        match k {
            "target_force_N" => force = Some(real(k, &v, "a force in N (float)")?),
            "target_impulse_Ns" => impulse = Some(real(k, &v, "an impulse in N s (float)")?),
            "target_force_range_N" => {
                force_range = Some(pair(k, &v, "(lo, hi) in N")?);
            }
            "target_impulse_range_Ns" => {
                impulse_range = Some(pair(k, &v, "(lo, hi) in N s")?);
            }
            "strike_speed_m_s" => {
                task.strike_speed_m_s = if v.is_none() {
                    None
                } else {
                    Some(real(k, &v, "a speed in m/s (float) or None")?)
                };
            }
            "reward_joints" => {
                task.reward.joints = joints(k, &v)?;
            }
            "tau_weight" => task.reward.w_tau = real(k, &v, "a float")?,
            "target_weight" => task.reward.w_target = real(k, &v, "a float")?,
            "randomize" => task.randomize = get(k, &v, "a bool")?,
            "height_offset_m" => {
                task.randomization.height_offset_m = real(k, &v, "a half-width in m (float)")?;
            }
            "inclination_deg" => {
                task.randomization.inclination_deg = real(k, &v, "a half-width in deg (float)")?;
            }
            "stiffness_scale_range" => {
                let (a, b) = pair(k, &v, "(lo, hi), dimensionless")?;
                task.randomization.stiffness_scale = [a, b];
            }
            "sensor_noise" => task.sensor_noise = get(k, &v, "a bool")?,
            "privileged_obs" => task.privileged_obs = get(k, &v, "a bool")?,
            "replan_resets_plate" => task.replan_resets_plate = get(k, &v, "a bool")?,
            "preset" => task.preset = get(k, &v, "a preset name (str)")?,
            "experiment" => task.experiment = get(k, &v, "an experiment name (str)")?,
            "config_dir" => {
                let dir: PathBuf = get(k, &v, "a directory path (str or os.PathLike)")?;
                source = config_source(Some(dir))?;
            }
            "model" => model = Some(get(k, &v, "a model name (str)")?),
            _ => {
                let Some(t) = tick.as_deref_mut().filter(|_| TICK_KEYS.contains(&k)) else {
                    let mut keys: Vec<&str> = TASK_KEYS.to_vec();
                    if tick.is_some() {
                        keys.extend(TICK_KEYS);
                    }
                    return Err(PyTypeError::new_err(format!(
                        "unknown option {k:?}: expected one of {keys:?}"
                    )));
                };
                match k {
                    "window_before_s" => t.window_before_s = real(k, &v, "a time in s")?,
                    "max_after_s" => t.max_after_s = real(k, &v, "a time in s")?,
                    "settle_ticks" => {
                        let what = "a tick count (int >= 0)";
                        let n = crate::convert::integer(k, &v, what)?;
                        t.settle_ticks = n.try_into().map_err(|_| {
                            PyValueError::new_err(format!("{k}: expected {what}, found {n}"))
                        })?;
                    }
                    "action_joints" => {
                        t.action_joints = hammer_env::task::ActionJoints::new(joints(k, &v)?)
                            .map_err(crate::errors::to_pyerr)?;
                    }
                    "post_tau_max_Nm" => t.post_tau_max_nm = real(k, &v, "a torque in N m")?,
                    "target_band" => {
                        t.target_band = real(k, &v, "a relative half-width (float)")?;
                    }
                    "peak_window" => {
                        let name: String = get(k, &v, "\"m2m3\" or \"reaction\" (str)")?;
                        t.peak_window = hammer_env::task::PeakWindow::from_name(&name)
                            .map_err(crate::errors::to_pyerr)?;
                    }
                    "reward_joint_weights" => {
                        let what = "a sequence of 7 weights (float, joints 1-7)";
                        let items: Vec<Bound<'_, PyAny>> = get(k, &v, what)?;
                        if items.len() != t.joint_weights.len() {
                            return Err(PyValueError::new_err(format!(
                                "{k}: expected {what}, found {} values",
                                items.len()
                            )));
                        }
                        for (w, item) in t.joint_weights.iter_mut().zip(&items) {
                            *w = real(k, item, what)?;
                        }
                    }
                    _ => t.tau7_max_nm = real(k, &v, "a torque in N m")?,
                }
            }
        }
    }
    if let Some(m) = model {
        source = source
            .with_model(&m)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    if (force.is_some() || force_range.is_some()) && (impulse.is_some() || impulse_range.is_some())
    {
        return Err(PyValueError::new_err(
            "target: expected a force target (target_force_N, target_force_range_N) or an \
             impulse target (target_impulse_Ns, target_impulse_range_Ns), found both",
        ));
    }
    if impulse.is_some() || impulse_range.is_some() {
        task.target_kind = TargetKind::Impulse;
        task.target = impulse.or(impulse_range.map(|r| r.0)).unwrap_or(1.5);
        task.target_range = impulse_range.map(|(a, b)| [a, b]);
    } else {
        task.target_kind = TargetKind::Force;
        if let Some(f) = force {
            task.target = f;
        }
        task.target_range = force_range.map(|(a, b)| [a, b]);
    }
    Ok((task, source))
}

/// The Python keyword name of an option named by `hammer_env::task`'s validation.
fn python_name(what: &str) -> &str {
    match what {
        "target_force_n" => "target_force_N",
        "target_impulse_ns" => "target_impulse_Ns",
        "target_force_range_n" => "target_force_range_N",
        "target_impulse_range_ns" => "target_impulse_range_Ns",
        "tau7_max_nm" => "tau7_max_Nm",
        "post_tau_max_nm" => "post_tau_max_Nm",
        "joint_weights" => "reward_joint_weights",
        "reward.w_tau" => "tau_weight",
        "reward.w_target" => "target_weight",
        "randomization.height_offset_m" => "height_offset_m",
        "randomization.inclination_deg" => "inclination_deg",
        "randomization.stiffness_scale" => "stiffness_scale_range",
        other => other,
    }
}

/// `e` with the option it names spelled as the Python keyword argument.
pub fn with_python_names(e: Error) -> Error {
    match e {
        Error::InvalidArgument { what, message } => Error::InvalidArgument {
            what: python_name(&what).to_string(),
            message,
        },
        Error::NonFinite { what, index, value } => Error::NonFinite {
            what: python_name(&what).to_string(),
            index,
            value,
        },
        other => other,
    }
}
