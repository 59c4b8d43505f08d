//! The settings of `hammer tune`: `configs/tune.toml` (the bounds of the decision variables, the
//! search, the refinement), checked before any strike.

use std::path::Path;

use hammer_env::config::ConfigFile;
use serde::{Deserialize, Serialize};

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
    pub refine: RefineConfig,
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
        if let Err((key, message)) = self.refine.check() {
            return Err(fail(key, message));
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

/// `[refine]` of `configs/tune.toml`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RefineConfig {
    /// Pulse values before the first-contact tick (ticks).
    pub ticks_before: usize,
    /// Pulse values from the first-contact tick on (ticks).
    pub ticks_after: usize,
    /// Linearizations at most (each costs `ticks_before + ticks_after + 1` strikes, plus one per
    /// trial step). 0: no refinement.
    pub iterations: usize,
    /// Finite-difference step (N m).
    pub fd_step: f64,
    /// Initial trust-region radius (N m per value).
    pub trust_radius: f64,
    /// Largest trust-region radius (N m).
    pub trust_radius_max: f64,
    /// The refinement stops when the radius falls below this (N m).
    pub trust_radius_min: f64,
    /// Ticks whose `|tau|` is within this fraction of the joint's peak enter the minimax.
    pub row_fraction: f64,
    /// Half-width of the figure's band in the linear model, as a fraction of half the tolerance
    /// (the objective's penalty-free band).
    pub band: f64,
    /// Torque limit of the pulse (N m; FR3 joint 7: 12).
    pub u_max: f64,
    /// Rate limit of the pulse (N m per tick; libfranka: 1000 N m/s at 1 kHz).
    pub rate_max: f64,
}

impl Default for RefineConfig {
    fn default() -> Self {
        Self {
            ticks_before: 25,
            ticks_after: 25,
            iterations: 12,
            fd_step: 0.1,
            trust_radius: 1.0,
            trust_radius_max: 4.0,
            trust_radius_min: 0.03,
            row_fraction: 0.6,
            band: 0.9,
            u_max: 12.0,
            rate_max: 1.0,
        }
    }
}

impl RefineConfig {
    /// The one check of the values (`tune.toml`'s `[refine]` and the API's): every step and
    /// radius positive and finite, the fractions in (0, 1], the radii ordered, a window of at
    /// least one tick when it refines; `Err((key, what was expected and found))`.
    pub(crate) fn check(&self) -> Result<(), (&'static str, String)> {
        for (key, v) in [
            ("refine.fd_step", self.fd_step),
            ("refine.trust_radius", self.trust_radius),
            ("refine.trust_radius_max", self.trust_radius_max),
            ("refine.trust_radius_min", self.trust_radius_min),
            ("refine.u_max", self.u_max),
            ("refine.rate_max", self.rate_max),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((key, format!("expected a positive number, found {v}")));
            }
        }
        for (key, v) in [
            ("refine.row_fraction", self.row_fraction),
            ("refine.band", self.band),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err((key, format!("expected a fraction in (0, 1], found {v}")));
            }
        }
        if !(self.trust_radius_min <= self.trust_radius
            && self.trust_radius <= self.trust_radius_max)
        {
            return Err((
                "refine.trust_radius",
                format!(
                    "expected trust_radius_min <= trust_radius <= trust_radius_max, found {} <= {} <= {}",
                    self.trust_radius_min, self.trust_radius, self.trust_radius_max
                ),
            ));
        }
        if self.iterations > 0 && self.ticks_before + self.ticks_after == 0 {
            return Err((
                "refine.ticks_before",
                "expected at least one pulse value (ticks_before + ticks_after > 0)".into(),
            ));
        }
        Ok(())
    }

    /// [`Self::check`] as the optimizer's error.
    pub fn validate(&self) -> Result<(), Error> {
        self.check()
            .map_err(|(name, reason)| Error::InvalidParameter { name, reason })
    }
}
