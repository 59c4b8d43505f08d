//! [`CmaEs`]: the ask/tell optimizer with IPOP restarts.

use std::ops::ControlFlow;

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

use super::options::Options;
use super::parameters::StrategyParameters;
use super::run::Run;
use super::termination::Termination;
use super::{Outcome, Progress, RunRecord};
use crate::Error;

/// CMA-ES with box bounds and IPOP restarts, driven by ask/tell.
///
/// The strategy of Hansen (2016) "The CMA Evolution Strategy: A Tutorial"
/// (arXiv:1604.00772) with its default parameters (positive weights, no active
/// CMA, lazy eigendecomposition); restarts with a population multiplied by
/// `Options::population_factor` (2: IPOP, Auger & Hansen 2005, "A Restart CMA
/// Evolution Strategy With Increasing Population Size", CEC 2005).
///
/// ```
/// use hammer_optimize::cmaes::{CmaEs, Options};
///
/// let options = Options { seed: 1, target_f: Some(1e-10), ..Options::default() };
/// let mut es = CmaEs::new(&[1.0, 2.0, 3.0], 0.5, &options)?;
/// while es.termination().is_none() {
///     let candidates = es.ask()?;
///     let f: Vec<f64> = candidates.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
///     es.tell(&f)?;
/// }
/// assert!(es.best_f() <= 1e-10);
/// # Ok::<(), hammer_optimize::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct CmaEs {
    pub(crate) options: Options,
    pub(crate) x0: Vec<f64>,
    pub(crate) sigma0: f64,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) run: Run,
    pub(crate) restarts: usize,
    pub(crate) evaluations: usize,
    pub(crate) generations: usize,
    pub(crate) best_x: Vec<f64>,
    pub(crate) best_f: f64,
    /// Unreflected samples of the pending ask.
    pub(crate) pending: Option<Vec<Vec<f64>>>,
    pub(crate) runs: Vec<RunRecord>,
    pub(crate) termination: Option<Termination>,
}

impl CmaEs {
    /// A new optimizer with mean m = `x0` and step size sigma = `sigma0`.
    ///
    /// Errors: empty `x0` or a non-finite coordinate, `sigma0` not finite and
    /// positive, invalid options (see [`Options::validate`]), `x0` outside the bounds.
    pub fn new(x0: &[f64], sigma0: f64, options: &Options) -> Result<Self, Error> {
        let n = x0.len();
        if n == 0 {
            return Err(Error::InvalidParameter {
                name: "x0",
                reason: "is empty".into(),
            });
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "x0",
                reason: format!("x0[{i}] = {} is not finite", x0[i]),
            });
        }
        if !(sigma0.is_finite() && sigma0 > 0.0) {
            return Err(Error::InvalidParameter {
                name: "sigma0",
                reason: format!("must be finite and > 0, found {sigma0}"),
            });
        }
        options.validate(n)?;
        if let Some(b) = &options.bounds {
            for (index, (&value, (&lower, &upper))) in
                x0.iter().zip(b.lower.iter().zip(&b.upper)).enumerate()
            {
                if !(lower..=upper).contains(&value) {
                    return Err(Error::OutOfBounds {
                        index,
                        value,
                        lower,
                        upper,
                    });
                }
            }
        }
        let lambda = options
            .population_size
            .unwrap_or_else(|| StrategyParameters::default_lambda(n));
        Ok(Self {
            options: options.clone(),
            x0: x0.to_vec(),
            sigma0,
            rng: ChaCha8Rng::seed_from_u64(options.seed),
            run: Run::new(x0, sigma0, lambda, options),
            restarts: 0,
            evaluations: 0,
            generations: 0,
            best_x: x0.to_vec(),
            best_f: f64::INFINITY,
            pending: None,
            runs: Vec::new(),
            termination: None,
        })
    }

    /// Samples the next population and returns its lambda candidates, each
    /// reflected into the box. Evaluate them and pass the values, in the same
    /// order, to [`tell`](Self::tell). A second `ask` before `tell` returns the
    /// same candidates again (nothing is resampled).
    ///
    /// Errors: [`Error::Terminated`] once [`termination`](Self::termination) is set.
    pub fn ask(&mut self) -> Result<Vec<Vec<f64>>, Error> {
        if let Some(t) = self.termination {
            return Err(Error::Terminated(t));
        }
        if self.pending.is_none() {
            let n = self.x0.len();
            let rng = &mut self.rng;
            let samples = (0..self.run.params.lambda)
                .map(|_| {
                    let z = DVector::from_fn(n, |_, _| rng.sample::<f64, _>(StandardNormal));
                    self.run.sample(&z).as_slice().to_vec()
                })
                .collect();
            self.pending = Some(samples);
        }
        let samples = self.pending.as_deref().unwrap_or_default();
        Ok(samples.iter().map(|x| self.reflect(x)).collect())
    }

    /// Passes the f values of the candidates of the last [`ask`](Self::ask), in
    /// order, and runs one generation: update of m, p_sigma, p_c, C, sigma, the
    /// stopping rules and, after a local one, an IPOP restart.
    ///
    /// NaN and ±inf are infeasible: they rank worst (ties keep the candidate order)
    /// and never become the best so far.
    ///
    /// Errors: no pending ask, `fitness.len() != lambda`, or already terminated.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), Error> {
        if let Some(t) = self.termination {
            return Err(Error::Terminated(t));
        }
        let Some(samples) = self.pending.take() else {
            return Err(Error::TellWithoutAsk {
                generation: self.generations,
            });
        };
        if fitness.len() != samples.len() {
            let expected = samples.len();
            self.pending = Some(samples);
            return Err(Error::DimensionMismatch {
                what: "fitness values",
                expected,
                found: fitness.len(),
            });
        }
        let keys: Vec<f64> = fitness
            .iter()
            .map(|&f| if f.is_finite() { f } else { f64::INFINITY })
            .collect();
        let mut order: Vec<usize> = (0..keys.len()).collect();
        order.sort_by(|&a, &b| keys[a].total_cmp(&keys[b])); // stable: ties by index
        let best = order[0];
        if keys[best] < self.best_f {
            self.best_f = keys[best];
            self.best_x = self.reflect(&samples[best]);
        }
        self.run.best_f = self.run.best_f.min(keys[best]);
        self.evaluations += samples.len();
        self.generations += 1;

        self.run.update(&samples, &order);
        let sorted_finite: Vec<f64> = order
            .iter()
            .map(|&i| keys[i])
            .filter(|f| f.is_finite())
            .collect();
        self.run.history.push(&sorted_finite);
        // inf (or NaN for all-infeasible) if any value is infeasible: never "flat".
        let range = keys[order[keys.len() - 1]] - keys[best];
        if let Some(reason) = self.check(range) {
            self.end_run(reason);
        }
        Ok(())
    }

    /// Runs generations until a global stopping rule (or the last run's local
    /// rule) fires, evaluating each population in parallel on the current rayon
    /// pool. The values are collected in candidate order, so the result does not
    /// depend on the number of threads.
    ///
    /// `callback` is called once per generation, after [`tell`](Self::tell);
    /// returning `ControlFlow::Break(())` stops with [`Termination::Callback`].
    /// Resuming a snapshot and calling `run` again continues where it stopped.
    pub fn run<F, C>(&mut self, f: F, callback: C) -> Result<Outcome, Error>
    where
        F: Fn(&[f64]) -> f64 + Sync,
        C: FnMut(&Progress<'_>) -> ControlFlow<()>,
    {
        self.run_population(
            |candidates| Ok(candidates.par_iter().map(|x| f(x)).collect()),
            callback,
        )
    }

    /// [`run`](Self::run) with each generation evaluated by `evaluate` as a whole: the
    /// candidates in, one value per candidate out, in the same order (a cluster's tasks:
    /// [`crate::population`]). The search is the same as `run`'s for the same values; an error
    /// of `evaluate`, or a count other than the population's, ends it with that error.
    pub fn run_population<E, C>(
        &mut self,
        mut evaluate: E,
        mut callback: C,
    ) -> Result<Outcome, Error>
    where
        E: FnMut(&[Vec<f64>]) -> Result<Vec<f64>, Error>,
        C: FnMut(&Progress<'_>) -> ControlFlow<()>,
    {
        loop {
            if let Some(t) = self.termination {
                return Ok(self.build_outcome(t));
            }
            // A strict budget: no generation that would not fit (e.g. after a restart's larger
            // population, or a budget below one generation).
            if self.options.strict_budget && self.pending.is_none() {
                if let Some(t) = self.global_stop() {
                    self.runs.push(self.record(t));
                    self.termination = Some(t);
                    continue;
                }
            }
            let candidates = self.ask()?;
            let values = evaluate(&candidates)?;
            self.tell(&values)?;
            let progress = Progress {
                evaluations: self.evaluations,
                generation: self.generations,
                restarts: self.restarts,
                best_f: self.best_f,
                best_x: &self.best_x,
                sigma: self.run.sigma,
                optimizer: self,
            };
            if callback(&progress).is_break() && self.termination.is_none() {
                self.runs.push(self.record(Termination::Callback));
                self.termination = Some(Termination::Callback);
            }
        }
    }

    /// The result, once [`termination`](Self::termination) is set.
    pub fn outcome(&self) -> Option<Outcome> {
        self.termination.map(|t| self.build_outcome(t))
    }

    fn build_outcome(&self, termination: Termination) -> Outcome {
        Outcome {
            x: self.best_x.clone(),
            f: self.best_f,
            evaluations: self.evaluations,
            generations: self.generations,
            restarts: self.restarts,
            termination,
            runs: self.runs.clone(),
            mean: self.mean(),
            sigma: self.run.sigma,
        }
    }

    /// Why the optimization ended; `None` while it goes on.
    pub fn termination(&self) -> Option<Termination> {
        self.termination
    }

    /// Best finite f so far (`+inf` if none yet).
    pub fn best_f(&self) -> f64 {
        self.best_f
    }

    /// The evaluated point of [`best_f`](Self::best_f) (x0 if none yet).
    pub fn best_x(&self) -> &[f64] {
        &self.best_x
    }

    /// Evaluations over all runs.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Generations over all runs.
    pub fn generations(&self) -> usize {
        self.generations
    }

    /// IPOP restarts done so far.
    pub fn restarts(&self) -> usize {
        self.restarts
    }

    /// Population size lambda of the current run.
    pub fn population_size(&self) -> usize {
        self.run.params.lambda
    }

    /// Dimension n.
    pub fn dimension(&self) -> usize {
        self.x0.len()
    }

    /// Step size sigma of the current run.
    pub fn sigma(&self) -> f64 {
        self.run.sigma
    }

    /// Distribution mean m of the current run, reflected into the box.
    pub fn mean(&self) -> Vec<f64> {
        self.reflect(self.run.mean.as_slice())
    }

    /// Covariance matrix C of the current run, column-major, n x n.
    pub fn covariance(&self) -> &[f64] {
        self.run.c.as_slice()
    }

    /// Condition number of C at the last eigendecomposition.
    pub fn condition(&self) -> f64 {
        self.run.condition()
    }

    /// The summaries of the finished runs.
    pub fn runs(&self) -> &[RunRecord] {
        &self.runs
    }

    /// The options in force.
    pub fn options(&self) -> &Options {
        &self.options
    }

    fn reflect(&self, x: &[f64]) -> Vec<f64> {
        let mut x = x.to_vec();
        if let Some(b) = &self.options.bounds {
            b.reflect(&mut x);
        }
        x
    }

    /// The stopping rules, global ones first. `range` spans this generation's f values.
    fn check(&self, range: f64) -> Option<Termination> {
        if let Some(t) = self.global_stop() {
            return Some(t);
        }
        let o = &self.options;
        let run = &self.run;
        let p = &run.params;
        let condition = run.condition();
        // NaN (numerical breakdown) counts as exceeding.
        if condition.is_nan() || condition > o.tol_condition || !run.sigma.is_finite() {
            return Some(Termination::ConditionCov);
        }
        let tol_x = o.tol_x;
        if run.p_c.iter().all(|v| run.sigma * v.abs() < tol_x)
            && run
                .c
                .diagonal()
                .iter()
                .all(|v| run.sigma * v.sqrt() < tol_x)
        {
            return Some(Termination::TolX);
        }
        if run.sigma / run.d.max() > self.sigma0 * o.tol_up_sigma {
            return Some(Termination::TolUpSigma);
        }
        let (hist_range, hist_full) = run.history.recent_best_range(p.fun_history_len());
        if range < o.tol_fun && hist_range < o.tol_fun {
            return Some(Termination::TolFun);
        }
        if hist_full && hist_range < o.tol_fun_hist {
            return Some(Termination::TolFunHist);
        }
        if o.stagnation && run.history.stagnated(run.generation, p.n, p.lambda) {
            return Some(Termination::Stagnation);
        }
        if run.generation >= run.max_iterations {
            return Some(Termination::MaxIter);
        }
        None
    }

    /// The global rules: target f and evaluation budget.
    fn global_stop(&self) -> Option<Termination> {
        let o = &self.options;
        if o.target_f.is_some_and(|t| self.best_f <= t) {
            return Some(Termination::TargetF);
        }
        // Strict: stop when the next generation would not fit; else once the budget is spent.
        let next = if o.strict_budget {
            self.run.params.lambda
        } else {
            1
        };
        if o.max_fevals.is_some_and(|m| self.evaluations + next > m) {
            return Some(Termination::MaxFevals);
        }
        None
    }

    /// After a resume, possibly with new options: a global stop that no longer
    /// holds (a larger budget, a lower target, a callback stop) is lifted and the
    /// run continues; a local stop is followed by a restart if `restarts` now allows.
    pub(crate) fn reconsider_termination(&mut self) {
        let Some(t) = self.termination else { return };
        if !t.is_local() {
            if self.global_stop().is_none() {
                self.termination = None;
                self.runs.pop(); // the current run goes on
            }
        } else if self.restarts < self.options.restarts {
            self.termination = None;
            self.restart();
        }
    }

    fn restart(&mut self) {
        self.restarts += 1;
        let lambda = self.run.params.lambda * self.options.population_factor;
        self.run = Run::new(&self.x0, self.sigma0, lambda, &self.options);
    }

    fn record(&self, termination: Termination) -> RunRecord {
        RunRecord {
            population_size: self.run.params.lambda,
            generations: self.run.generation,
            evaluations: self.run.evaluations,
            best_f: self.run.best_f,
            termination,
        }
    }

    /// Ends the current run; restarts with a larger population after a local rule.
    fn end_run(&mut self, reason: Termination) {
        self.runs.push(self.record(reason));
        if reason.is_local() && self.restarts < self.options.restarts {
            self.restart();
        } else {
            self.termination = Some(reason);
        }
    }
}
