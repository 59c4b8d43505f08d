//! The exception tree of `hammer_gym` and the one mapping from [`hammer_env::Error`].
//!
//! | Rust                                    | Python                                   |
//! |-----------------------------------------|------------------------------------------|
//! | `Error::Config { file, key, message }`  | `ConfigError` (attributes `file`, `key`, `detail`) |
//! | `Error::Shape`, `NonFinite`, `InvalidArgument` | `ValueError`                      |
//! | `Error::Diverged`, `Infeasible`         | `SimulationError`                        |
//! | `Error::Io`                             | `OSError` (`FileNotFoundError`, ... by errno) |
//! | anything newer, a caught Rust panic     | `HammerError`                            |

use std::panic::{AssertUnwindSafe, catch_unwind};

use hammer_env::Error;
use pyo3::exceptions::{PyException, PyOSError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    hammer_gym,
    HammerError,
    PyException,
    "Base class of the errors raised by the hammer-gym simulator (shape and finiteness problems \
     of inputs are ValueError)."
);
pyo3::create_exception!(
    hammer_gym,
    ConfigError,
    HammerError,
    "A configuration file could not be parsed or holds an invalid value. The message reads \
     `file: key: what was expected and found`; the attributes `file`, `key` and `detail` hold the \
     three parts."
);
pyo3::create_exception!(
    hammer_gym,
    SimulationError,
    HammerError,
    "The simulation diverged (non-finite state) or the request is infeasible (e.g. an unreachable \
     strike)."
);

/// Adds the exception classes to module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("HammerError", py.get_type::<HammerError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}

/// Formats a float as Python's `repr` does for the non-finite values (`nan`, `inf`, `-inf`).
pub(crate) fn py_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

/// The one mapping from the simulator's error to a Python exception.
pub fn to_pyerr(e: Error) -> PyErr {
    match e {
        Error::Config { file, key, message } => {
            let file = file.display().to_string();
            let text = format!("{file}: {key}: {message}");
            Python::attach(|py| {
                let err = ConfigError::new_err(text);
                let value = err.value(py);
                let set = value
                    .setattr("file", file)
                    .and_then(|_| value.setattr("key", key))
                    .and_then(|_| value.setattr("detail", message));
                match set {
                    Ok(()) => err,
                    Err(other) => other,
                }
            })
        }
        Error::NonFinite { what, index, value } => PyValueError::new_err(format!(
            "{what}: expected finite values, found {} at index {index}",
            py_float(value)
        )),
        e @ Error::Shape { .. } => PyValueError::new_err(e.to_string()),
        // `what: message`, the same form as the shape errors (the Display adds "invalid argument").
        Error::InvalidArgument { what, message } => {
            PyValueError::new_err(format!("{what}: {message}"))
        }
        e @ (Error::Diverged { .. } | Error::Infeasible(_)) => {
            SimulationError::new_err(e.to_string())
        }
        Error::Io { path, source } => {
            let file = path.display().to_string();
            match source.raw_os_error() {
                // OSError(errno, strerror, filename) picks the subclass (FileNotFoundError, ...).
                Some(errno) => PyOSError::new_err((errno, source.to_string(), file)),
                None => PyOSError::new_err(format!("{file}: {source}")),
            }
        }
        e => HammerError::new_err(e.to_string()),
    }
}

/// Why a call into the simulator failed: its own error, or a panic caught at the boundary.
pub enum Failure {
    /// An error returned by `hammer_env`.
    Core(Error),
    /// A panic inside the simulator (a bug), with its message.
    Panic(String),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Core(e)
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> Self {
        match f {
            Failure::Core(e) => to_pyerr(e),
            Failure::Panic(msg) => HammerError::new_err(format!(
                "internal error in the simulator (please report): {msg}"
            )),
        }
    }
}

/// Runs `f`, turning a panic into [`Failure::Panic`] so that no Rust panic reaches Python.
/// Needs no GIL, so it can run inside `py.detach`.
pub fn catch<T>(f: impl FnOnce() -> hammer_env::Result<T>) -> Result<T, Failure> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(Failure::Core),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(Failure::Panic(msg))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_values_print_as_python_does() {
        assert_eq!(py_float(f64::NAN), "nan");
        assert_eq!(py_float(f64::INFINITY), "inf");
        assert_eq!(py_float(f64::NEG_INFINITY), "-inf");
        assert_eq!(py_float(1.5), "1.5");
    }

    #[test]
    fn catch_turns_a_panic_into_a_failure() {
        let r: Result<(), Failure> = catch(|| panic!("boom"));
        assert!(matches!(r, Err(Failure::Panic(m)) if m == "boom"));
        let r = catch(|| Err::<(), _>(Error::Infeasible("x".into())));
        assert!(matches!(r, Err(Failure::Core(Error::Infeasible(_)))));
        assert!(matches!(catch(|| Ok(3)), Ok(3)));
    }
}
