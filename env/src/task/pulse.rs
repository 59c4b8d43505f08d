//! [`PulseTask`], the one-decision task of `hammer_gym/FR3HammerPulse-v0`: before the strike
//! the agent picks the five parameters of the paper's controller (the joint-7 pulse `alpha`,
//! `gamma`, `T_margin` of Eq. 14 and the lift-up `beta`, `zeta` of Eq. 25); one full strike is
//! then run with them, exactly as a trial of `hammer experiment` ([`Experiment::run_trial`]), and
//! the episode ends.

use std::sync::Arc;

use serde::Serialize;

use crate::config::ConfigSource;
use crate::controller::ControllerParams;
use crate::error::{Error, Result, check_finite};
use crate::experiment::{Experiment, Variant};
use crate::model::DOF;
use crate::trial::Trial;

use super::options::{Episode, TaskOptions, TaskSetup};
use super::reward::RewardTerms;

/// Number of decision variables (the action's length).
pub const ACTION_DIM: usize = 5;

/// Names of the decision variables, in the action's order.
pub const PARAM_NAMES: [&str; ACTION_DIM] = ["alpha", "gamma", "t_margin", "beta", "zeta"];

/// Joints (1-based) whose planned impact state is observed.
pub const OBS_JOINTS: [usize; 3] = [2, 4, 7];

/// Length of the observation without privileged entries: `q_t` and `qd_t` of [`OBS_JOINTS`],
/// the target (N or N s) and the planned tip velocity `v_t` (6).
pub const OBS_DIM: usize = 2 * OBS_JOINTS.len() + 1 + 6;

/// Length of the privileged entries appended with [`TaskOptions::privileged_obs`]: the
/// target-height offset (m), the load-cell stiffness scale and the inclination offset (deg).
pub const PRIVILEGED_DIM: usize = 3;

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

/// The options of a [`PulseTask`]: the shared ones and the decision variables' bounds.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PulseOptions {
    /// The options both tasks share (default preset P1).
    pub task: TaskOptions,
    /// Bounds of the decision variables.
    pub bounds: ParamBounds,
}

impl PulseOptions {
    /// Checks every value; errors name the option.
    pub fn validate(&self) -> Result<()> {
        self.task.validate()?;
        let bad = |what: &str, message: String| Error::InvalidArgument {
            what: what.into(),
            message,
        };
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
        Ok(())
    }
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

/// The constant task: the planned setup, the bounds, and, when every episode strikes alike, the
/// trial at the start of M2 (before it, no decision variable has acted: the pulse of Eq. 14 runs
/// in M2, the lift of Eq. 25 in M3).
#[derive(Clone)]
pub struct PulseTask {
    setup: TaskSetup,
    bounds: ParamBounds,
    cached: Option<Arc<Trial>>,
}

impl std::fmt::Debug for PulseTask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PulseTask")
            .field("setup", &self.setup)
            .field("bounds", &self.bounds)
            .field("caches_m2_start", &self.cached.is_some())
            .finish()
    }
}

impl PulseTask {
    /// Plans the task from the embedded configs.
    pub fn new(options: PulseOptions) -> Result<Self> {
        Self::with_source(&ConfigSource::embedded(), options)
    }

    /// Plans the task from `source` (configs override the embedded defaults file by file).
    pub fn with_source(source: &ConfigSource, options: PulseOptions) -> Result<Self> {
        options.validate()?;
        let mut task = Self {
            setup: TaskSetup::new(source, options.task)?,
            bounds: options.bounds,
            cached: None,
        };
        if task.setup.is_fixed() && !task.setup.options().sensor_noise {
            task.cached = Some(Arc::new(task.simulate_to_m2(&task.new_episode(0))?));
        }
        Ok(task)
    }

    /// Whether strikes start from the cached trial at the start of M2 (every episode strikes
    /// alike: no randomization, no target range, no sensor noise) instead of from rest.
    pub fn caches_m2_start(&self) -> bool {
        self.cached.is_some()
    }

    /// The trial of episode `ep` with the base preset, run from rest to the first tick of M2.
    fn simulate_to_m2(&self, ep: &Episode) -> Result<Trial> {
        let exp = self.setup.episode_experiment(ep);
        let mut trial = Trial::new(
            exp.sim.clone(),
            &exp.plan,
            &exp.spec.variation,
            self.setup.base().clone(),
            ep.seed,
            false,
        )?;
        while trial.time() < exp.plan.timing.t_b && !trial.is_done() {
            trial.step(0.0)?;
        }
        Ok(trial)
    }

    /// The shared options.
    pub fn options(&self) -> &TaskOptions {
        self.setup.options()
    }

    /// The decision variables' bounds.
    pub fn bounds(&self) -> &ParamBounds {
        &self.bounds
    }

    /// The setup (options, planned experiment, base preset).
    pub fn setup(&self) -> &TaskSetup {
        &self.setup
    }

    /// The planned experiment.
    pub fn experiment(&self) -> &Experiment {
        self.setup.experiment()
    }

    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        OBS_DIM
            + if self.options().privileged_obs {
                PRIVILEGED_DIM
            } else {
                0
            }
    }

    /// Draws episode `seed` (deterministic: the same seed gives the same episode).
    pub fn new_episode(&self, seed: u64) -> Episode {
        self.setup.new_episode(seed)
    }

    /// The observation of `ep`: `q_t` (rad) and `qd_t` (rad/s) of joints 2, 4, 7, the target
    /// (N or N s), the planned tip velocity `v_t` (world, m/s and rad/s) and, with privileged
    /// entries, the height offset (m), the stiffness scale and the inclination offset (deg).
    pub fn observe(&self, ep: &Episode) -> Vec<f64> {
        let exp = self.setup.experiment();
        let plan = &exp.plan;
        let mut obs = Vec::with_capacity(self.obs_dim());
        obs.extend(OBS_JOINTS.iter().map(|&j| plan.q_t[j - 1]));
        obs.extend(OBS_JOINTS.iter().map(|&j| plan.qd_t[j - 1]));
        obs.push(ep.target);
        obs.extend_from_slice(&exp.spec.plan.v_t);
        if self.options().privileged_obs {
            obs.push(ep.height_offset_m);
            obs.push(ep.stiffness_scale);
            obs.push(ep.inclination_offset_deg);
        }
        obs
    }

    /// Points to draw episode `ep` at the planned impact posture `q_t` with the episode's load
    /// cell (see [`super::scene_points`]).
    pub fn render_points(&self, ep: &Episode) -> [[f64; 3]; 14] {
        let exp = self.setup.episode_experiment(ep);
        super::scene_points(&exp.sim, &exp.plan.q_t)
    }

    /// Starts episode `seed`: returns its state and observation.
    pub fn reset(&self, seed: u64) -> (Episode, Vec<f64>) {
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
        let b = &self.bounds;
        Ok(std::array::from_fn(|i| {
            let u = 0.5 * (action[i].clamp(-1.0, 1.0) + 1.0);
            b.lo[i] + u * (b.hi[i] - b.lo[i])
        }))
    }

    /// The controller parameters of `action`: the base preset with the five values replaced.
    pub fn params(&self, action: &[f64]) -> Result<ControllerParams> {
        let [alpha, gamma, t_margin, beta, zeta] = self.action_to_values(action)?;
        Ok(ControllerParams {
            name: format!("{}+action", self.setup.base().name),
            alpha,
            gamma,
            t_margin,
            beta,
            zeta,
            ..self.setup.base().clone()
        })
    }

    /// The planned face speed at impact of the task's plan, `|v_t|` (m/s): the speed a strike
    /// with no speed of its own is planned with.
    pub fn base_speed(&self) -> f64 {
        self.setup.experiment().spec.plan.face_speed()
    }

    /// Runs a strike in episode `ep` with the physical values `values` (alpha N m, gamma 1/s,
    /// t_margin s, beta N, zeta 1/s; finite, not clipped to the bounds but checked as a preset
    /// is) and, with `speed_m_s`, the strike replanned at that face speed
    /// ([`Experiment::for_preset`]; from rest: the approach differs), and scores it. Without a
    /// speed (or at the plan's own) a fixed task starts from the cached M2 trial, as
    /// [`Self::step`]. The learning environments that choose the strike speed
    /// (`FR3HammerPulse-v2`) strike through this.
    pub fn strike(
        &self,
        ep: &Episode,
        values: &[f64; ACTION_DIM],
        speed_m_s: Option<f64>,
    ) -> Result<PulseStep> {
        let params = self.preset(values, speed_m_s)?;
        self.run(ep, params)
    }

    /// The controller of physical `values` and `speed_m_s` as [`Self::strike`] runs it: the
    /// base preset with the five values (and the speed, unless it is the plan's own) replaced.
    pub fn preset(
        &self,
        values: &[f64; ACTION_DIM],
        speed_m_s: Option<f64>,
    ) -> Result<ControllerParams> {
        check_finite("values", values)?;
        let [alpha, gamma, t_margin, beta, zeta] = *values;
        for (name, v) in [
            ("alpha", alpha),
            ("gamma", gamma),
            ("beta", beta),
            ("zeta", zeta),
        ] {
            if v < 0.0 {
                return Err(Error::InvalidArgument {
                    what: name.into(),
                    message: format!("expected a value >= 0, found {v}"),
                });
            }
        }
        if alpha > 0.0 && gamma <= 0.0 {
            return Err(Error::InvalidArgument {
                what: "gamma".into(),
                message: format!("expected gamma > 0 with a pulse (alpha {alpha}), found {gamma}"),
            });
        }
        if let Some(v) = speed_m_s {
            if !(v.is_finite() && v > 0.0 && v <= 2.0) {
                return Err(Error::InvalidArgument {
                    what: "speed_m_s".into(),
                    message: format!("expected a face speed in (0, 2] m/s, found {v}"),
                });
            }
        }
        let speed = speed_m_s.filter(|&v| v != self.base_speed());
        Ok(ControllerParams {
            name: format!("{}+action", self.setup.base().name),
            alpha,
            gamma,
            t_margin,
            beta,
            zeta,
            speed,
            ..self.setup.base().clone()
        })
    }

    /// Runs the strike of `action` in episode `ep` (a trial of [`Experiment::run_trial`] with
    /// the episode's load cell) and scores it. No panics: bad input is an [`Error`].
    pub fn step(&self, ep: &Episode, action: &[f64]) -> Result<PulseStep> {
        let params = self.params(action)?;
        self.run(ep, params)
    }

    fn run(&self, ep: &Episode, params: ControllerParams) -> Result<PulseStep> {
        let exp = self.setup.episode_experiment(ep);
        let cached = self.cached.as_ref().filter(|_| params.speed.is_none());
        let trial = match cached {
            // Bit-identical to a trial from rest (a test): nothing before M2 differs.
            Some(c) => {
                let mut t = Trial::clone(c);
                t.set_params(params.clone())?;
                while !t.is_done() {
                    t.step(0.0)?;
                }
                t.finish()
            }
            None => exp.for_preset(&params)?.run_trial(
                &params,
                0,
                ep.seed,
                &Variant::nominal(),
                false,
            )?,
        };
        let metrics = PulseMetrics {
            peak_tau_nm: trial.metrics.peak_tau_nm,
            peak_force_n: trial.metrics.peak_force_n,
            impulse_ns: trial.impulse_ns,
            contact_time_s: trial.metrics.contact_time_s,
            t_switch_s: trial.t_switch,
        };
        let reward = self.setup.final_terms(
            &metrics.peak_tau_nm,
            metrics.peak_force_n,
            metrics.impulse_ns,
            ep,
            0.0,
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
