//! The one error type of the `hammer-env` crate.

use std::path::PathBuf;

/// Everything that can go wrong in the simulator, with enough context to act on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration file could not be read, parsed, or holds an invalid value.
    #[error("{file}: {key}: {message}")]
    Config {
        /// The file (or `<embedded>/name.toml` for the built-in defaults).
        file: PathBuf,
        /// The dotted key path, e.g. `link[3].mass`.
        key: String,
        /// What was expected and what was found.
        message: String,
    },
    /// An input array has the wrong shape.
    #[error("{what}: expected {expected}, found {found}")]
    Shape {
        /// Which argument.
        what: String,
        /// The expected shape.
        expected: String,
        /// The shape that was passed.
        found: String,
    },
    /// An input holds NaN or infinity.
    #[error("{what}: expected finite values, found {value} at index {index}")]
    NonFinite {
        /// Which argument.
        what: String,
        /// Index of the first bad entry.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// The simulation diverged (non-finite state); the episode cannot continue.
    #[error("simulation diverged at t = {time_s} s: {detail}")]
    Diverged {
        /// Simulated time of the failure.
        time_s: f64,
        /// What was non-finite.
        detail: String,
    },
    /// A request that cannot be met (e.g. an unreachable strike, a velocity beyond the limits).
    #[error("infeasible: {0}")]
    Infeasible(String),
    /// An invalid argument that is not a shape or finiteness problem.
    #[error("invalid argument {what}: {message}")]
    InvalidArgument {
        /// Which argument.
        what: String,
        /// What was expected and what was found.
        message: String,
    },
    /// Another run holds the lock of the output directory ([`crate::trace::DirLock`]).
    #[error(
        "{}: another hammer run is writing this output directory (it holds {}); wait for it to finish or choose another --out",
        dir.display(),
        lock.display()
    )]
    Locked {
        /// The output directory.
        dir: PathBuf,
        /// The lock file in it.
        lock: PathBuf,
    },
    /// An I/O failure while writing results.
    #[error("{path}: {source}")]
    Io {
        /// The file being written or read.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A configuration error at `file`, `key`.
    pub fn config(
        file: impl Into<PathBuf>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Config {
            file: file.into(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Checks that every entry of `values` is finite.
pub fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            what: what.into(),
            index,
            value: values[index],
        }),
    }
}

/// Checks that `values` has `n` entries.
pub fn check_len(what: &str, values: &[f64], n: usize) -> Result<()> {
    if values.len() == n {
        Ok(())
    } else {
        Err(Error::Shape {
            what: what.into(),
            expected: format!("({n},)"),
            found: format!("({},)", values.len()),
        })
    }
}
