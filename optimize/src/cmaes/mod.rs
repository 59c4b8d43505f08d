//! CMA-ES: the covariance matrix adaptation evolution strategy.
//!
//! A small implementation (in the spirit of Hansen's `purecma`) on nalgebra of
//! Hansen (2016) "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772,
//! with:
//!
//! - the tutorial's default parameters ([`Options`] documents every rule);
//!   notation: mean m, step size sigma, covariance C = B D^2 B^T, evolution
//!   paths p_sigma and p_c, variance effective selection mass mu_eff;
//! - box bounds by reflection ([`Bounds`] says how and why);
//! - IPOP restarts with doubling population (Auger & Hansen 2005, "A Restart
//!   CMA Evolution Strategy With Increasing Population Size", CEC 2005);
//! - seeded ChaCha8 sampling: the same seed gives a bit-identical result, and
//!   the parallel evaluation (rayon) does not change it;
//! - an ask/tell interface ([`CmaEs`]), a convenience [`minimize`], a
//!   per-generation [`Progress`] callback, and a serde [`Snapshot`] to resume.
//!
//! ```
//! use hammer_optimize::cmaes::{minimize, Options, Termination};
//!
//! let rosen = |x: &[f64]| {
//!     x.windows(2).map(|w| 100.0 * (w[0] * w[0] - w[1]).powi(2) + (1.0 - w[0]).powi(2)).sum()
//! };
//! let options = Options { seed: 7, target_f: Some(1e-10), ..Options::default() };
//! let outcome = minimize(rosen, &[0.0; 4], 0.5, &options)?;
//! assert_eq!(outcome.termination, Termination::TargetF);
//! assert!(outcome.f <= 1e-10);
//! # Ok::<(), hammer_optimize::Error>(())
//! ```

mod options;
mod parameters;
mod run;
mod snapshot;
mod strategy;
mod termination;

use std::ops::ControlFlow;

use serde::{Deserialize, Serialize};

pub use options::{Bounds, Options};
pub use snapshot::Snapshot;
pub use strategy::CmaEs;
pub use termination::Termination;

use crate::Error;

/// Minimizes `f` from mean `x0` with step size `sigma0`.
///
/// `f` is called in parallel on the current rayon pool; NaN or ±inf values are
/// infeasible (ranked worst). Equivalent to `CmaEs::new(x0, sigma0, options)?`
/// followed by [`CmaEs::run`] without a callback.
pub fn minimize<F>(f: F, x0: &[f64], sigma0: f64, options: &Options) -> Result<Outcome, Error>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    minimize_with_callback(f, x0, sigma0, options, |_| ControlFlow::Continue(()))
}

/// [`minimize`] with a progress callback, called once per generation (see [`CmaEs::run`]).
pub fn minimize_with_callback<F, C>(
    f: F,
    x0: &[f64],
    sigma0: f64,
    options: &Options,
    callback: C,
) -> Result<Outcome, Error>
where
    F: Fn(&[f64]) -> f64 + Sync,
    C: FnMut(&Progress<'_>) -> ControlFlow<()>,
{
    CmaEs::new(x0, sigma0, options)?.run(f, callback)
}

/// The result of an optimization.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Best evaluated point (in the box); x0 if no evaluation was finite.
    pub x: Vec<f64>,
    /// Its f value; `+inf` if no evaluation was finite.
    pub f: f64,
    /// Evaluations over all runs.
    pub evaluations: usize,
    /// Generations over all runs.
    pub generations: usize,
    /// IPOP restarts done.
    pub restarts: usize,
    /// Why the optimization ended.
    pub termination: Termination,
    /// One summary per run (first run, then each restart).
    pub runs: Vec<RunRecord>,
    /// Final distribution mean m of the last run, reflected into the box.
    pub mean: Vec<f64>,
    /// Final step size sigma of the last run.
    pub sigma: f64,
}

/// Summary of one run (between restarts).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Population size lambda.
    pub population_size: usize,
    /// Generations of the run.
    pub generations: usize,
    /// Evaluations of the run.
    pub evaluations: usize,
    /// Best finite f of the run (`+inf`, serialized as `null`, if none).
    #[serde(with = "snapshot::f64_or_inf")]
    pub best_f: f64,
    /// Why the run ended.
    pub termination: Termination,
}

/// What the per-generation callback sees.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// Evaluations so far, over all runs.
    pub evaluations: usize,
    /// Generations so far, over all runs.
    pub generation: usize,
    /// IPOP restarts so far.
    pub restarts: usize,
    /// Best finite f so far (`+inf` if none yet).
    pub best_f: f64,
    /// Best evaluated x so far (x0 if none yet).
    pub best_x: &'a [f64],
    /// Current step size sigma.
    pub sigma: f64,
    /// The optimizer, e.g. for [`CmaEs::snapshot`] to write a resume file.
    pub optimizer: &'a CmaEs,
}
