//! Learning tasks on top of the paper's controller.
//!
//! [`PulseTask`] is the one-decision task of `hammer_gym/FR3HammerPulse-v0`: before the strike
//! the agent picks the five parameters of the paper's controller (the joint-7 pulse `alpha`,
//! `gamma`, `T_margin` of Eq. 14 and the lift-up `beta`, `zeta` of Eq. 25); one full strike is
//! then run with them, exactly as a trial of `hammer experiment` ([`Experiment::run_trial`]), and
//! the episode ends. The constant task ([`PulseTask`]) is apart from the per-episode state
//! ([`PulseEpisode`]), as the model and the data of pinocchio.

mod reward;

pub use reward::{RewardTerms, RewardWeights};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::config::ConfigSource;
use crate::controller::ControllerParams;
use crate::error::{Error, Result, check_finite};
use crate::experiment::{Experiment, Variant};
use crate::model::DOF;

/// Number of decision variables (the action's length).
pub const ACTION_DIM: usize = 5;

/// Names of the decision variables, in the action's order.
pub const PARAM_NAMES: [&str; ACTION_DIM] = ["alpha", "gamma", "t_margin", "beta", "zeta"];

/// Joints (1-based) whose planned impact state is observed.
pub const OBS_JOINTS: [usize; 3] = [2, 4, 7];

/// Length of the observation without privileged entries: `q_t` and `qd_t` of [`OBS_JOINTS`],
/// the target force and the planned tip velocity `v_t` (6).
pub const OBS_DIM: usize = 2 * OBS_JOINTS.len() + 1 + 6;

/// Length of the privileged entries appended with [`PulseOptions::privileged_obs`]: the
/// target-height offset (m) and the load-cell stiffness scale.
pub const PRIVILEGED_DIM: usize = 2;

/// Box bounds of the decision variables, in SI units (action -1 maps to `lo`, +1 to `hi`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ParamBounds {
    /// Lower bounds: `alpha` (N m), `gamma` (1/s), `t_margin` (s), `beta` (N), `zeta` (1/s).
    pub lo: [f64; ACTION_DIM],
    /// Upper bounds, same order and units.
    pub hi: [f64; ACTION_DIM],
}

impl Default for ParamBounds {
    /// alpha [0, 12] N m, gamma [100, 1000] 1/s, T_margin [0, 8] ms, beta [0, 80] N,
    /// zeta [20, 300] 1/s.
    fn default() -> Self {
        Self {
            lo: [0.0, 100.0, 0.0, 0.0, 20.0],
            hi: [12.0, 1000.0, 0.008, 80.0, 300.0],
        }
    }
}

/// Per-episode randomization ranges (used with [`PulseOptions::randomize`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Randomization {
    /// Half-width of the uniform offset of the actual load-cell height against the planned one
    /// (m, world z; default 0.002).
    pub height_offset_m: f64,
    /// Range of the uniform scale of the load-cell spring stiffness (default [0.8, 1.25]); the
    /// damping is scaled by its square root (the damping ratio is kept).
    pub stiffness_scale: [f64; 2],
}

impl Default for Randomization {
    fn default() -> Self {
        Self {
            height_offset_m: 0.002,
            stiffness_scale: [0.8, 1.25],
        }
    }
}

/// The options of a [`PulseTask`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PulseOptions {
    /// Experiment whose plan, timing, target and sensor noise are used (default "exp2").
    pub experiment: String,
    /// Controller preset the other parameters come from (default "P1").
    pub preset: String,
    /// Target peak load-cell force (N, default 1200).
    pub target_force_n: f64,
    /// If set, the target force of each episode is drawn uniformly from this range (N) instead
    /// (default None).
    pub target_force_range_n: Option<[f64; 2]>,
    /// The reward's weights and counted joints.
    pub reward: RewardWeights,
    /// Bounds of the decision variables.
    pub bounds: ParamBounds,
    /// Randomize the load-cell height and stiffness per episode (default false).
    pub randomize: bool,
    /// Ranges of the randomization.
    pub randomization: Randomization,
    /// Sensor noise on the measured q and qd, as the experiment file (default false).
    pub sensor_noise: bool,
    /// Append the episode's randomized values to the observation (default false).
    pub privileged_obs: bool,
}

impl Default for PulseOptions {
    fn default() -> Self {
        Self {
            experiment: "exp2".into(),
            preset: "P1".into(),
            target_force_n: 1200.0,
            target_force_range_n: None,
            reward: RewardWeights::default(),
            bounds: ParamBounds::default(),
            randomize: false,
            randomization: Randomization::default(),
            sensor_noise: false,
            privileged_obs: false,
        }
    }
}

impl PulseOptions {
    /// Checks every value; errors name the option.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str, message: String| Error::InvalidArgument {
            what: what.into(),
            message,
        };
        if !(self.target_force_n.is_finite() && self.target_force_n > 0.0) {
            return Err(bad(
                "target_force_n",
                format!(
                    "expected a positive force in N, found {}",
                    self.target_force_n
                ),
            ));
        }
        if let Some([f0, f1]) = self.target_force_range_n {
            if !(f0.is_finite() && f1.is_finite() && 0.0 < f0 && f0 <= f1) {
                return Err(bad(
                    "target_force_range_n",
                    format!("expected 0 < lo <= hi in N, found [{f0}, {f1}]"),
                ));
            }
        }
        self.reward.validate()?;
        check_finite("bounds.lo", &self.bounds.lo)?;
        check_finite("bounds.hi", &self.bounds.hi)?;
        for (i, name) in PARAM_NAMES.iter().enumerate() {
            let (lo, hi) = (self.bounds.lo[i], self.bounds.hi[i]);
            if !(0.0 <= lo && lo <= hi) {
                return Err(bad(
                    "bounds",
                    format!("expected 0 <= lo <= hi for {name}, found [{lo}, {hi}]"),
                ));
            }
        }
        if self.bounds.hi[0] > 0.0 && self.bounds.lo[1] <= 0.0 {
            return Err(bad(
                "bounds",
                "expected gamma > 0 when alpha may be positive".into(),
            ));
        }
        let r = &self.randomization;
        check_finite("randomization.height_offset_m", &[r.height_offset_m])?;
        check_finite("randomization.stiffness_scale", &r.stiffness_scale)?;
        if r.height_offset_m < 0.0 {
            return Err(bad(
                "randomization.height_offset_m",
                format!(
                    "expected a non-negative half-width, found {}",
                    r.height_offset_m
                ),
            ));
        }
        let [s0, s1] = r.stiffness_scale;
        if !(0.0 < s0 && s0 <= s1) {
            return Err(bad(
                "randomization.stiffness_scale",
                format!("expected 0 < lo <= hi, found [{s0}, {s1}]"),
            ));
        }
        Ok(())
    }
}

/// The per-episode state: what [`PulseTask::reset`] drew.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PulseEpisode {
    /// The episode's seed (also seeds the sensor noise of the strike).
    pub seed: u64,
    /// Actual load-cell height minus the planned one (m, world z).
    pub height_offset_m: f64,
    /// Scale of the load-cell spring stiffness.
    pub stiffness_scale: f64,
    /// Target peak force (N).
    pub target_force_n: f64,
}

/// The figures of one strike.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PulseMetrics {
    /// Peak `|tau_J - g(q)|` per joint over M2 and M3 (N m).
    pub peak_tau_nm: [f64; DOF],
    /// Peak load-cell force (N).
    pub peak_force_n: f64,
    /// Load-cell impulse over 5 ms from the first contact tick (N s).
    pub impulse_ns: f64,
    /// First contact tick (s), if any.
    pub contact_time_s: Option<f64>,
    /// The M2 -> M3 switch time (s), if it fired.
    pub t_switch_s: Option<f64>,
}

/// The result of [`PulseTask::step`].
#[derive(Clone, Debug, PartialEq)]
pub struct PulseStep {
    /// The observation after the strike (the same as at reset: the episode has one decision).
    pub obs: Vec<f64>,
    /// The reward's terms ([`RewardTerms::total`] is the reward).
    pub reward: RewardTerms,
    /// The controller parameters that were run.
    pub params: ControllerParams,
    /// The strike's figures.
    pub metrics: PulseMetrics,
}

/// The constant task: the planned experiment, the base preset and the options.
#[derive(Clone, Debug)]
pub struct PulseTask {
    options: PulseOptions,
    experiment: Experiment,
    base: ControllerParams,
}

impl PulseTask {
    /// Plans the task from the embedded configs.
    pub fn new(options: PulseOptions) -> Result<Self> {
        Self::with_source(&ConfigSource::embedded(), options)
    }

    /// Plans the task from `source` (configs override the embedded defaults file by file).
    pub fn with_source(source: &ConfigSource, options: PulseOptions) -> Result<Self> {
        options.validate()?;
        let experiment = Experiment::load(source, &options.experiment)?;
        let presets = crate::controller::load_presets(source)?;
        let base = presets
            .get(&options.preset)
            .cloned()
            .ok_or_else(|| Error::InvalidArgument {
                what: "preset".into(),
                message: format!(
                    "no preset {:?} in controllers.toml (have {:?})",
                    options.preset,
                    presets.keys().collect::<Vec<_>>()
                ),
            })?;
        Ok(Self {
            options,
            experiment,
            base,
        })
    }

    /// The options.
    pub fn options(&self) -> &PulseOptions {
        &self.options
    }

    /// The planned experiment.
    pub fn experiment(&self) -> &Experiment {
        &self.experiment
    }

    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        OBS_DIM
            + if self.options.privileged_obs {
                PRIVILEGED_DIM
            } else {
                0
            }
    }

    /// Draws episode `seed` (deterministic: the same seed gives the same episode).
    pub fn new_episode(&self, seed: u64) -> PulseEpisode {
        let (mut height_offset_m, mut stiffness_scale) = (0.0, 1.0);
        if self.options.randomize {
            // A stream of its own, apart from the strike's sensor noise (seeded by `seed`).
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5155_4c53_4554_4153);
            let r = &self.options.randomization;
            let u: f64 = rng.random();
            height_offset_m = r.height_offset_m * (2.0 * u - 1.0);
            let u: f64 = rng.random();
            stiffness_scale =
                r.stiffness_scale[0] + u * (r.stiffness_scale[1] - r.stiffness_scale[0]);
        }
        let target_force_n = match self.options.target_force_range_n {
            // A stream of its own too: the same seed gives the same load cell with and without
            // a target range.
            Some([f0, f1]) => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5441_5247_4554_464e);
                let u: f64 = rng.random();
                f0 + u * (f1 - f0)
            }
            None => self.options.target_force_n,
        };
        PulseEpisode {
            seed,
            height_offset_m,
            stiffness_scale,
            target_force_n,
        }
    }

    /// The observation of `ep`: `q_t` (rad) and `qd_t` (rad/s) of joints 2, 4, 7, the target
    /// force (N), the planned tip velocity `v_t` (world, m/s and rad/s) and, with privileged
    /// entries, the height offset (m) and the stiffness scale.
    pub fn observe(&self, ep: &PulseEpisode) -> Vec<f64> {
        let plan = &self.experiment.plan;
        let mut obs = Vec::with_capacity(self.obs_dim());
        obs.extend(OBS_JOINTS.iter().map(|&j| plan.q_t[j - 1]));
        obs.extend(OBS_JOINTS.iter().map(|&j| plan.qd_t[j - 1]));
        obs.push(ep.target_force_n);
        obs.extend_from_slice(&self.experiment.spec.plan.v_t);
        if self.options.privileged_obs {
            obs.push(ep.height_offset_m);
            obs.push(ep.stiffness_scale);
        }
        obs
    }

    /// Starts episode `seed`: returns its state and observation.
    pub fn reset(&self, seed: u64) -> (PulseEpisode, Vec<f64>) {
        let ep = self.new_episode(seed);
        let obs = self.observe(&ep);
        (ep, obs)
    }

    /// The physical values of `action` (shape (5,), finite; entries are clipped to [-1, 1] and
    /// mapped affinely onto the bounds): `[alpha (N m), gamma (1/s), t_margin (s), beta (N),
    /// zeta (1/s)]`.
    pub fn action_to_values(&self, action: &[f64]) -> Result<[f64; ACTION_DIM]> {
        if action.len() != ACTION_DIM {
            return Err(Error::Shape {
                what: "action".into(),
                expected: format!("shape ({ACTION_DIM},)"),
                found: format!("({},)", action.len()),
            });
        }
        check_finite("action", action)?;
        let b = &self.options.bounds;
        Ok(std::array::from_fn(|i| {
            let u = 0.5 * (action[i].clamp(-1.0, 1.0) + 1.0);
            b.lo[i] + u * (b.hi[i] - b.lo[i])
        }))
    }

    /// The controller parameters of `action`: the base preset with the five values replaced.
    pub fn params(&self, action: &[f64]) -> Result<ControllerParams> {
        let [alpha, gamma, t_margin, beta, zeta] = self.action_to_values(action)?;
        Ok(ControllerParams {
            name: format!("{}+action", self.base.name),
            alpha,
            gamma,
            t_margin,
            beta,
            zeta,
            ..self.base.clone()
        })
    }

    /// Runs the strike of `action` in episode `ep` (a trial of [`Experiment::run_trial`] with
    /// the episode's load cell) and scores it. No panics: bad input is an [`Error`].
    pub fn step(&self, ep: &PulseEpisode, action: &[f64]) -> Result<PulseStep> {
        let params = self.params(action)?;
        let mut exp = self.experiment.clone();
        let var = &mut exp.spec.variation;
        // The task draws the load-cell error itself (per episode, from the options).
        var.target_error_m = 0.0;
        if !self.options.sensor_noise {
            var.q_noise_rad = 0.0;
            var.qd_noise_rad_s = 0.0;
        }
        let lc = &mut exp.sim.loadcell;
        lc.pose.surface_center[2] += ep.height_offset_m;
        lc.spring.stiffness *= ep.stiffness_scale;
        lc.spring.damping *= ep.stiffness_scale.sqrt();
        let trial = exp.run_trial(&params, 0, ep.seed, &Variant::nominal(), false)?;
        let metrics = PulseMetrics {
            peak_tau_nm: trial.metrics.peak_tau_nm,
            peak_force_n: trial.metrics.peak_force_n,
            impulse_ns: trial.impulse_ns,
            contact_time_s: trial.metrics.contact_time_s,
            t_switch_s: trial.t_switch,
        };
        let tau_max = exp.sim.robot.tau_max();
        let reward = self.options.reward.terms(
            &metrics.peak_tau_nm,
            tau_max.as_slice(),
            metrics.peak_force_n,
            ep.target_force_n,
        );
        if !reward.total().is_finite() {
            return Err(Error::Diverged {
                time_s: exp.plan.timing.t_l,
                detail: format!("non-finite reward terms {reward:?}"),
            });
        }
        Ok(PulseStep {
            obs: self.observe(ep),
            reward,
            params,
            metrics,
        })
    }
}

#[cfg(test)]
mod tests;
