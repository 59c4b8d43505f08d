//! hammer-optimize: black-box optimization for tuning the hammering pulse.
//!
//! - [`cmaes`]: the covariance matrix adaptation evolution strategy (Hansen 2016)
//!   with box bounds, IPOP restarts (Auger & Hansen 2005), parallel evaluation,
//!   seeded reproducibility and resumable snapshots.
#![warn(missing_docs)]

pub mod cmaes;
mod error;
pub mod tune;

pub use error::Error;
