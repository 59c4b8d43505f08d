//! `hammer tune`: the pulse and lift-up parameters that deliver a required impact with the least
//! reaction torque, by CMA-ES over full simulated strikes of the [`Problem`] (the objective:
//! [`crate::objective`]; the settings, `configs/tune.toml`: [`crate::settings`]).

use std::ops::ControlFlow;

use hammer_env::controller::ControllerParams;

use crate::cmaes::{Bounds, CmaEs, Options, Progress, Snapshot};
use crate::error::Error;

use crate::objective::{Candidate, Problem};
use crate::population::Population;

impl Problem {
    /// CMA-ES options of the search.
    pub fn options(&self) -> Options {
        Options {
            seed: self.config().search.seed,
            bounds: Some(Bounds::new(vec![0.0; 6], vec![1.0; 6])),
            restarts: self.config().search.restarts,
            max_fevals: Some(self.config().search.budget),
            // The budget bounds what it says: no generation that would exceed it.
            strict_budget: true,
            ..Options::default()
        }
    }

    /// The objective of the search's point `u` (the unit box of [`Problem::decode`]): what
    /// CMA-ES minimizes, locally or on a remote worker ([`crate::population`]).
    pub fn objective_at(&self, u: &[f64]) -> f64 {
        self.evaluate_params(&self.decode(u)).objective
    }

    /// Runs (or, from `resume`, continues) the search; `progress` sees every generation. Returns
    /// the better of CMA-ES's best and the start (which CMA-ES samples around, never evaluates).
    pub fn run(
        &self,
        resume: Option<Snapshot>,
        progress: impl FnMut(&Progress<'_>),
    ) -> Result<(Candidate, usize), Error> {
        self.run_on(resume, None, progress)
    }

    /// [`Problem::run`] with each generation's strikes evaluated by `population` (a cluster)
    /// instead of on this process's rayon pool: the same search, bit for bit, for the same seed.
    pub fn run_on(
        &self,
        resume: Option<Snapshot>,
        population: Option<&Population>,
        mut progress: impl FnMut(&Progress<'_>),
    ) -> Result<(Candidate, usize), Error> {
        let options = self.options();
        let mut es = match resume {
            Some(s) => CmaEs::from_snapshot(s, Some(&options))?,
            None => CmaEs::new(&self.encode(&self.start_params()), 0.25, &options)?,
        };
        let on_generation = |p: &Progress<'_>| {
            progress(p);
            ControlFlow::Continue(())
        };
        let outcome = match population {
            None => es.run(|u| self.objective_at(u), on_generation)?,
            Some(pop) => es.run_population(|points| pop.evaluate(points), on_generation)?,
        };
        // CMA-ES samples around its start without evaluating it: the search's result is the
        // better of its best and the start itself, so that tuning never returns a worse pulse.
        let searched = self.evaluate_params(&self.decode(&outcome.x));
        let start = self.evaluate_params(&self.start_params());
        let best = if start.objective < searched.objective {
            start
        } else {
            searched
        };
        Ok((best, outcome.evaluations))
    }
}

/// The text of a `controllers.toml` with the tuned preset `[name]` of candidate `c` (controller
/// `ctrl`), headed by its figures.
pub fn preset_toml(name: &str, ctrl: &ControllerParams, c: &Candidate) -> String {
    ctrl.preset_file(
        name,
        &format!(
            "tuned by `hammer tune`: peak force {:.1} N, peak |tau_J - g| joint 7 {:.2} N m\n\
             use: hammer simulate --controller FILE, hammer experiment exp2 --controller FILE",
            c.peak_force_N, c.peak_tau_Nm[6]
        ),
    )
}
