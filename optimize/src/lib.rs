//! hammer-optimize: black-box optimization for tuning the hammering pulse.
//!
//! - [`cmaes`]: the covariance matrix adaptation evolution strategy (Hansen 2016)
//!   with box bounds, IPOP restarts (Auger & Hansen 2005), parallel evaluation,
//!   seeded reproducibility and resumable snapshots.
//! - [`settings`]: `configs/tune.toml` (bounds, search, refinement).
//! - [`objective`]: the tuning problem: a strike scored against the target.
//! - [`tune`]: `hammer tune`'s search, CMA-ES over full simulated strikes.
//! - [`draws`]: one pulse over a distribution of tasks, and one per task (the baselines of
//!   learning that adapts).
//! - [`population`]: a generation's strikes evaluated elsewhere (a cluster), in order.
//! - [`refine`]: the free-form joint-7 pulse refined by sequential clarabel QPs.
//! - [`session`]: a whole tuning run (search, refinement, report, files): the CLI's and
//!   Python's entry point.
#![warn(missing_docs)]

pub mod calibrate;
pub mod cmaes;
pub mod draws;
mod error;
pub mod objective;
pub mod population;
pub mod refine;
pub mod session;
pub mod settings;
pub mod tune;

pub use error::Error;
