//! Refinement of the joint-7 pulse beyond the paper's exponential (Eq. 14): a free-form pulse,
//! one value per control tick in a window around the first contact, improved by sequential QPs
//! (clarabel, [`qp`]) on the strike's response linearized by finite differences through the
//! simulator (the strikes of one linearization run in parallel with rayon).
//!
//! Start: the best exponential pulse sampled at the tick starts of the window
//! `[t_c - ticks_before dt, t_c + ticks_after dt)` (`t_c` its first-contact tick) and projected
//! onto the limits (12 N m, 1 N m per tick, from and back to zero). Each iteration linearizes the
//! peak `|tau_J,j - g_j|` of every weighted joint (its ticks within `row_fraction` of the peak:
//! a minimax over them) and the delivered figure (peak force or impulse), then solves
//! [`qp::step`] with the figure held within `band` of the target and a trust region. A step is
//! kept if it lowers [`Problem::score`]'s objective (the one CMA-ES minimises) on the real strike;
//! otherwise the radius halves. The strike speed, lift-up and the rest stay at the CMA-ES result.

pub mod qp;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use hammer_env::controller::{Mode, PulseTable};
use hammer_env::model::DOF;
use hammer_env::trial::TrialResult;

use crate::error::Error;
use crate::objective::{Candidate, Problem};
pub use crate::settings::RefineConfig;
use qp::{Group, LinearModel, PulseLimits, Row, StepSettings};

impl RefineConfig {
    fn limits(&self) -> PulseLimits {
        PulseLimits {
            u_max: self.u_max,
            rate_max: self.rate_max,
            zero_ends: true,
        }
    }
}

/// One iteration of the refinement, for the progress display and the report.
#[allow(non_snake_case)] // the JSON keys carry their units
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RefineStep {
    /// Linearizations so far.
    pub iteration: usize,
    /// Strikes so far in the refinement.
    pub strikes: usize,
    /// Trust-region radius of the step (N m).
    pub trust_radius_Nm: f64,
    /// Objective of the trial pulse.
    pub objective: f64,
    /// Whether the step was kept.
    pub accepted: bool,
    /// Objective of the best pulse so far.
    pub best_objective: f64,
}

/// The refinement's result.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Refinement {
    /// The starting exponential pulse as CMA-ES left it (Eq. 14).
    pub exponential: Candidate,
    /// Its per-tick sample projected onto the limits: the first iterate.
    pub start: Candidate,
    /// The refined pulse.
    pub best: Candidate,
    /// Strikes simulated by the refinement.
    pub strikes: usize,
    /// Linearizations done.
    pub iterations: usize,
    /// Every trial step.
    pub history: Vec<RefineStep>,
}

/// Per-tick figures of a strike that the linear model reads.
struct Response {
    /// `|tau_J - g|` per counted tick (M2, M3) and joint, signed (N m); `None` outside.
    tau: Vec<Option<[f64; DOF]>>,
    /// The delivered figure relative to the target.
    figure: f64,
}

fn response(problem: &Problem, r: &TrialResult) -> Response {
    let tau = r
        .rows
        .iter()
        .map(|row| {
            (row.mode >= Mode::M2)
                .then(|| std::array::from_fn(|i| row.out.tau_j[i] - row.out.gravity[i]))
        })
        .collect();
    Response {
        tau,
        figure: problem.figure(r) / problem.target_value(),
    }
}

/// The refinement loop with its strike counter.
struct Refiner<'a> {
    problem: &'a Problem,
    from: &'a Candidate,
    t0: f64,
    dt: f64,
    strikes: usize,
}

impl Refiner<'_> {
    fn table(&self, u: &[f64]) -> PulseTable {
        PulseTable::new(self.t0, self.dt, u.to_vec()).expect("finite pulse values")
    }

    /// One strike of pulse `u` with its trace.
    fn run(&self, u: &[f64]) -> (Candidate, Option<Response>) {
        let table = self.table(u);
        let ctrl = self.problem.controller(&self.from.params, Some(&table));
        let r = self.problem.strike(&ctrl, true);
        let c = self
            .problem
            .score(&self.from.params, Some(&table), r.as_ref());
        let resp = r
            .as_ref()
            .filter(|_| c.objective.is_finite())
            .map(|r| response(self.problem, r));
        (c, resp)
    }

    /// The linear model at `u` (response `r0`) by forward differences, in parallel.
    fn linearize(&mut self, u: &[f64], r0: &Response, cfg: &RefineConfig) -> LinearModel {
        let n = u.len();
        let lim = cfg.limits();
        // Step inside the torque limit (the interface clips beyond it).
        let steps: Vec<f64> = u
            .iter()
            .map(|&x| {
                if x + cfg.fd_step > lim.u_max {
                    -cfg.fd_step
                } else {
                    cfg.fd_step
                }
            })
            .collect();
        let perturbed: Vec<Option<Response>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut v = u.to_vec();
                v[i] += steps[i];
                self.run(&v).1
            })
            .collect();
        self.strikes += n;
        let weights = self.problem.weights();
        let mut groups = Vec::new();
        for (j, &w) in weights.iter().enumerate() {
            if w <= 0.0 {
                continue;
            }
            let peak = r0
                .tau
                .iter()
                .flatten()
                .fold(0.0f64, |m, t| m.max(t[j].abs()));
            let mut rows = Vec::new();
            for (k, t) in r0.tau.iter().enumerate() {
                let Some(t) = t else { continue };
                if t[j].abs() < cfg.row_fraction * peak {
                    continue;
                }
                let gradient = (0..n)
                    .map(|i| match &perturbed[i] {
                        Some(p) => p
                            .tau
                            .get(k)
                            .copied()
                            .flatten()
                            .map_or(0.0, |tp| (tp[j] - t[j]) / steps[i]),
                        None => 0.0,
                    })
                    .collect();
                rows.push(Row {
                    value: t[j],
                    gradient,
                });
            }
            groups.push(Group { weight: w, rows });
        }
        let figure = Row {
            value: r0.figure,
            gradient: (0..n)
                .map(|i| {
                    perturbed[i]
                        .as_ref()
                        .map_or(0.0, |p| (p.figure - r0.figure) / steps[i])
                })
                .collect(),
        };
        LinearModel { groups, figure }
    }
}

/// Refines the pulse of candidate `from` (an exponential pulse, e.g. CMA-ES's best) by
/// sequential QPs; `progress` sees every trial step and the best candidate so far.
pub fn refine(
    problem: &Problem,
    from: &Candidate,
    cfg: &RefineConfig,
    mut progress: impl FnMut(&RefineStep, &Candidate),
) -> Result<Refinement, Error> {
    cfg.validate()?;
    let ctrl = problem.controller(&from.params, None);
    let exp_result = problem.strike(&ctrl, false);
    let exponential = problem.score(&from.params, None, exp_result.as_ref());
    let t_c = exp_result
        .as_ref()
        .and_then(|r| r.metrics.contact_time_s)
        .ok_or_else(|| Error::Infeasible("the starting strike makes no contact".into()))?;
    let dt = problem.period();
    let t0 = t_c - cfg.ticks_before as f64 * dt;
    let n = cfg.ticks_before + cfg.ticks_after;
    let t_peak = problem.t_h() - from.params.t_margin_s;
    let sampled: Vec<f64> = (0..n)
        .map(|i| {
            let t = t0 + i as f64 * dt;
            from.params.alpha_Nm * (-from.params.gamma_1_s * (t - t_peak).abs()).exp()
        })
        .collect();
    let lim = cfg.limits();
    let mut u = qp::project(&sampled, &lim)?;
    let mut me = Refiner {
        problem,
        from,
        t0,
        dt,
        strikes: 1,
    };
    let (mut best, mut resp) = me.run(&u);
    me.strikes += 1;
    let start = best.clone();
    let mut history = Vec::new();
    let mut rho = cfg.trust_radius;
    let mut iterations = 0;
    let slack_weight = 1e3 * best.objective.max(1.0) / problem.tolerance().max(1e-6);
    'outer: while iterations < cfg.iterations {
        let Some(r0) = resp.take() else {
            break;
        };
        let model = me.linearize(&u, &r0, cfg);
        iterations += 1;
        loop {
            let settings = StepSettings {
                target: 1.0,
                band: cfg.band * 0.5 * problem.tolerance(),
                trust_radius: rho,
                slack_weight,
                proximal: 1e-6,
            };
            let d = qp::step(&u, &model, &lim, &settings)?;
            let trial: Vec<f64> = u.iter().zip(&d).map(|(a, b)| a + b).collect();
            let (c, r) = me.run(&trial);
            me.strikes += 1;
            let accepted = c.objective < best.objective;
            if accepted {
                best = c.clone();
                u = trial;
                resp = r;
            }
            let step = RefineStep {
                iteration: iterations,
                strikes: me.strikes,
                trust_radius_Nm: rho,
                objective: c.objective,
                accepted,
                best_objective: best.objective,
            };
            progress(&step, &best);
            history.push(step);
            if accepted {
                rho = (2.0 * rho).min(cfg.trust_radius_max);
                continue 'outer;
            }
            rho *= 0.5;
            if rho < cfg.trust_radius_min {
                break 'outer;
            }
        }
    }
    Ok(Refinement {
        exponential,
        start,
        best,
        strikes: me.strikes,
        iterations,
        history,
    })
}
