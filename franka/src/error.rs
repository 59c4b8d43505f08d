//! The crate's one error type.

/// What can go wrong serving the robot (never a client's bad input: that is the robot's error
/// bits or reply statuses).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The simulator refused a config or a step.
    #[error(transparent)]
    Sim(#[from] hammer_env::Error),
    /// A socket operation failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done (e.g. "bind TCP 127.0.0.1:1337").
        what: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A bad argument of the server.
    #[error("{0}")]
    Argument(String),
}

/// The crate's result.
pub type Result<T> = std::result::Result<T, Error>;
