//! The objective of `hammer tune` and its refinement: the [`Problem`] (an experiment's strike
//! with the base preset), its decision variables ([`Params`]), the [`Target`] and the scored
//! [`Candidate`].
//!
//! Decision variables (bounds in `configs/tune.toml`): strike speed (as a ratio to the base
//! preset's speed scaled to the target), alpha, gamma, T_margin, beta,
//! zeta, searched in the unit box. Objective: `sum_j w_j peak|tau_J,j - g_j|` (joint 7 by
//! default) plus an exact (linear) penalty on the delivered peak force (or impulse) outside
//! `target (1 +- tolerance / 2)`, scaled by the base preset's objective, so that any feasible
//! candidate beats any infeasible one. A strike that fails (no contact, a limit, divergence) is
//! infeasible: `+inf`, which CMA-ES ranks worst. The experiment's trial variation is switched
//! off, so each candidate is one deterministic strike.

use hammer_env::config::ConfigSource;
use hammer_env::controller::{ControllerParams, PulseTable};
use hammer_env::experiment::{Experiment, Variant};
use hammer_env::model::DOF;
use hammer_env::trial::TrialResult;
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::settings::TuneConfig;

/// The impact the task needs.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub enum Target {
    /// Peak load-cell force (N).
    ForceN(f64),
    /// Impulse over the 5 ms after first contact (N s).
    ImpulseNs(f64),
}

/// One evaluated candidate.
#[allow(non_snake_case)] // the JSON keys carry their units, as `docs/research/design.md`'s interfaces do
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

/// The point `u` in [0, 1] (clamped) of the bounds `b`.
pub(crate) fn lerp(b: [f64; 2], u: f64) -> f64 {
    b[0] + (b[1] - b[0]) * u.clamp(0.0, 1.0)
}

/// The unit coordinate of `v` within the bounds `b` (clamped; 0 for equal bounds).
pub(crate) fn unlerp(b: [f64; 2], v: f64) -> f64 {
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
        let exp = Experiment::load(source, &cfg.search.experiment)?;
        Self::with_experiment(source, exp, cfg, target, weights)
    }

    /// As [`Problem::new`] in the experiment `exp` (for example one draw of a task
    /// distribution, [`crate::draws::DrawSet`]) in place of `cfg.search.experiment`'s; the base
    /// preset still comes from `source`'s `controllers.toml`.
    pub fn with_experiment(
        source: &ConfigSource,
        mut exp: Experiment,
        cfg: TuneConfig,
        target: Target,
        weights: [f64; DOF],
    ) -> Result<Self, Error> {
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
}
