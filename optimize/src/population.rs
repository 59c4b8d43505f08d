//! A CMA-ES population evaluated elsewhere: on a cluster (Ray tasks, from Python), or by any
//! other engine the caller brings. The search hands a whole generation's points over at once and
//! takes their objectives back in the same order, so where the strikes ran changes nothing: the
//! same seed gives the same search, bit for bit, as the local (rayon) evaluation.
//!
//! The points are in the search's own coordinates (for `hammer tune`, the unit box of
//! [`crate::objective::Problem::decode`]); the remote side scores one with
//! [`crate::objective::Problem::objective_at`], the same function the local search calls.

use std::fmt;
use std::sync::Arc;

use crate::error::Error;

/// The function a remote engine gives: the points of one generation in, one objective per point
/// out (same order). An error ends the search with it.
pub type EvaluateFn = dyn Fn(&[Vec<f64>]) -> Result<Vec<f64>, Error> + Send + Sync;

/// The same for a set of draws ([`crate::draws`]): which draw (`None`: the mean over the draws)
/// and the points in, one objective per point out.
pub type EvaluateDrawFn =
    dyn Fn(Option<usize>, &[Vec<f64>]) -> Result<Vec<f64>, Error> + Send + Sync;

/// An evaluator of whole populations (see the module docs). Cheap to clone.
#[derive(Clone)]
pub struct Population(Arc<EvaluateFn>);

impl Population {
    /// Wraps `f`.
    pub fn new(f: impl Fn(&[Vec<f64>]) -> Result<Vec<f64>, Error> + Send + Sync + 'static) -> Self {
        Self(Arc::new(f))
    }

    /// The objectives of `points`, checked to be one per point.
    pub fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<f64>, Error> {
        one_per_point(points, (self.0)(points)?)
    }
}

/// The draws' population evaluator ([`crate::draws::DrawSet::tune_fixed`], `tune_each`): as
/// [`Population`], handed the draw whose objective the search minimizes.
#[derive(Clone)]
pub struct DrawsPopulation(Arc<EvaluateDrawFn>);

impl DrawsPopulation {
    /// Wraps `f`.
    pub fn new(
        f: impl Fn(Option<usize>, &[Vec<f64>]) -> Result<Vec<f64>, Error> + Send + Sync + 'static,
    ) -> Self {
        Self(Arc::new(f))
    }

    /// The objectives of `points` for `draw`, checked to be one per point.
    pub fn evaluate(&self, draw: Option<usize>, points: &[Vec<f64>]) -> Result<Vec<f64>, Error> {
        one_per_point(points, (self.0)(draw, points)?)
    }
}

impl fmt::Debug for DrawsPopulation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("DrawsPopulation(<remote evaluator>)")
    }
}

/// `values`, if it holds one objective per point.
fn one_per_point(points: &[Vec<f64>], values: Vec<f64>) -> Result<Vec<f64>, Error> {
    if values.len() != points.len() {
        return Err(Error::DimensionMismatch {
            what: "objectives returned by the population evaluator",
            expected: points.len(),
            found: values.len(),
        });
    }
    Ok(values)
}

impl fmt::Debug for Population {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Population(<remote evaluator>)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmaes::{Bounds, CmaEs, Options};
    use std::ops::ControlFlow;

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    fn options() -> Options {
        Options {
            seed: 7,
            bounds: Some(Bounds::uniform(4, -2.0, 2.0)),
            restarts: 1,
            max_fevals: Some(400),
            ..Options::default()
        }
    }

    #[test]
    fn a_remote_population_gives_the_local_search_bit_for_bit() {
        let x0 = [0.5, -0.5, 0.3, 0.1];
        let local = CmaEs::new(&x0, 0.5, &options())
            .unwrap()
            .run(rosenbrock, |_| ControlFlow::Continue(()))
            .unwrap();
        // A "cluster" that evaluates the points in reverse order and hands them back in order.
        let remote = Population::new(|points: &[Vec<f64>]| {
            let mut v: Vec<(usize, f64)> = points
                .iter()
                .enumerate()
                .rev()
                .map(|(i, x)| (i, rosenbrock(x)))
                .collect();
            v.sort_by_key(|(i, _)| *i);
            Ok(v.into_iter().map(|(_, f)| f).collect())
        });
        let mut es = CmaEs::new(&x0, 0.5, &options()).unwrap();
        let out = es
            .run_population(|p| remote.evaluate(p), |_| ControlFlow::Continue(()))
            .unwrap();
        assert_eq!(out.evaluations, local.evaluations);
        assert_eq!(out.f.to_bits(), local.f.to_bits());
        for (a, b) in out.x.iter().zip(&local.x) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn a_wrong_count_or_an_error_ends_the_search_with_it() {
        let short = Population::new(|_: &[Vec<f64>]| Ok(vec![1.0]));
        let mut es = CmaEs::new(&[0.0; 4], 0.5, &options()).unwrap();
        let err = es
            .run_population(|p| short.evaluate(p), |_| ControlFlow::Continue(()))
            .unwrap_err()
            .to_string();
        assert!(err.contains("expected 8, found 1"), "{err}");
        let failing = DrawsPopulation::new(|_, _: &[Vec<f64>]| {
            Err(Error::InvalidParameter {
                name: "evaluate_population",
                reason: "node lost".into(),
            })
        });
        let mut es = CmaEs::new(&[0.0; 4], 0.5, &options()).unwrap();
        let err = es
            .run_population(
                |p| failing.evaluate(Some(0), p),
                |_| ControlFlow::Continue(()),
            )
            .unwrap_err()
            .to_string();
        assert!(err.contains("node lost"), "{err}");
    }
}
