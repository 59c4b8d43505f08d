//! The crate's single error type.

use crate::cmaes::Termination;

/// Errors of `hammer-optimize`.
///
/// Shape errors read "expected N, found M"; every variant carries the context
/// needed to find the offending input.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A vector or matrix has the wrong length.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which input (`"x0"`, `"bounds.lower"`, `"fitness values"`, ...).
        what: &'static str,
        /// The required length.
        expected: usize,
        /// The length that was passed.
        found: usize,
    },
    /// A box bound is not an interval: `lower < upper` must hold and neither may be NaN.
    #[error("invalid bounds for coordinate {index}: lower {lower} must be < upper {upper}")]
    InvalidBounds {
        /// The coordinate.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// The initial point lies outside the box.
    #[error("x0[{index}] = {value} lies outside the bounds [{lower}, {upper}]")]
    OutOfBounds {
        /// The coordinate.
        index: usize,
        /// Its value in x0.
        value: f64,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// The simulator refused a setup (a config, a plan) or failed: its error, kept whole (a
    /// config error still names the file and key, and the Python binding still raises
    /// `ConfigError` for it).
    #[error(transparent)]
    Env(#[from] hammer_env::Error),
    /// A strike that cannot serve: it makes no contact, so it delivers nothing to tune.
    #[error("infeasible strike: {0}")]
    Infeasible(String),
    /// A QP of the pulse refinement failed (clarabel's status or setup error).
    #[error("pulse-refinement QP: {0}")]
    Qp(String),
    /// An argument or option has an unusable value.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The argument or option field name (`"sigma0"`, `"population_size"`, ...).
        name: &'static str,
        /// What is wrong with it, including the value.
        reason: String,
    },
    /// [`tell`](crate::cmaes::CmaEs::tell) was called without a pending
    /// [`ask`](crate::cmaes::CmaEs::ask).
    #[error("tell called without a pending ask (generation {generation})")]
    TellWithoutAsk {
        /// The total generation count at the call.
        generation: usize,
    },
    /// The optimizer has already terminated; no further generation is run.
    #[error("the optimizer has already terminated ({0})")]
    Terminated(Termination),
    /// A snapshot is inconsistent (wrong format version or inconsistent sizes).
    #[error("invalid snapshot: {reason}")]
    InvalidSnapshot {
        /// What is inconsistent.
        reason: String,
    },
}
