//! The options both tasks share ([`TaskOptions`]), the per-episode draw ([`Episode`]) and the
//! planned setup they run in ([`TaskSetup`]).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::config::ConfigSource;
use crate::controller::ControllerParams;
use crate::error::{Error, Result, check_finite};
use crate::experiment::Experiment;
use crate::model::DOF;

use super::reward::{RewardTerms, RewardWeights};

/// What the task's target is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum TargetKind {
    /// The peak load-cell force (N).
    Force,
    /// The delivered impulse: the load-cell impulse over 5 ms from the first contact tick (N s).
    Impulse,
}

impl TargetKind {
    /// The unit of the target ("N" or "N s").
    pub fn unit(self) -> &'static str {
        match self {
            TargetKind::Force => "N",
            TargetKind::Impulse => "N s",
        }
    }
}

/// The largest half-width of the plate height offset [`Randomization::height_offset_m`] (m).
///
/// The planned strike makes a sensible contact (a peak force within 20 % of the planned plate's,
/// in every experiment and on both models) from about 150 mm below the planned plate to
/// 80 mm above it; 200 mm below it misses the plate (0 N) and 100 mm above it the hammer starts
/// in the plate (readings of 1e4-4e5 N). Half of 100 mm leaves a margin on both sides
/// (`env/tests/issue_14_height_offset.rs`).
pub const MAX_HEIGHT_OFFSET_M: f64 = 0.05;

/// Per-episode randomization ranges (used with [`TaskOptions::randomize`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Randomization {
    /// Half-width of the uniform offset of the actual load-cell height against the planned one
    /// (m, world z; default 0.002, at most [`MAX_HEIGHT_OFFSET_M`]).
    pub height_offset_m: f64,
    /// Range of the uniform scale of the load-cell spring stiffness (default [0.8, 1.25]); the
    /// damping is scaled by its square root (the damping ratio is kept).
    pub stiffness_scale: [f64; 2],
    /// Half-width of the uniform offset of the actual plate inclination against the planned one
    /// (deg, about the experiment's inclination axis; default 2).
    pub inclination_deg: f64,
}

impl Default for Randomization {
    fn default() -> Self {
        Self {
            height_offset_m: 0.002,
            stiffness_scale: [0.8, 1.25],
            inclination_deg: 2.0,
        }
    }
}

/// The options both tasks share.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskOptions {
    /// Experiment whose plan, timing, target pose and sensor noise are used (default "exp2").
    pub experiment: String,
    /// Controller preset the controller's parameters come from.
    pub preset: String,
    /// What the target is (default the peak force).
    pub target_kind: TargetKind,
    /// The target (N for a force, N s for an impulse; default 1200 N).
    pub target: f64,
    /// If set, the target of each episode is drawn uniformly from this range instead (same
    /// unit; default None).
    pub target_range: Option<[f64; 2]>,
    /// Strike speed: the planned tip speed at impact (m/s), along the experiment's planned
    /// direction; None keeps the experiment's (exp2: 0.65 m/s).
    pub strike_speed_m_s: Option<f64>,
    /// The reward's weights and counted joints.
    pub reward: RewardWeights,
    /// Randomize the load-cell height, inclination and stiffness per episode (default false).
    pub randomize: bool,
    /// Ranges of the randomization.
    pub randomization: Randomization,
    /// Sensor noise on the measured q and qd, as the experiment file (default false).
    pub sensor_noise: bool,
    /// Append privileged entries (the episode's load cell, the true contact force) to the
    /// observation (default false).
    pub privileged_obs: bool,
    /// Strike as the environments registered before 2026-12-18 did: a strike replanned at its
    /// own speed met the planned plate, the episode's drawn height and tilt lost
    /// ([`Experiment::replan_resets_plate`]; default false).
    pub replan_resets_plate: bool,
}

impl Default for TaskOptions {
    fn default() -> Self {
        Self {
            experiment: "exp2".into(),
            preset: "P1".into(),
            target_kind: TargetKind::Force,
            target: 1200.0,
            target_range: None,
            strike_speed_m_s: None,
            reward: RewardWeights::default(),
            randomize: false,
            randomization: Randomization::default(),
            sensor_noise: false,
            privileged_obs: false,
            replan_resets_plate: false,
        }
    }
}

fn bad(what: &str, message: String) -> Error {
    Error::InvalidArgument {
        what: what.into(),
        message,
    }
}

impl TaskOptions {
    /// The option name of the target ("target_force_n" or "target_impulse_ns").
    fn target_name(&self) -> &'static str {
        match self.target_kind {
            TargetKind::Force => "target_force_n",
            TargetKind::Impulse => "target_impulse_ns",
        }
    }

    /// Checks every value; errors name the option.
    pub fn validate(&self) -> Result<()> {
        let unit = self.target_kind.unit();
        if !(self.target.is_finite() && self.target > 0.0) {
            return Err(bad(
                self.target_name(),
                format!("expected a positive value in {unit}, found {}", self.target),
            ));
        }
        if let Some([f0, f1]) = self.target_range {
            if !(f0.is_finite() && f1.is_finite() && 0.0 < f0 && f0 <= f1) {
                let name = match self.target_kind {
                    TargetKind::Force => "target_force_range_n",
                    TargetKind::Impulse => "target_impulse_range_ns",
                };
                return Err(bad(
                    name,
                    format!("expected 0 < lo <= hi in {unit}, found [{f0}, {f1}]"),
                ));
            }
        }
        if let Some(v) = self.strike_speed_m_s {
            if !(v.is_finite() && v > 0.0 && v <= 2.0) {
                return Err(bad(
                    "strike_speed_m_s",
                    format!("expected a speed in (0, 2] m/s, found {v}"),
                ));
            }
        }
        self.reward.validate()?;
        let r = &self.randomization;
        check_finite("randomization.height_offset_m", &[r.height_offset_m])?;
        check_finite("randomization.stiffness_scale", &r.stiffness_scale)?;
        check_finite("randomization.inclination_deg", &[r.inclination_deg])?;
        if !(0.0..=MAX_HEIGHT_OFFSET_M).contains(&r.height_offset_m) {
            return Err(bad(
                "randomization.height_offset_m",
                format!(
                    "expected a half-width in [0, {MAX_HEIGHT_OFFSET_M}] m (a plate offset the \
                     planned strike still reaches), found {}",
                    r.height_offset_m
                ),
            ));
        }
        if !(0.0..=30.0).contains(&r.inclination_deg) {
            return Err(bad(
                "randomization.inclination_deg",
                format!(
                    "expected a half-width in [0, 30] deg, found {}",
                    r.inclination_deg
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

/// The per-episode state: what [`TaskSetup::new_episode`] drew.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Episode {
    /// The episode's seed (also seeds the sensor noise of the strike).
    pub seed: u64,
    /// Actual load-cell height minus the planned one (m, world z).
    pub height_offset_m: f64,
    /// Scale of the load-cell spring stiffness.
    pub stiffness_scale: f64,
    /// Actual plate inclination minus the planned one (deg, about the experiment's axis).
    pub inclination_offset_deg: f64,
    /// The target (N or N s, [`TaskOptions::target_kind`]).
    pub target: f64,
}

/// The constant setup of a task: the options, the planned experiment and the base preset.
#[derive(Clone, Debug)]
pub struct TaskSetup {
    options: TaskOptions,
    experiment: Experiment,
    base: ControllerParams,
}

impl TaskSetup {
    /// Plans the setup from `source` (configs override the embedded defaults file by file).
    pub fn new(source: &ConfigSource, options: TaskOptions) -> Result<Self> {
        options.validate()?;
        let mut experiment = Experiment::load(source, &options.experiment)?;
        if let Some(speed) = options.strike_speed_m_s {
            let norm = experiment.spec.plan.face_speed();
            if norm <= 0.0 {
                return Err(bad(
                    "strike_speed_m_s",
                    "the experiment plans no linear tip velocity to scale".into(),
                ));
            }
            let mut spec = experiment.spec.clone();
            for x in &mut spec.plan.v_t[..3] {
                *x *= speed / norm;
            }
            let presets = crate::controller::load_presets(source)?;
            let mut sim = crate::sim::SimConfig::load(source)?;
            if let Some(t) = spec.transmission {
                sim.sim.joints.transmission = t;
            }
            experiment = Experiment::build(
                experiment.name.clone(),
                experiment.file.clone(),
                spec,
                sim,
                &presets,
            )?;
        }
        let presets = crate::controller::load_presets(source)?;
        let base = presets.get(&options.preset).cloned().ok_or_else(|| {
            bad(
                "preset",
                format!(
                    "expected a preset of controllers.toml ({:?}), found {:?}",
                    presets.keys().collect::<Vec<_>>(),
                    options.preset
                ),
            )
        })?;
        Ok(Self {
            options,
            experiment,
            base,
        })
    }

    /// The options.
    pub fn options(&self) -> &TaskOptions {
        &self.options
    }

    /// The planned experiment.
    pub fn experiment(&self) -> &Experiment {
        &self.experiment
    }

    /// The base preset.
    pub fn base(&self) -> &ControllerParams {
        &self.base
    }

    /// Whether episodes differ only in their seed's sensor noise or not at all: nothing about
    /// the load cell or the target is drawn.
    pub fn is_fixed(&self) -> bool {
        !self.options.randomize && self.options.target_range.is_none()
    }

    /// Draws episode `seed` (deterministic: the same seed gives the same episode).
    pub fn new_episode(&self, seed: u64) -> Episode {
        let (mut height_offset_m, mut stiffness_scale, mut inclination_offset_deg) =
            (0.0, 1.0, 0.0);
        if self.options.randomize {
            // A stream of its own, apart from the strike's sensor noise (seeded by `seed`).
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5155_4c53_4554_4153);
            let r = &self.options.randomization;
            let u: f64 = rng.random();
            height_offset_m = r.height_offset_m * (2.0 * u - 1.0);
            let u: f64 = rng.random();
            stiffness_scale =
                r.stiffness_scale[0] + u * (r.stiffness_scale[1] - r.stiffness_scale[0]);
            let u: f64 = rng.random();
            inclination_offset_deg = r.inclination_deg * (2.0 * u - 1.0);
        }
        let target = match self.options.target_range {
            // A stream of its own too: the same seed gives the same load cell with and without
            // a target range.
            Some([f0, f1]) => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5441_5247_4554_464e);
                let u: f64 = rng.random();
                f0 + u * (f1 - f0)
            }
            None => self.options.target,
        };
        Episode {
            seed,
            height_offset_m,
            stiffness_scale,
            inclination_offset_deg,
            target,
        }
    }

    /// The experiment as episode `ep` runs it: the actual load cell of the episode (the plan is
    /// unchanged: the robot does not know it), sensor noise as the options say, no further
    /// load-cell position error (the task draws the load cell itself).
    pub fn episode_experiment(&self, ep: &Episode) -> Experiment {
        let mut exp = self.experiment.clone();
        let var = &mut exp.spec.variation;
        var.target_error_m = 0.0;
        if !self.options.sensor_noise {
            var.q_noise_rad = 0.0;
            var.qd_noise_rad_s = 0.0;
        }
        let lc = &mut exp.sim.loadcell;
        lc.pose.surface_center[2] += ep.height_offset_m;
        lc.pose.inclination_deg += ep.inclination_offset_deg;
        lc.spring.stiffness *= ep.stiffness_scale;
        lc.spring.damping *= ep.stiffness_scale.sqrt();
        exp.replan_resets_plate = self.options.replan_resets_plate;
        exp
    }

    /// The FR3 torque limits (N m), the reward's scales.
    pub fn tau_max(&self) -> [f64; DOF] {
        let t = self.experiment.sim.robot.tau_max();
        std::array::from_fn(|i| t[i])
    }

    /// The reward of a finished strike with the peaks `peak_tau` (N m), the peak force (N) and
    /// the delivered impulse (N s) in episode `ep`, the target term free within a relative
    /// `band` (0: none; [`RewardWeights::terms`]).
    pub fn final_terms(
        &self,
        peak_tau: &[f64; DOF],
        peak_force_n: f64,
        impulse_ns: f64,
        ep: &Episode,
        band: f64,
    ) -> RewardTerms {
        let achieved = match self.options.target_kind {
            TargetKind::Force => peak_force_n,
            TargetKind::Impulse => impulse_ns,
        };
        self.options
            .reward
            .terms(peak_tau, &self.tau_max(), achieved, ep.target, band)
    }
}
