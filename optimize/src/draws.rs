//! Tuning over a distribution of tasks: the single best fixed pulse for a set of draws, and a
//! pulse tuned per draw (the upper bound), the baselines of the varying-target comparison
//! (`python -m hammer_gym.adapt`, `docs/learning.md`).
//!
//! A [`DrawSet`] holds N draws of a task distribution: the load cell's stiffness, height and
//! inclination and the target force of [`hammer_env::task::TaskSetup::new_episode`], each one
//! [`Problem`] in the draw's experiment (the plan unchanged: the robot does not know the draw)
//! at the draw's target.
//!
//! **Equal force.** Every controller is compared at each draw's target force:
//! [`Problem::at_target`] sets the strike speed from the controller's own strikes on the draw
//! (first the base preset's speed scaled to the target, as `hammer tune` starts; then secant
//! steps on the speed), at most [`AT_TARGET_STRIKES`] strikes, until the peak force is within
//! [`AT_TARGET_TOLERANCE`] of the target. The decision variables are the five of the pulse
//! (Eq. 14) and the lift-up (Eq. 25), in `tune.toml`'s bounds; the speed follows per draw.
//! The objective of a draw is the weighted peak `|tau_J - g|` (joint 7 by default) plus
//! `hammer tune`'s exact penalty if the speed could not bring the force within tolerance / 2;
//! the fixed pulse minimizes its mean over the draws.

use std::ops::ControlFlow;

use hammer_env::config::ConfigSource;
use hammer_env::model::DOF;
use hammer_env::task::{Episode, ForceLoop, ForceLoopParams, TaskSetup};
use rayon::prelude::*;

use crate::cmaes::{Bounds, CmaEs, Options};
use crate::error::Error;
use crate::objective::{Candidate, Params, Problem, Target, lerp, unlerp};
pub use crate::population::DrawsPopulation;
use crate::settings::TuneConfig;

/// The most strikes [`Problem::at_target`] spends on one controller in one draw (5).
pub const AT_TARGET_STRIKES: usize = ForceLoopParams::TUNE.max_strikes;

/// The relative force error at which [`Problem::at_target`] stops (0.5 %).
pub const AT_TARGET_TOLERANCE: f64 = ForceLoopParams::TUNE.tolerance;

/// The pulse and lift-up values: alpha (N m), gamma (1/s), t_margin (s), beta (N), zeta (1/s).
pub type Values = [f64; 5];

impl Problem {
    /// The decision variables of `values` at face speed `speed_m_s` (m/s).
    #[allow(non_snake_case)] // the field names carry their units
    pub fn params_at(&self, values: &Values, speed_m_s: f64) -> Params {
        let [alpha_Nm, gamma_1_s, t_margin_s, beta_N, zeta_1_s] = *values;
        Params {
            speed_m_s,
            alpha_Nm,
            gamma_1_s,
            t_margin_s,
            beta_N,
            zeta_1_s,
        }
    }

    /// The candidate of `values` at the target: the speed iterated on its own strikes (module
    /// docs; [`ForceLoopParams::TUNE`]), the strike whose figure is nearest the target. A speed
    /// the strike fails at (no contact, a limit) is halved back towards the last working one.
    pub fn at_target(&self, values: &Values) -> Candidate {
        let figure = |c: &Candidate| match self.target() {
            Target::ForceN(_) => c.peak_force_N,
            Target::ImpulseNs(_) => c.impulse_Ns,
        };
        let mut force_loop = ForceLoop::new(
            ForceLoopParams::TUNE,
            self.start_params().speed_m_s,
            self.target_value(),
        );
        // The working strike nearest the target so far.
        let mut best: Option<Candidate> = None;
        while !force_loop.done() {
            let k = force_loop.strikes();
            let c = self.evaluate_params(&self.params_at(values, force_loop.speed()));
            // A failed strike (a limit: the objective not finite) counts as a miss.
            force_loop.observe(if c.objective.is_finite() {
                figure(&c)
            } else {
                f64::NAN
            });
            if force_loop.chosen() == Some(k) {
                best = Some(c);
            }
        }
        best.unwrap_or_else(|| self.evaluate_params(&self.params_at(values, force_loop.speed())))
    }
}

/// The draws of a task distribution, each a [`Problem`] at its own target.
pub struct DrawSet {
    problems: Vec<Problem>,
    episodes: Vec<Episode>,
    bounds: [[f64; 2]; 5],
    restarts: usize,
}

/// The result of a search over a [`DrawSet`].
#[derive(Clone, Debug)]
pub struct DrawsTuned {
    /// The values found (one set for [`DrawSet::tune_fixed`]; per draw for
    /// [`DrawSet::tune_each`]).
    pub values: Vec<Values>,
    /// Each draw's candidate at its target.
    pub candidates: Vec<Candidate>,
    /// Controllers evaluated (each up to [`AT_TARGET_STRIKES`] strikes per draw).
    pub evaluations: usize,
}

impl DrawSet {
    /// Draws `seeds` of `setup`'s distribution (its randomization and target range; the target
    /// is a force) and prepares one problem per draw with `cfg` (bounds, base preset) and the
    /// joint `weights` (index 0 = joint 1). Runs each draw's base strikes in parallel.
    pub fn new(
        source: &ConfigSource,
        cfg: &TuneConfig,
        setup: &TaskSetup,
        seeds: &[u64],
        weights: [f64; DOF],
    ) -> Result<Self, Error> {
        if seeds.is_empty() {
            return Err(Error::InvalidParameter {
                name: "seeds",
                reason: "expected at least one draw".into(),
            });
        }
        let episodes: Vec<Episode> = seeds.iter().map(|&s| setup.new_episode(s)).collect();
        let problems = episodes
            .par_iter()
            .map(|ep| {
                let mut c = cfg.clone();
                c.search.base = setup.options().preset.clone();
                Problem::with_experiment(
                    source,
                    setup.episode_experiment(ep),
                    c,
                    Target::ForceN(ep.target),
                    weights,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let b = &cfg.bounds;
        Ok(Self {
            problems,
            episodes,
            bounds: [b.alpha, b.gamma, b.t_margin, b.beta, b.zeta],
            restarts: cfg.search.restarts,
        })
    }

    /// The draws (stiffness scale, height and inclination offsets, target).
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// The problems, one per draw.
    pub fn problems(&self) -> &[Problem] {
        &self.problems
    }

    /// The values of unit-box coordinates `u` (5).
    pub fn decode(&self, u: &[f64]) -> Values {
        std::array::from_fn(|k| lerp(self.bounds[k], u[k]))
    }

    /// The unit-box coordinates of `v`.
    pub fn encode(&self, v: &Values) -> Vec<f64> {
        (0..5).map(|k| unlerp(self.bounds[k], v[k])).collect()
    }

    /// Every draw's candidate of `values` at its target, in parallel.
    pub fn at_target(&self, values: &Values) -> Vec<Candidate> {
        self.problems
            .par_iter()
            .map(|p| p.at_target(values))
            .collect()
    }

    /// Draw `i` struck with `values[i]` at its target, in parallel (a policy's per-draw
    /// pulses at equal force). `values` must hold one entry per draw.
    pub fn at_target_each(&self, values: &[Values]) -> Result<Vec<Candidate>, Error> {
        if values.len() != self.problems.len() {
            return Err(Error::DimensionMismatch {
                what: "values (one per draw)",
                expected: self.problems.len(),
                found: values.len(),
            });
        }
        Ok(self
            .problems
            .par_iter()
            .zip(values)
            .map(|(p, v)| p.at_target(v))
            .collect())
    }

    /// The mean objective over the draws of `values` (each at its target; sequential: the
    /// search evaluates its population in parallel).
    pub fn mean_objective(&self, values: &Values) -> f64 {
        let sum: f64 = self
            .problems
            .iter()
            .map(|p| p.at_target(values).objective)
            .sum();
        sum / self.problems.len() as f64
    }

    /// CMA-ES's options: `hammer tune`'s (`tune.toml`'s IPOP restarts, a strict budget).
    fn options(&self, budget: usize, seed: u64) -> Options {
        Options {
            seed,
            bounds: Some(Bounds::new(vec![0.0; 5], vec![1.0; 5])),
            restarts: self.restarts,
            max_fevals: Some(budget.max(1)),
            strict_budget: true,
            ..Options::default()
        }
    }

    /// The objective of the unit-box point `u` for `draw` (`None`: the mean over the draws):
    /// what [`Self::tune_fixed`] (`None`) and [`Self::tune_each`] (`Some(i)`) minimize, locally
    /// or on a remote worker ([`crate::population`]).
    pub fn objective_at(&self, draw: Option<usize>, u: &[f64]) -> Result<f64, Error> {
        self.check_draw(draw)?;
        Ok(self.objective(draw, &self.decode(u)))
    }

    /// [`Self::objective_at`] of the values `v`, `draw` checked.
    fn objective(&self, draw: Option<usize>, v: &Values) -> f64 {
        match draw {
            None => self.mean_objective(v),
            Some(i) => self.problems[i].at_target(v).objective,
        }
    }

    fn check_draw(&self, draw: Option<usize>) -> Result<(), Error> {
        match draw {
            Some(i) if i >= self.problems.len() => Err(Error::InvalidParameter {
                name: "draw",
                reason: format!("expected 0..{}, found {i}", self.problems.len()),
            }),
            _ => Ok(()),
        }
    }

    /// CMA-ES on `draw`'s objective ([`Self::objective_at`]) from `start` in the unit box
    /// (seeded, `budget` evaluations at most, `tune.toml`'s restarts; the population evaluated
    /// in parallel here, or by `population`, which is handed the draw): the better of its best
    /// and `start` (CMA-ES samples around its start, never evaluates it), and the evaluations.
    /// `progress(evaluations, best)` after every generation.
    fn search(
        &self,
        draw: Option<usize>,
        start: &Values,
        budget: usize,
        seed: u64,
        population: Option<&DrawsPopulation>,
        mut progress: impl FnMut(usize, f64),
    ) -> Result<(Values, usize), Error> {
        self.check_draw(draw)?;
        let mut es = CmaEs::new(&self.encode(start), 0.25, &self.options(budget, seed))?;
        let on_generation = |p: &crate::cmaes::Progress<'_>| {
            progress(p.evaluations, p.best_f);
            ControlFlow::Continue(())
        };
        let outcome = match population {
            None => es.run(|u| self.objective(draw, &self.decode(u)), on_generation)?,
            Some(pop) => es.run_population(|points| pop.evaluate(draw, points), on_generation)?,
        };
        let found = self.decode(&outcome.x);
        let best = if self.objective(draw, start) < outcome.f {
            *start
        } else {
            found
        };
        Ok((best, outcome.evaluations))
    }

    /// The single best fixed pulse over the draws: [`Self::search`] on the mean objective over
    /// the draws (each struck at its target); `progress(evaluations, best mean objective)`;
    /// `population`: the generations' strikes elsewhere (a cluster), the same result.
    pub fn tune_fixed(
        &self,
        start: &Values,
        budget: usize,
        seed: u64,
        population: Option<&DrawsPopulation>,
        progress: impl FnMut(usize, f64),
    ) -> Result<DrawsTuned, Error> {
        let (values, evaluations) = self.search(None, start, budget, seed, population, progress)?;
        Ok(DrawsTuned {
            values: vec![values],
            candidates: self.at_target(&values),
            evaluations,
        })
    }

    /// A pulse tuned per draw (the upper bound of any fixed or adaptive pulse of this family):
    /// one [`Self::search`] per draw on its objective; `progress(draw, evaluations, best)`.
    pub fn tune_each(
        &self,
        start: &Values,
        budget: usize,
        seed: u64,
        population: Option<&DrawsPopulation>,
        mut progress: impl FnMut(usize, usize, f64),
    ) -> Result<DrawsTuned, Error> {
        let (mut values, mut candidates, mut evaluations) = (Vec::new(), Vec::new(), 0);
        for (i, p) in self.problems.iter().enumerate() {
            let (v, n) = self.search(Some(i), start, budget, seed, population, |e, b| {
                progress(i, e, b)
            })?;
            values.push(v);
            candidates.push(p.at_target(&v));
            evaluations += n;
        }
        Ok(DrawsTuned {
            values,
            candidates,
            evaluations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hammer_env::config::ConfigFile as _;
    use hammer_env::task::{PulseOptions, PulseTask};

    fn set(seeds: &[u64]) -> DrawSet {
        let source = ConfigSource::embedded();
        let mut options = PulseOptions::default();
        options.task.randomize = true;
        options.task.randomization.stiffness_scale = [0.3, 3.0];
        options.task.randomization.height_offset_m = 0.01;
        options.task.randomization.inclination_deg = 15.0;
        options.task.target_range = Some([900.0, 1500.0]);
        let task = PulseTask::with_source(&source, options).unwrap();
        let cfg = TuneConfig::load(&source).unwrap();
        let mut w = [0.0; DOF];
        w[6] = 1.0;
        DrawSet::new(&source, &cfg, task.setup(), seeds, w).unwrap()
    }

    #[test]
    fn at_target_brings_every_draw_to_its_force() {
        let d = set(&[3, 4, 5]);
        let p1: Values = [10.0, 420.0, 0.002, 60.0, 100.0];
        for (c, ep) in d.at_target(&p1).iter().zip(d.episodes()) {
            let e = c.peak_force_N / ep.target - 1.0;
            assert!(
                e.abs() <= AT_TARGET_TOLERANCE,
                "draw {ep:?}: force error {e}"
            );
            assert!(c.feasible);
        }
    }

    #[test]
    fn the_fixed_pulse_is_no_worse_than_its_start_and_seeded() {
        let d = set(&[7, 8]);
        let p1: Values = [10.0, 420.0, 0.002, 60.0, 100.0];
        let a = d.tune_fixed(&p1, 12, 3, None, |_, _| {}).unwrap();
        let b = d.tune_fixed(&p1, 12, 3, None, |_, _| {}).unwrap();
        assert_eq!(a.values, b.values);
        let mean = |c: &[Candidate]| c.iter().map(|c| c.objective).sum::<f64>() / c.len() as f64;
        assert!(mean(&a.candidates) <= d.mean_objective(&p1) + 1e-12);
    }
}
