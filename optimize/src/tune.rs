//! `hammer tune`: the pulse and lift-up parameters that deliver a required impact with the least
//! reaction torque, by CMA-ES over full simulated strikes.
//!
//! Decision variables (bounds in `configs/tune.toml`): strike speed (as a ratio to the base
//! preset's speed scaled to the target), alpha, gamma, T_margin, beta,
//! zeta, searched in the unit box. Objective: `sum_j w_j peak|tau_J,j - g_j|` (joint 7 by
//! default) plus an exact (linear) penalty on the delivered peak force (or impulse) outside
//! `target (1 +- tolerance / 2)`, scaled by the base preset's objective, so that any feasible
//! candidate beats any infeasible one. A strike that fails (no contact, a limit, divergence) is
//! infeasible: `+inf`, which CMA-ES ranks worst. The experiment's trial variation is switched
//! off, so each candidate is one deterministic strike.

use std::ops::ControlFlow;
use std::path::Path;

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_env::controller::{ControllerParams, PulseTable};
use hammer_env::experiment::{Experiment, TrialResult, Variant};
use hammer_env::model::DOF;
use serde::{Deserialize, Serialize};

use crate::cmaes::{Bounds, CmaEs, Options, Progress, Snapshot};
use crate::error::Error;

/// `configs/tune.toml`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TuneConfig {
    /// Bounds of the decision variables.
    pub bounds: TuneBounds,
    /// The search.
    pub search: SearchConfig,
    /// The QP refinement of a free-form pulse after the search (defaults if absent).
    #[serde(default)]
    pub refine: crate::refine::RefineConfig,
}

impl ConfigFile for TuneConfig {
    const FILE: &'static str = "tune.toml";

    /// Every bound finite and ordered (`lower <= upper`; equal fixes the variable), the speed
    /// ratio and gamma positive, zeta and beta non-negative, the tolerance in (0, 1], a budget
    /// of at least one strike, at most 20 restarts and a usable `[refine]`: all checked before
    /// any strike, errors naming the file and the key.
    fn validate(&self, file: &Path) -> hammer_env::Result<()> {
        let fail = |key: &str, message: String| hammer_env::Error::config(file, key, message);
        let b = &self.bounds;
        for (key, [lo, hi], min) in [
            ("bounds.speed_ratio", b.speed_ratio, Some((0.0, true))),
            ("bounds.alpha", b.alpha, None),
            ("bounds.gamma", b.gamma, Some((0.0, true))),
            ("bounds.t_margin", b.t_margin, None),
            ("bounds.beta", b.beta, Some((0.0, false))),
            ("bounds.zeta", b.zeta, Some((0.0, false))),
        ] {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(fail(
                    key,
                    format!("expected finite bounds [lower, upper], found [{lo}, {hi}]"),
                ));
            }
            if lo > hi {
                return Err(fail(
                    key,
                    format!(
                        "expected [lower, upper] with lower <= upper, found [{lo}, {hi}] (reversed)"
                    ),
                ));
            }
            if let Some((m, strict)) = min {
                if lo < m || (strict && lo <= m) {
                    let op = if strict { ">" } else { ">=" };
                    return Err(fail(
                        key,
                        format!("expected bounds {op} {m}, found a lower bound of {lo}"),
                    ));
                }
            }
        }
        let t = self.search.tolerance;
        if !(t.is_finite() && t > 0.0 && t <= 1.0) {
            return Err(fail(
                "search.tolerance",
                format!("expected a relative tolerance in (0, 1], found {t}"),
            ));
        }
        if self.search.budget == 0 {
            return Err(fail(
                "search.budget",
                "expected at least 1 strike, found 0".into(),
            ));
        }
        if self.search.restarts > 20 {
            return Err(fail(
                "search.restarts",
                format!(
                    "expected at most 20 IPOP restarts (each doubles the population), found {}",
                    self.search.restarts
                ),
            ));
        }
        for (key, v) in [
            ("search.base", &self.search.base),
            ("search.experiment", &self.search.experiment),
        ] {
            if v.trim().is_empty() {
                return Err(fail(key, "expected a name, found an empty string".into()));
            }
        }
        let r = &self.refine;
        for (key, v) in [
            ("refine.fd_step", r.fd_step),
            ("refine.trust_radius", r.trust_radius),
            ("refine.trust_radius_max", r.trust_radius_max),
            ("refine.trust_radius_min", r.trust_radius_min),
            ("refine.u_max", r.u_max),
            ("refine.rate_max", r.rate_max),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(fail(key, format!("expected a positive number, found {v}")));
            }
        }
        for (key, v) in [
            ("refine.row_fraction", r.row_fraction),
            ("refine.band", r.band),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err(fail(
                    key,
                    format!("expected a fraction in (0, 1], found {v}"),
                ));
            }
        }
        if !(r.trust_radius_min <= r.trust_radius && r.trust_radius <= r.trust_radius_max) {
            return Err(fail(
                "refine.trust_radius",
                format!(
                    "expected trust_radius_min <= trust_radius <= trust_radius_max, found {} <= {} <= {}",
                    r.trust_radius_min, r.trust_radius, r.trust_radius_max
                ),
            ));
        }
        if r.iterations > 0 && r.ticks_before + r.ticks_after == 0 {
            return Err(fail(
                "refine.ticks_before",
                "expected at least one pulse value (ticks_before + ticks_after > 0)".into(),
            ));
        }
        Ok(())
    }
}

/// Lower and upper bound of each decision variable.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TuneBounds {
    /// Face speed at the impact relative to the start speed: the base preset's speed scaled by
    /// `target / delivered` (the peak force and the impulse grow about linearly with the speed),
    /// so that the box suits any target.
    pub speed_ratio: [f64; 2],
    /// Pulse peak (N m).
    pub alpha: [f64; 2],
    /// Pulse sharpness (1/s).
    pub gamma: [f64; 2],
    /// Pulse lead (s).
    pub t_margin: [f64; 2],
    /// Lifting force (N).
    pub beta: [f64; 2],
    /// Lift decay (1/s).
    pub zeta: [f64; 2],
}

/// How the search runs.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SearchConfig {
    /// Preset to start from and compare with.
    pub base: String,
    /// Experiment whose setting is tuned.
    pub experiment: String,
    /// Relative tolerance on the delivered impact.
    pub tolerance: f64,
    /// Strikes at most.
    pub budget: usize,
    /// IPOP restarts.
    pub restarts: usize,
    /// Seed of CMA-ES.
    pub seed: u64,
}

/// The impact the task needs.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub enum Target {
    /// Peak load-cell force (N).
    ForceN(f64),
    /// Impulse over the 5 ms after first contact (N s).
    ImpulseNs(f64),
}

/// One evaluated candidate.
#[allow(non_snake_case)] // the JSON keys carry their units, as DESIGN.md's interfaces do
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Candidate {
    /// Physical parameters.
    pub params: Params,
    /// The free-form pulse replacing Eq. (14), if any (then `alpha` and `gamma` are unused).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pulse_table: Option<PulseTable>,
    /// Delivered peak force (N).
    pub peak_force_N: f64,
    /// Delivered impulse, 5 ms window (N s).
    pub impulse_Ns: f64,
    /// Peak |tau_J - g| per joint over M2 and M3 (N m).
    pub peak_tau_Nm: [f64; DOF],
    /// Objective (weighted torque plus penalty; `+inf` for a failed strike, written `null` in
    /// JSON and read back as `+inf`).
    #[serde(deserialize_with = "f64_or_inf")]
    pub objective: f64,
    /// Whether the impact is within the tolerance.
    pub feasible: bool,
}

/// An `f64` of which `null` (JSON's spelling of a non-finite number) reads as `+inf`.
fn f64_or_inf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// The decision variables in physical units.
#[allow(non_snake_case)] // the JSON keys carry their units
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Params {
    /// Face speed at the impact (m/s).
    pub speed_m_s: f64,
    /// Pulse peak (N m).
    pub alpha_Nm: f64,
    /// Pulse sharpness (1/s).
    pub gamma_1_s: f64,
    /// Pulse lead (s).
    pub t_margin_s: f64,
    /// Lifting force (N).
    pub beta_N: f64,
    /// Lift decay (1/s).
    pub zeta_1_s: f64,
}

/// A prepared tuning problem.
pub struct Problem {
    exp: Experiment,
    base: ControllerParams,
    base_speed: f64,
    /// The speed the search starts from and scales its speed ratio with (m/s).
    start_speed: f64,
    cfg: TuneConfig,
    target: Target,
    weights: [f64; DOF],
    scale: f64,
}

fn lerp(b: [f64; 2], u: f64) -> f64 {
    b[0] + (b[1] - b[0]) * u.clamp(0.0, 1.0)
}

fn unlerp(b: [f64; 2], v: f64) -> f64 {
    if b[1] > b[0] {
        ((v - b[0]) / (b[1] - b[0])).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

impl Problem {
    /// Loads the experiment and the base preset from `source` with `cfg`, for `target` and joint
    /// weights `weights` (index 0 = joint 1).
    pub fn new(
        source: &ConfigSource,
        cfg: TuneConfig,
        target: Target,
        weights: [f64; DOF],
    ) -> Result<Self, Error> {
        let mut exp = Experiment::load(source, &cfg.search.experiment)?;
        exp.spec.variation.q_noise_rad = 0.0;
        exp.spec.variation.qd_noise_rad_s = 0.0;
        exp.spec.variation.target_error_m = 0.0;
        let presets = hammer_env::controller::load_presets(source)?;
        let base =
            presets
                .get(&cfg.search.base)
                .cloned()
                .ok_or_else(|| Error::InvalidParameter {
                    name: "search.base",
                    reason: format!("no preset {:?} in controllers.toml", cfg.search.base),
                })?;
        let base_speed = exp.spec.plan.face_speed();
        if base_speed.is_nan() || base_speed <= 0.0 || weights.iter().all(|w| *w <= 0.0) {
            return Err(Error::InvalidParameter {
                name: "weights",
                reason: "expected a positive weight and a moving plan".into(),
            });
        }
        let mut p = Self {
            exp,
            base,
            base_speed,
            start_speed: base_speed,
            cfg,
            target,
            weights,
            scale: 1.0,
        };
        let b = p.evaluate_params(&p.base_params());
        p.scale = b
            .peak_tau_Nm
            .iter()
            .zip(&p.weights)
            .map(|(t, w)| t * w)
            .sum::<f64>()
            .max(1e-3);
        let got = match target {
            Target::ForceN(_) => b.peak_force_N,
            Target::ImpulseNs(_) => b.impulse_Ns,
        };
        if got > 0.0 && got.is_finite() {
            // Towards the base speed (geometrically) while that strike fails, e.g. a target
            // beyond the joint-velocity limits: the search then starts where strikes work.
            let mut ratio = p.target_value() / got;
            for _ in 0..8 {
                let trial = Params {
                    speed_m_s: base_speed * ratio,
                    ..p.base_params()
                };
                if p.evaluate_params(&trial).peak_force_N > 0.0 {
                    break;
                }
                ratio = ratio.sqrt();
            }
            p.start_speed = base_speed * ratio;
        }
        Ok(p)
    }

    /// The base preset as decision variables.
    pub fn base_params(&self) -> Params {
        Params {
            speed_m_s: self.base_speed,
            alpha_Nm: self.base.alpha,
            gamma_1_s: self.base.gamma,
            t_margin_s: self.base.t_margin,
            beta_N: self.base.beta,
            zeta_1_s: self.base.zeta,
        }
    }

    /// Where CMA-ES starts: the base preset at the start speed (speed ratio 1).
    pub fn start_params(&self) -> Params {
        Params {
            speed_m_s: self.start_speed,
            ..self.base_params()
        }
    }

    /// Unit-box coordinates of `p`.
    pub fn encode(&self, p: &Params) -> Vec<f64> {
        let b = &self.cfg.bounds;
        vec![
            unlerp(b.speed_ratio, p.speed_m_s / self.start_speed),
            unlerp(b.alpha, p.alpha_Nm),
            unlerp(b.gamma, p.gamma_1_s),
            unlerp(b.t_margin, p.t_margin_s),
            unlerp(b.beta, p.beta_N),
            unlerp(b.zeta, p.zeta_1_s),
        ]
    }

    /// Physical parameters of unit-box coordinates `u`.
    pub fn decode(&self, u: &[f64]) -> Params {
        let b = &self.cfg.bounds;
        Params {
            speed_m_s: self.start_speed * lerp(b.speed_ratio, u[0]),
            alpha_Nm: lerp(b.alpha, u[1]),
            gamma_1_s: lerp(b.gamma, u[2]),
            t_margin_s: lerp(b.t_margin, u[3]),
            beta_N: lerp(b.beta, u[4]),
            zeta_1_s: lerp(b.zeta, u[5]),
        }
    }

    /// The controller of decision variables `p` (preset "tuned"; with the strike speed if it
    /// differs from the experiment's) and, optionally, a free-form pulse replacing Eq. (14).
    pub fn controller(&self, p: &Params, table: Option<&PulseTable>) -> ControllerParams {
        let mut c = self.base.clone();
        c.name = "tuned".into();
        (c.alpha, c.gamma, c.t_margin, c.beta, c.zeta) =
            (p.alpha_Nm, p.gamma_1_s, p.t_margin_s, p.beta_N, p.zeta_1_s);
        c.speed = ((p.speed_m_s / self.base_speed - 1.0).abs() > 1e-12).then_some(p.speed_m_s);
        if let Some(t) = table {
            c.alpha = 0.0;
            c.gamma = 0.0;
            c.pulse_table = Some(t.clone());
        }
        c
    }

    /// The controller of candidate `c`.
    pub fn controller_of(&self, c: &Candidate) -> ControllerParams {
        self.controller(&c.params, c.pulse_table.as_ref())
    }

    /// One strike of `ctrl` in the tuned setting (trace kept if `keep_trace`); `None` if it
    /// fails (a limit, divergence, an infeasible plan).
    pub fn strike(&self, ctrl: &ControllerParams, keep_trace: bool) -> Option<TrialResult> {
        let exp = self.exp.for_preset(ctrl).ok()?;
        exp.run_trial(ctrl, 0, 0, &Variant::nominal(), keep_trace)
            .ok()
    }

    /// The control period (s).
    pub fn period(&self) -> f64 {
        self.exp.sim.sim.control.period
    }

    /// The planned impact time `T_h` (s).
    pub fn t_h(&self) -> f64 {
        self.exp.plan.timing.t_h
    }

    /// The objective's weights per joint (index 0 = joint 1).
    pub fn weights(&self) -> &[f64; DOF] {
        &self.weights
    }

    /// The target.
    pub fn target(&self) -> Target {
        self.target
    }

    /// The relative tolerance on the delivered figure.
    pub fn tolerance(&self) -> f64 {
        self.cfg.search.tolerance
    }

    /// The tuning configuration.
    pub fn config(&self) -> &TuneConfig {
        &self.cfg
    }

    /// The delivered figure of a strike (peak force in N or impulse in N s, as the target).
    pub fn figure(&self, r: &TrialResult) -> f64 {
        match self.target {
            Target::ForceN(_) => r.metrics.peak_force_n,
            Target::ImpulseNs(_) => r.impulse_ns,
        }
    }

    /// The target's value (N or N s).
    pub fn target_value(&self) -> f64 {
        match self.target {
            Target::ForceN(f) | Target::ImpulseNs(f) => f,
        }
    }

    /// The candidate of strike `r` (None: failed) with decision variables `p` and `table`.
    pub fn score(
        &self,
        p: &Params,
        table: Option<&PulseTable>,
        r: Option<&TrialResult>,
    ) -> Candidate {
        let failed = Candidate {
            params: *p,
            pulse_table: table.cloned(),
            peak_force_N: 0.0,
            impulse_Ns: 0.0,
            peak_tau_Nm: [0.0; DOF],
            objective: f64::INFINITY,
            feasible: false,
        };
        let Some(r) = r else { return failed };
        if r.metrics.contact_time_s.is_none() || !r.metrics.peak_force_n.is_finite() {
            return failed;
        }
        let torque: f64 = r
            .metrics
            .peak_tau_nm
            .iter()
            .zip(&self.weights)
            .map(|(t, w)| t * w)
            .sum();
        let want = self.target_value();
        let dev = (self.figure(r) - want).abs() / want;
        let violation = (dev - 0.5 * self.cfg.search.tolerance).max(0.0);
        Candidate {
            params: *p,
            pulse_table: table.cloned(),
            peak_force_N: r.metrics.peak_force_n,
            impulse_Ns: r.impulse_ns,
            peak_tau_Nm: r.metrics.peak_tau_nm,
            objective: torque + 100.0 * self.scale * violation,
            feasible: dev <= self.cfg.search.tolerance,
        }
    }

    /// One strike with `p`; a failed strike is an infeasible candidate with objective `+inf`.
    pub fn evaluate_params(&self, p: &Params) -> Candidate {
        let r = self.strike(&self.controller(p, None), false);
        self.score(p, None, r.as_ref())
    }

    /// CMA-ES options of the search.
    pub fn options(&self) -> Options {
        Options {
            seed: self.cfg.search.seed,
            bounds: Some(Bounds::new(vec![0.0; 6], vec![1.0; 6])),
            restarts: self.cfg.search.restarts,
            max_fevals: Some(self.cfg.search.budget),
            // The budget bounds what it says: no generation that would exceed it.
            strict_budget: true,
            ..Options::default()
        }
    }

    /// Runs (or, from `resume`, continues) the search; `progress` sees every generation. Returns
    /// the better of CMA-ES's best and the start (which CMA-ES samples around, never evaluates).
    pub fn run(
        &self,
        resume: Option<Snapshot>,
        mut progress: impl FnMut(&Progress<'_>),
    ) -> Result<(Candidate, usize), Error> {
        let options = self.options();
        let mut es = match resume {
            Some(s) => CmaEs::from_snapshot(s, Some(&options))?,
            None => CmaEs::new(&self.encode(&self.start_params()), 0.25, &options)?,
        };
        let outcome = es.run(
            |u| self.evaluate_params(&self.decode(u)).objective,
            |p| {
                progress(p);
                ControlFlow::Continue(())
            },
        )?;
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
