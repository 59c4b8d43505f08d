//! The paper's experiments (Section IV): a comparison of controller presets over seeded trials,
//! with the metrics, `summary.json`, per-trial traces, the figures (Fig. 5-7) and the ablations.
//!
//! An experiment file (`configs/experiments/expN.toml`) fixes the timing, the target pose (the
//! hammer face on the load cell), the strike velocity, the compared presets and the trial-to-trial
//! variation. Trial `k` of every controller uses the seed `seed + k` (common random numbers: the
//! same load-cell position error and sensor-noise sequence for each controller of a comparison).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::config::{Check, ConfigSource};
use crate::controller::{
    ControllerParams, IkOptions, Mode, Plan, TaskRow, Timing, face_orientation, load_presets,
    solve_ik, strike_velocity,
};
use crate::error::{Error, Result};
use crate::gearbox::{GearboxSet, Transmission};
use crate::model::{DOF, JointVec};
use crate::plot::{Figure, Panel, Series};
use crate::sim::{SimConfig, TickOutput};
use crate::sim_params::TransmissionModel;
use crate::strike::StrikeMetrics;
use crate::trace::{write_atomic, write_json};
use crate::trial::Trial;

/// `[plan]` of an experiment file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlanToml {
    /// Defaults of the joints the IK holds, and its initial guess (rad).
    pub q_default: [f64; DOF],
    /// 1-based joints the IK solves for.
    pub ik_joints: Vec<usize>,
    /// 1-based joints moving in M2 (Eq. 7); the others are locked, joint 7 always.
    pub strike_joints: Vec<usize>,
    /// Desired hammer-tip velocity `v_t` at impact (world `[vx vy vz wx wy wz]`, m/s, rad/s).
    pub v_t: [f64; 6],
    /// Enforced rows of `v_t` (Eq. 7: all but `wy`).
    pub task_rows: Vec<TaskRow>,
    /// Handle direction on a horizontal plate (world), tilted with the plate.
    pub handle: [f64; 3],
}

impl PlanToml {
    /// The planned face speed at impact, `|v_t|` of its linear part (m/s).
    pub fn face_speed(&self) -> f64 {
        let v = &self.v_t;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

/// `[target]`: the load cell's planned top-surface pose; the face center goes there at `T_h`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TargetToml {
    /// Planned center of the plate's top surface (m, world).
    pub surface_center: [f64; 3],
    /// Inclination of the plate (deg) about `inclination_axis`.
    pub inclination_deg: f64,
    /// World axis of the inclination.
    pub inclination_axis: [f64; 3],
    /// Face center offset from the surface along its normal at impact (m).
    pub standoff: f64,
}

/// `[variation]`: seeded trial-to-trial variation.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Variation {
    /// Standard deviation of the noise on the measured `q` (rad).
    pub q_noise_rad: f64,
    /// Standard deviation of the noise on the measured `qd` (rad/s).
    pub qd_noise_rad_s: f64,
    /// Standard deviation, per world axis, of the actual load-cell position against the planned
    /// one (m).
    pub target_error_m: f64,
}

/// An experiment file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExperimentToml {
    /// One line for the table's header.
    pub description: String,
    /// Presets compared (names in `controllers.toml`); the first is the reference.
    pub controllers: Vec<String>,
    /// Trials per controller.
    pub trials: usize,
    /// Base seed.
    pub seed: u64,
    /// The planned times.
    pub timing: Timing,
    /// The planning inputs.
    pub plan: PlanToml,
    /// The target.
    pub target: TargetToml,
    /// The variation.
    pub variation: Variation,
    /// Joint transmission for this experiment, overriding `sim.toml` (`"gearbox"` or `"rigid"`;
    /// absent: as `sim.toml`). The paper's measured torque is the torque sensor's, so the
    /// experiment files ask for the geared joints: with rigid joints `tau_J` is the command.
    #[serde(default, skip_serializing)]
    pub transmission: Option<TransmissionModel>,
}

/// A change of the model for an ablation.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Variant {
    /// Name in tables.
    pub name: String,
    /// All gears frictionless (`mu = 0`).
    pub frictionless: bool,
    /// Joint 7's gear locked (motor side fixed; only the sensor spring is compliant). Only joint
    /// 7: locking every gear would freeze the strike.
    pub lock_gear_7: bool,
    /// The torque interface's rate limiter off.
    pub rate_limiter_off: bool,
    /// The pulse term set to zero from the M3 switch on.
    pub pulse_cut_at_switch: bool,
    /// Diagnostic: move the pulse peak this much later (s; `T_margin` reduced by it), e.g. by the
    /// measured delay of the contact after `T_h`, so that it peaks `T_margin` before the actual
    /// contact. Zero: as planned.
    pub pulse_delay_s: f64,
}

impl Variant {
    /// The model as configured.
    pub fn nominal() -> Self {
        Self {
            name: "nominal".into(),
            ..Default::default()
        }
    }

    /// The ablations of `hammer experiment --ablate`, nominal first.
    pub fn ablations() -> Vec<Self> {
        vec![
            Self::nominal(),
            Self {
                name: "frictionless gear".into(),
                frictionless: true,
                ..Default::default()
            },
            Self {
                name: "joint-7 gear locked".into(),
                lock_gear_7: true,
                ..Default::default()
            },
            Self {
                name: "rate limiter off".into(),
                rate_limiter_off: true,
                ..Default::default()
            },
            Self {
                name: "pulse cut at contact".into(),
                pulse_cut_at_switch: true,
                ..Default::default()
            },
        ]
    }
}

/// One row of a trial's trace.
#[derive(Clone, Copy, Debug)]
pub struct ExpRow {
    /// Tick start (s).
    pub t: f64,
    /// Mode during the tick.
    pub mode: Mode,
    /// True joint positions at the tick start (rad).
    pub q: JointVec,
    /// True joint velocities at the tick start (rad/s).
    pub qd: JointVec,
    /// The controller's command before the torque interface (N m).
    pub tau_d: JointVec,
    /// Its Eq. (25) lifting term (N m; zero outside M3: [`ControllerState::lift`]).
    ///
    /// [`ControllerState::lift`]: crate::controller::ControllerState::lift
    pub lift: JointVec,
    /// What the tick produced.
    pub out: TickOutput,
}

/// The result of one trial.
#[derive(Clone, Debug)]
pub struct TrialResult {
    /// Figures; `peak_tau_nm` over M2 and M3 of `|tau_J - g(q)|`.
    pub metrics: StrikeMetrics,
    /// Peak `|tau_ext_hat|` per joint over M2 and M3 (N m).
    pub peak_tau_ext_nm: [f64; DOF],
    /// Peak `|tau_J - g(q)|` per joint over the [`REACTION_WINDOW_S`] from the first contact
    /// tick (N m): the reaction to the impact, without the strike's tracking torques of M2 and
    /// most of M3's return (zero if there was no contact).
    pub peak_tau_reaction_nm: [f64; DOF],
    /// The M2 -> M3 switch time (s).
    pub t_switch: Option<f64>,
    /// Delivered impulse: the load-cell impulse over [`IMPULSE_WINDOW_S`] from the first contact
    /// tick (N s). (The plate rings at about 1 kHz, so the strike module's "first pulse", which
    /// ends at the first tick-end reading below 0.5 N, varies erratically between trials.)
    pub impulse_ns: f64,
    /// The actual load-cell position error of this trial (m, world).
    pub target_error: [f64; 3],
    /// The trace (empty unless requested).
    pub rows: Vec<ExpRow>,
}

/// Window of the delivered impulse after the first contact tick (s).
pub const IMPULSE_WINDOW_S: f64 = 0.005;

/// Window of the reaction peaks ([`TrialResult::peak_tau_reaction_nm`]) after the first contact
/// tick (s): the impact, the hammer's rebound and the first lift, as in the paper's figures'
/// post-impact part, before Eq. (25)'s ramped return to `q_ini` carries most of the command.
pub const REACTION_WINDOW_S: f64 = 0.05;

/// A loaded experiment: constant setup, plan and presets.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Its name (e.g. "exp2").
    pub name: String,
    /// Where it came from.
    pub file: PathBuf,
    /// The file's content.
    pub spec: ExperimentToml,
    /// The simulator setup with the load cell at the planned pose.
    pub sim: SimConfig,
    /// The plan (shared by the presets).
    pub plan: Plan,
    /// The compared presets, in the file's order.
    pub presets: Vec<ControllerParams>,
}

impl Experiment {
    /// Loads experiment `name` ("exp2": `experiments/exp2.toml` of `source`; or a path to a
    /// `.toml` file) with the other configs from `source`, and plans it.
    pub fn load(source: &ConfigSource, name: &str) -> Result<Self> {
        let (file, text) = Self::read_spec(source, name)?;
        let spec: ExperimentToml = crate::config::parse(&file, &text)?;
        let stem = Path::new(name)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(name)
            .to_string();
        let sim = SimConfig::load(source)?;
        let presets = load_presets(source)?;
        let c = Check { file: &file };
        // The file's own plan that cannot be made names the file and the tables it comes from
        // (a replanning for another speed keeps its error).
        let wrap = |e: Error| match e {
            Error::Infeasible(m) => c.fail(
                "[plan] and [target]",
                format!("expected a strike that can be planned, found: {m}"),
            ),
            Error::InvalidArgument { what, message } => c.fail(
                "[plan] and [target]",
                format!("expected a strike that can be planned, found: {what}: {message}"),
            ),
            e => e,
        };
        Self::build(stem, file.clone(), spec, sim, &presets).map_err(wrap)
    }

    /// The text of experiment `name` and its label: a path (it holds a path separator or ends
    /// in `.toml`) is read as the file itself, never joined to `experiments/`; a bare name
    /// (letters, digits, `_`, `-`) is `experiments/NAME.toml` of `source`.
    fn read_spec(source: &ConfigSource, name: &str) -> Result<(PathBuf, String)> {
        let bare = "exp1, exp2, exp3 or another experiments/NAME.toml of --config";
        if name.ends_with(".toml") || name.contains('/') || name.contains('\\') {
            let p = PathBuf::from(name);
            if !p.is_file() {
                return Err(Error::InvalidArgument {
                    what: "experiment".into(),
                    message: format!(
                        "{name:?}: no such file; expected a path to an experiment .toml file, or a bare name ({bare})"
                    ),
                });
            }
            let t = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
            return Ok((p, t));
        }
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(Error::InvalidArgument {
                what: "experiment".into(),
                message: format!(
                    "expected a bare name ({bare}: letters, digits, '_', '-') or a path to a .toml file, found {name:?}"
                ),
            });
        }
        source
            .read(&format!("experiments/{name}.toml"))
            .map_err(|e| match e {
                Error::Config { .. } => Error::InvalidArgument {
                    what: "experiment".into(),
                    message: format!("no experiment {name:?}; expected {bare}"),
                },
                e => e,
            })
    }

    /// Plans `spec` on `sim` (its load-cell pose replaced by the target) with presets from
    /// `presets`.
    pub fn build(
        name: String,
        file: PathBuf,
        spec: ExperimentToml,
        mut sim: SimConfig,
        presets: &std::collections::BTreeMap<String, ControllerParams>,
    ) -> Result<Self> {
        let c = Check { file: &file };
        if spec.trials == 0 {
            return Err(c.fail("trials", "expected at least one trial"));
        }
        if spec.controllers.is_empty() {
            return Err(c.fail("controllers", "expected at least one preset name"));
        }
        let mut chosen = Vec::new();
        for (i, n) in spec.controllers.iter().enumerate() {
            let p = presets.get(n).ok_or_else(|| {
                c.fail(
                    &format!("controllers[{i}]"),
                    format!(
                        "no preset {n:?} in controllers.toml (have {:?})",
                        presets.keys().collect::<Vec<_>>()
                    ),
                )
            })?;
            chosen.push(p.clone());
        }
        let tm = &spec.timing;
        c.finite("timing", &[tm.t_p, tm.t_b, tm.t_s, tm.t_h, tm.t_l])?;
        spec.timing.check().map_err(|m| c.fail("timing", m))?;
        c.within(
            "timing.t_l",
            tm.t_l,
            (0.0, crate::strike::MAX_EPISODE_S),
            true,
            "s",
        )?;
        let v = &spec.variation;
        c.non_negative("variation.q_noise_rad", v.q_noise_rad, "rad")?;
        c.non_negative("variation.qd_noise_rad_s", v.qd_noise_rad_s, "rad/s")?;
        c.non_negative("variation.target_error_m", v.target_error_m, "m")?;
        // Plausible trial variation (the paper's: 2e-5 rad, 1e-3 rad/s, 1 mm): noise of 1e300
        // rad once diverged half a second into the trial.
        c.within(
            "variation.q_noise_rad",
            v.q_noise_rad,
            (0.0, 0.1),
            false,
            "rad",
        )?;
        c.within(
            "variation.qd_noise_rad_s",
            v.qd_noise_rad_s,
            (0.0, 1.0),
            false,
            "rad/s",
        )?;
        c.within(
            "variation.target_error_m",
            v.target_error_m,
            (0.0, 1.0),
            false,
            "m",
        )?;
        c.finite("target.surface_center", &spec.target.surface_center)?;
        c.finite("plan.v_t", &spec.plan.v_t)?;
        // Every other number the plan reads: a NaN would reach the IK and the SVD of the strike
        // velocity (which panicked on it) instead of being named here.
        c.finite("plan.q_default", &spec.plan.q_default)?;
        c.finite("plan.handle", &spec.plan.handle)?;
        c.finite("target.inclination_deg", &[spec.target.inclination_deg])?;
        c.finite("target.inclination_axis", &spec.target.inclination_axis)?;
        c.finite("target.standoff", &[spec.target.standoff])?;
        if Vector3::from(spec.target.inclination_axis).norm() < 1e-9 {
            return Err(c.fail("target.inclination_axis", "expected a non-zero axis"));
        }
        for (key, js) in [
            ("plan.ik_joints", &spec.plan.ik_joints),
            ("plan.strike_joints", &spec.plan.strike_joints),
        ] {
            if js.is_empty() || js.iter().any(|&j| j == 0 || j > DOF) {
                return Err(c.fail(
                    key,
                    format!("expected joint numbers in 1..=7, found {js:?}"),
                ));
            }
        }
        if let Some(t) = spec.transmission {
            sim.sim.joints.transmission = t;
        }
        let plan = Self::plan(&spec, &mut sim)?;
        Ok(Self {
            name,
            file,
            spec,
            sim,
            plan,
            presets: chosen,
        })
    }

    /// The plan of `spec` on `sim` (whose load cell it moves to the target).
    fn plan(spec: &ExperimentToml, sim: &mut SimConfig) -> Result<Plan> {
        // The load cell of the simulation sits at the planned target.
        let t = &spec.target;
        sim.loadcell.pose.surface_center = t.surface_center;
        sim.loadcell.pose.inclination_deg = t.inclination_deg;
        sim.loadcell.pose.inclination_axis = t.inclination_axis;
        let surface = sim.loadcell.surface_pose();
        let normal = sim.loadcell.normal();
        let p_target = surface.translation.vector + normal * t.standoff;
        let rot = UnitQuaternion::from_axis_angle(
            &Unit::new_normalize(Vector3::from(t.inclination_axis)),
            t.inclination_deg.to_radians(),
        );
        let handle = rot * Vector3::from(spec.plan.handle);
        let r_target = face_orientation(&normal, &handle)?;
        let q_default = JointVec::from_column_slice(&spec.plan.q_default);
        let ik = IkOptions {
            joints: spec.plan.ik_joints.clone(),
            ..Default::default()
        };
        let q_t = solve_ik(
            &sim.robot,
            &sim.hammer,
            &q_default,
            &p_target,
            &r_target,
            &ik,
        )?;
        let qd_t = strike_velocity(
            &sim.robot,
            &sim.hammer,
            &q_t,
            &spec.plan.v_t,
            &spec.plan.task_rows,
            &spec.plan.strike_joints,
        )?;
        let plan = Plan::new(spec.timing, q_t, qd_t)?;
        if let Some(m) = sim.robot.position_limit_violation(&plan.q_ini) {
            return Err(Error::Infeasible(format!(
                "the initial posture q_ini leaves the limits: {m}"
            )));
        }
        Ok(plan)
    }

    /// The experiment as preset `params` runs it: itself, or, if the preset sets its own strike
    /// speed ([`ControllerParams::speed`]), replanned with `v_t` scaled to that face speed.
    pub fn for_preset(&self, params: &ControllerParams) -> Result<std::borrow::Cow<'_, Self>> {
        let Some(speed) = params.speed else {
            return Ok(std::borrow::Cow::Borrowed(self));
        };
        let base = self.spec.plan.face_speed();
        if !(speed > 0.0 && speed.is_finite() && base > 0.0) {
            return Err(Error::InvalidArgument {
                what: format!("{}.speed", params.name),
                message: format!(
                    "expected a positive speed in m/s and a moving plan, found {speed} (plan {base} m/s)"
                ),
            });
        }
        if speed == base {
            return Ok(std::borrow::Cow::Borrowed(self));
        }
        let mut spec = self.spec.clone();
        for x in &mut spec.plan.v_t {
            *x *= speed / base;
        }
        let presets = self
            .presets
            .iter()
            .map(|p| (p.name.clone(), p.clone()))
            .collect();
        let mut e = Self::build(
            self.name.clone(),
            self.file.clone(),
            spec,
            self.sim.clone(),
            &presets,
        )?;
        e.presets.clone_from(&self.presets);
        Ok(std::borrow::Cow::Owned(e))
    }

    /// The ablations of `hammer experiment --ablate` after the nominal comparison `nominal`:
    /// each of [`Variant::ablations`] but the nominal, the pulse delayed by the first preset's
    /// mean contact delay after `T_h` (the contact comes later than planned: the PD lags), and,
    /// with two presets or more, the first struck at the last one's force
    /// ([`Self::at_matched_force`], within 0.5 %). Returns the runs, `nominal` first, for
    /// [`ablation_table`]; `progress(label, done, total)` reports on each run.
    pub fn ablate(
        &self,
        seed: u64,
        nominal: Comparison,
        progress: &mut dyn FnMut(&str, usize, usize),
    ) -> Result<Vec<Comparison>> {
        let delay_ms = nominal.stats().first().map_or(0.0, |s| s.1.contact_ms);
        let mut variants = Variant::ablations();
        if delay_ms.is_finite() {
            variants.push(Variant {
                name: format!("pulse delayed {delay_ms:+.1} ms"),
                pulse_delay_s: delay_ms * 1e-3,
                ..Variant::nominal()
            });
        }
        let mut runs = vec![nominal];
        for v in variants.into_iter().skip(1) {
            let label = v.name.clone();
            runs.push(self.run(seed, &v, false, &mut |d, t| progress(&label, d, t))?);
        }
        if self.presets.len() > 1 {
            let matched = self
                .at_matched_force(seed, &runs[0], 0.005, &mut |d, t| progress("matched", d, t))?;
            runs.push(matched);
        }
        Ok(runs)
    }

    /// The first preset struck at the speed where it delivers the last preset's mean peak force
    /// (within `tolerance`, relative; up to four proportional corrections of the speed, the peak
    /// force growing nearly linearly with it), beside the last preset, on the same seeded
    /// trials: the compared preset's effect at equal force, and the first preset's from the
    /// softer (or harder) hit alone. `nominal` is this experiment's nominal comparison; the
    /// result's variant is named with the speed found.
    pub fn at_matched_force(
        &self,
        seed: u64,
        nominal: &Comparison,
        tolerance: f64,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Comparison> {
        let stats = nominal.stats();
        let (Some((_, first)), Some((_, last))) = (stats.first(), stats.last()) else {
            return Err(Error::InvalidArgument {
                what: "at_matched_force".into(),
                message: "expected a comparison with presets".into(),
            });
        };
        let (reference, compared) = (&self.presets[0], &self.presets[self.presets.len() - 1]);
        let (target, mut force) = (last.force.0, first.force.0);
        let mut speed = reference.speed.unwrap_or(self.spec.plan.face_speed());
        let mut exp = self.clone();
        let mut run = nominal.clone();
        for _ in 0..4 {
            if (force / target - 1.0).abs() <= tolerance {
                break;
            }
            speed *= target / force;
            let mut slow = reference.clone();
            slow.speed = Some(speed);
            exp.presets = vec![slow, compared.clone()];
            run = exp.run(seed, &Variant::nominal(), false, progress)?;
            force = run.stats()[0].1.force.0;
        }
        run.variant.name = format!(
            "{} at {}'s force ({speed:.3} m/s)",
            reference.name, compared.name
        );
        Ok(run)
    }

    /// Runs trial `trial` of `params` under `variant` with base seed `seed`; keeps the trace if
    /// `keep_trace`. The plan is this experiment's: see [`Self::for_preset`] for a preset with
    /// its own strike speed.
    pub fn run_trial(
        &self,
        params: &ControllerParams,
        trial: usize,
        seed: u64,
        variant: &Variant,
        keep_trace: bool,
    ) -> Result<TrialResult> {
        let mut t = Trial::new(self, params, trial, seed, variant, keep_trace)?;
        while !t.is_done() {
            t.step(0.0)?;
        }
        Ok(t.finish())
    }

    /// The experiment with other controllers: its presets replaced by `names` in that order
    /// (each the experiment's own or one of `source`'s `controllers.toml`; empty: kept), then
    /// every preset of each file of `files` (a `controllers.toml`-style file, e.g. a tuned or
    /// learned pulse) added, replacing a preset of the same name. The first is the baseline of
    /// the comparison's relative changes.
    pub fn with_presets(
        mut self,
        source: &ConfigSource,
        names: &[String],
        files: &[PathBuf],
    ) -> Result<Self> {
        if !names.is_empty() {
            let library = crate::controller::load_presets(source)?;
            let mut kept = Vec::with_capacity(names.len());
            for name in names {
                let p = self
                    .presets
                    .iter()
                    .find(|q| &q.name == name)
                    .or_else(|| library.get(name))
                    .ok_or_else(|| Error::InvalidArgument {
                        what: "presets".into(),
                        message: format!(
                            "expected presets of controllers.toml ({}), found {name:?}",
                            library.keys().cloned().collect::<Vec<_>>().join(", ")
                        ),
                    })?;
                kept.push(p.clone());
            }
            self.presets = kept;
        }
        for file in files {
            let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
            for (name, p) in crate::controller::parse_presets(file, &text)? {
                match self.presets.iter_mut().find(|q| q.name == name) {
                    Some(q) => *q = p,
                    None => self.presets.push(p),
                }
            }
        }
        Ok(self)
    }

    /// Runs every preset's trials under `variant`; `progress(done, total)` after each trial.
    pub fn run(
        &self,
        seed: u64,
        variant: &Variant,
        keep_trace: bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Comparison> {
        let total = self.presets.len() * self.spec.trials;
        let mut done = 0;
        let mut results = Vec::new();
        for p in &self.presets {
            let mut trials = Vec::new();
            let exp = self.for_preset(p)?;
            for k in 0..self.spec.trials {
                trials.push(exp.run_trial(p, k, seed, variant, keep_trace)?);
                done += 1;
                progress(done, total);
            }
            results.push((p.name.clone(), trials));
        }
        Ok(Comparison {
            experiment: self.name.clone(),
            variant: variant.clone(),
            seed,
            t_h: self.plan.timing.t_h,
            results,
        })
    }
}

/// Applies `v` to a copy of the setup and the preset.
pub fn apply_variant(
    cfg: &mut SimConfig,
    params: &mut ControllerParams,
    v: &Variant,
) -> Result<()> {
    if v.frictionless || v.lock_gear_7 {
        let mut t: [Transmission; DOF] = std::array::from_fn(|i| *cfg.gearbox.transmission(i));
        for (i, tr) in t.iter_mut().enumerate() {
            if let Transmission::Geared(g) = tr {
                if v.frictionless {
                    g.mu = 0.0;
                }
                if v.lock_gear_7 && i == 6 {
                    g.locked = true;
                }
            }
        }
        cfg.gearbox = GearboxSet::new(t).map_err(|e| Error::InvalidArgument {
            what: "ablation".into(),
            message: e.to_string(),
        })?;
    }
    if v.rate_limiter_off {
        cfg.sim.torque_interface.rate_limiter = false;
    }
    if v.pulse_cut_at_switch {
        params.pulse_after_switch = false;
    }
    params.t_margin -= v.pulse_delay_s;
    Ok(())
}

/// Mean and sample standard deviation (n - 1; 0 for one sample).
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// Statistics of one preset over its trials.
#[derive(Clone, Debug, Serialize)]
pub struct PresetStats {
    /// Mean peak `|tau_J - g|` per joint over M2 and M3 (N m).
    pub tau_mean: [f64; DOF],
    /// Its standard deviation (N m).
    pub tau_std: [f64; DOF],
    /// Mean and std of the peak load-cell force (N).
    pub force: (f64, f64),
    /// Mean and std of the delivered impulse (N s, [`TrialResult::impulse_ns`]).
    pub impulse: (f64, f64),
    /// Mean first-contact tick time after the planned impact `T_h` (ms; NaN if a trial missed).
    pub contact_ms: f64,
    /// Mean peak `|tau_ext_hat|` per joint (N m).
    pub tau_ext_mean: [f64; DOF],
    /// Mean and std of the reaction peak per joint ([`TrialResult::peak_tau_reaction_nm`], N m).
    pub reaction_mean: [f64; DOF],
    /// Its standard deviation (N m).
    pub reaction_std: [f64; DOF],
    /// Mean delay of the M3 switch after the first contact tick (ms), over the trials with both.
    pub switch_delay_ms: Option<f64>,
    /// Trials whose M3 switch fired.
    pub switched: usize,
}

/// The trials of every preset of one run.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Experiment name.
    pub experiment: String,
    /// The model variant.
    pub variant: Variant,
    /// The base seed.
    pub seed: u64,
    /// The planned impact time `T_h` (s).
    pub t_h: f64,
    /// Per preset, in order: its name and trials.
    pub results: Vec<(String, Vec<TrialResult>)>,
}

impl Comparison {
    /// Per-preset statistics, in order.
    pub fn stats(&self) -> Vec<(String, PresetStats)> {
        let t_h = self.t_h;
        self.results
            .iter()
            .map(|(name, trials)| {
                let col = |f: &dyn Fn(&TrialResult) -> f64| -> Vec<f64> {
                    trials.iter().map(f).collect()
                };
                let mut tau_mean = [0.0; DOF];
                let mut tau_std = [0.0; DOF];
                let mut tau_ext_mean = [0.0; DOF];
                let (mut reaction_mean, mut reaction_std) = ([0.0; DOF], [0.0; DOF]);
                for i in 0..DOF {
                    (tau_mean[i], tau_std[i]) = mean_std(&col(&|t| t.metrics.peak_tau_nm[i]));
                    tau_ext_mean[i] = mean_std(&col(&|t| t.peak_tau_ext_nm[i])).0;
                    (reaction_mean[i], reaction_std[i]) =
                        mean_std(&col(&|t| t.peak_tau_reaction_nm[i]));
                }
                let delays: Vec<f64> = trials
                    .iter()
                    .filter_map(|t| Some((t.t_switch? - t.metrics.contact_time_s?) * 1e3))
                    .collect();
                (
                    name.clone(),
                    PresetStats {
                        tau_mean,
                        tau_std,
                        force: mean_std(&col(&|t| t.metrics.peak_force_n)),
                        impulse: mean_std(&col(&|t| t.impulse_ns)),
                        contact_ms: mean_std(&col(&|t| {
                            t.metrics
                                .contact_time_s
                                .map_or(f64::NAN, |c| (c - t_h) * 1e3)
                        }))
                        .0,
                        tau_ext_mean,
                        reaction_mean,
                        reaction_std,
                        switch_delay_ms: (!delays.is_empty()).then(|| mean_std(&delays).0),
                        switched: trials.iter().filter(|t| t.t_switch.is_some()).count(),
                    },
                )
            })
            .collect()
    }

    /// Per preset, the trials whose hammer never touched the load cell (their peaks are zero
    /// and mean nothing; `hammer experiment` warns about them).
    pub fn trials_without_contact(&self) -> Vec<(String, usize)> {
        self.results
            .iter()
            .map(|(name, trials)| {
                let n = trials
                    .iter()
                    .filter(|t| t.metrics.contact_time_s.is_none())
                    .count();
                (name.clone(), n)
            })
            .filter(|(_, n)| *n > 0)
            .collect()
    }

    /// `summary.json`: `experiment`, `trials`, `seed`, `variant`, `windows` (the rule of each
    /// windowed figure, in words), and per preset `peak_tau_Nm` (the reaction peaks, over
    /// [`REACTION_WINDOW_S`] from the first contact: the documented rule every reported peak
    /// uses), `peak_tau_strike_Nm` (over M2 and M3), `peak_force_N`, `impulse_Ns`,
    /// `peak_tau_ext_Nm`, `switch_delay_ms` and `contact_after_T_h_ms`.
    pub fn summary_json(&self) -> Value {
        let trials = self.results.first().map(|r| r.1.len()).unwrap_or(0);
        let mut ctrls = serde_json::Map::new();
        let missed: std::collections::BTreeMap<String, usize> =
            self.trials_without_contact().into_iter().collect();
        for (name, s) in self.stats() {
            let no_contact = missed.get(&name).copied().unwrap_or(0);
            ctrls.insert(
                name,
                json!({
                    "peak_tau_Nm": {"mean": s.reaction_mean, "std": s.reaction_std},
                    "peak_tau_strike_Nm": {"mean": s.tau_mean, "std": s.tau_std},
                    "peak_force_N": {"mean": s.force.0, "std": s.force.1},
                    "impulse_Ns": {"mean": s.impulse.0, "std": s.impulse.1},
                    "peak_tau_ext_Nm": {"mean": s.tau_ext_mean},
                    "switch_delay_ms": s.switch_delay_ms,
                    "contact_after_T_h_ms": s.contact_ms,
                    "trials_without_contact": no_contact,
                }),
            );
        }
        json!({
            "experiment": self.experiment,
            "trials": trials,
            "seed": self.seed,
            "variant": self.variant.name,
            "windows": {
                "peak_tau_Nm": format!(
                    "peak |tau_J - g| per joint from the first contact tick for {} ms",
                    REACTION_WINDOW_S * 1e3
                ),
                "peak_tau_strike_Nm": "peak |tau_J - g| per joint over M2 and M3",
                "peak_tau_ext_Nm": "peak |tau_ext_hat| per joint over M2 and M3",
                "impulse_Ns": format!(
                    "load-cell impulse from the first contact tick for {} ms",
                    IMPULSE_WINDOW_S * 1e3
                ),
            },
            "controllers": Value::Object(ctrls),
        })
    }

    /// The human-readable table: the reaction peaks ([`TrialResult::peak_tau_reaction_nm`],
    /// `summary.json`'s `peak_tau_Nm`) of joints 2, 4, 7, force and impulse (mean ± std), then
    /// the relative change of each preset against the first; then the same joints' peaks over M2
    /// and M3 (`peak_tau_strike_Nm`) and their changes.
    pub fn table(&self) -> String {
        let stats = self.stats();
        let base_len = stats.first().map_or(0, |(b, _)| b.len() + 1);
        let w = stats
            .iter()
            .map(|(n, _)| n.len() + base_len)
            .chain([6])
            .max()
            .unwrap_or(6);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "peak_tau_Nm: peak |tau_J - g| within {:.0} ms of the first contact (impulse: {:.0} ms)",
            REACTION_WINDOW_S * 1e3,
            IMPULSE_WINDOW_S * 1e3
        );
        let _ = writeln!(
            s,
            "{:<w$} {:>15} {:>15} {:>15} {:>17} {:>17} {:>9} {:>9}",
            "ctrl",
            "|tau2-g| N m",
            "|tau4-g| N m",
            "|tau7-g| N m",
            "peak force N",
            "impulse N s",
            "switch",
            "contact"
        );
        for (name, st) in &stats {
            let pm = |i: usize| format!("{:.2} ± {:.2}", st.reaction_mean[i], st.reaction_std[i]);
            let _ = writeln!(
                s,
                "{:<w$} {:>15} {:>15} {:>15} {:>17} {:>17} {:>9} {:>9}",
                name,
                pm(1),
                pm(3),
                pm(6),
                format!("{:.1} ± {:.1}", st.force.0, st.force.1),
                format!("{:.4} ± {:.4}", st.impulse.0, st.impulse.1),
                st.switch_delay_ms
                    .map(|d| format!("+{d:.1} ms"))
                    .unwrap_or_else(|| "none".into()),
                format!("T_h{:+.1} ms", st.contact_ms),
            );
        }
        let rel = |x: f64, r: f64| format!("{:+.1} %", 100.0 * (x - r) / r);
        if let Some((base, b)) = stats.first() {
            for (name, st) in stats.iter().skip(1) {
                let _ = writeln!(
                    s,
                    "{:<w$} {:>15} {:>15} {:>15} {:>17} {:>17}",
                    format!("{name}/{base}"),
                    rel(st.reaction_mean[1], b.reaction_mean[1]),
                    rel(st.reaction_mean[3], b.reaction_mean[3]),
                    rel(st.reaction_mean[6], b.reaction_mean[6]),
                    rel(st.force.0, b.force.0),
                    rel(st.impulse.0, b.impulse.0),
                );
            }
        }
        let _ = writeln!(
            s,
            "peak_tau_strike_Nm: peak |tau_J - g| over M2 and M3 (with the strike's tracking)"
        );
        for (name, st) in &stats {
            let pm = |i: usize| format!("{:.2} ± {:.2}", st.tau_mean[i], st.tau_std[i]);
            let _ = writeln!(s, "{:<w$} {:>15} {:>15} {:>15}", name, pm(1), pm(3), pm(6));
        }
        if let Some((base, b)) = stats.first() {
            for (name, st) in stats.iter().skip(1) {
                let r = |i: usize| rel(st.tau_mean[i], b.tau_mean[i]);
                let _ = writeln!(
                    s,
                    "{:<w$} {:>15} {:>15} {:>15}",
                    format!("{name}/{base}"),
                    r(1),
                    r(3),
                    r(6)
                );
            }
        }
        s
    }

    /// Writes `summary.json`, `trace_<preset>_<k>.csv` and `figure.svg` into `dir`.
    pub fn write(&self, dir: &Path, timing: &Timing) -> Result<()> {
        write_json(&dir.join("summary.json"), &self.summary_json())?;
        for (name, trials) in &self.results {
            for (k, t) in trials.iter().enumerate() {
                write_trace(&dir.join(format!("trace_{name}_{}.csv", k + 1)), &t.rows)?;
            }
        }
        write_atomic(
            &dir.join("figure.svg"),
            self.figure(timing).to_svg().as_bytes(),
        )
    }

    /// The figure of Fig. 5-7: per preset, joints 2, 4, 7 measured `tau_J - g` (solid) and the
    /// command (dashed), the trials overlaid; then the load-cell force of every preset.
    pub fn figure(&self, timing: &Timing) -> Figure {
        let (t0, t1) = (timing.t_h - 0.05, timing.t_h + 0.15);
        let mut panels = Vec::new();
        for (name, trials) in &self.results {
            for j in [1usize, 3, 6] {
                let mut series = Vec::new();
                for (k, tr) in trials.iter().enumerate() {
                    let rows: Vec<&ExpRow> =
                        tr.rows.iter().filter(|r| r.t >= t0 && r.t <= t1).collect();
                    let x: Vec<f64> = rows.iter().map(|r| r.t).collect();
                    // One legend entry per line style; the trials differ by colour.
                    let label = |what: &str| if k == 0 { what.into() } else { String::new() };
                    series.push(Series {
                        label: label("measured"),
                        x: x.clone(),
                        y: rows
                            .iter()
                            .map(|r| r.out.tau_j[j] - r.out.gravity[j])
                            .collect(),
                        dashed: false,
                        color: k,
                    });
                    series.push(Series {
                        label: label("command"),
                        x,
                        y: rows.iter().map(|r| r.out.tau_cmd[j]).collect(),
                        dashed: true,
                        color: k,
                    });
                }
                panels.push(Panel {
                    title: format!("{name}: joint {}", j + 1),
                    xlabel: "t (s)".into(),
                    ylabel: "tau_J - g (N m)".into(),
                    series,
                });
            }
        }
        let (f0, f1) = (timing.t_h - 0.005, timing.t_h + 0.025);
        let mut series = Vec::new();
        for (c, (name, trials)) in self.results.iter().enumerate() {
            for (k, tr) in trials.iter().enumerate() {
                let rows: Vec<&ExpRow> =
                    tr.rows.iter().filter(|r| r.t >= f0 && r.t <= f1).collect();
                series.push(Series {
                    label: if k == 0 { name.clone() } else { String::new() },
                    x: rows.iter().map(|r| r.t).collect(),
                    y: rows.iter().map(|r| r.out.force_peak).collect(),
                    dashed: c % 2 == 1,
                    color: c,
                });
            }
        }
        panels.push(Panel {
            title: "load-cell force (peak per tick)".into(),
            xlabel: "t (s)".into(),
            ylabel: "F (N)".into(),
            series,
        });
        Figure {
            title: format!(
                "{}: {} ({} trials overlaid, one colour each)",
                self.experiment,
                self.results
                    .iter()
                    .map(|r| r.0.as_str())
                    .collect::<Vec<_>>()
                    .join(" vs "),
                self.results.first().map(|r| r.1.len()).unwrap_or(0)
            ),
            panels,
            columns: 3,
        }
    }
}

/// Per-tick trace of a trial ([`crate::trace::trace_csv`]'s layout).
pub fn write_trace(path: &Path, rows: &[ExpRow]) -> Result<()> {
    crate::trace::write_trace(path, rows.iter().map(crate::trace::TraceTick::from))
}

/// The ablation table: per variant, the reference and last preset's joint-7 and joint-4 peaks
/// (over [`REACTION_WINDOW_S`] from the first contact, as `summary.json`'s `peak_tau_Nm`), the
/// relative change (the effect's size) and the delivered force and impulse change.
pub fn ablation_table(runs: &[Comparison]) -> (String, Value) {
    let mut s = String::new();
    let mut rows = Vec::new();
    let _ = writeln!(
        s,
        "{:<30} {:>10} {:>10} {:>9} {:>10} {:>10} {:>9} {:>9} {:>9}",
        "variant",
        "ref tau7",
        "cmp tau7",
        "d tau7",
        "ref tau4",
        "cmp tau4",
        "d tau4",
        "d force",
        "d impulse"
    );
    for run in runs {
        let st = run.stats();
        let (Some((rn, r)), Some((cn, c))) = (st.first(), st.last()) else {
            continue;
        };
        let rel = |x: f64, y: f64| 100.0 * (x - y) / y;
        let _ = writeln!(
            s,
            "{:<30} {:>10.2} {:>10.2} {:>8.1}% {:>10.2} {:>10.2} {:>8.1}% {:>8.1}% {:>8.1}%",
            run.variant.name,
            r.reaction_mean[6],
            c.reaction_mean[6],
            rel(c.reaction_mean[6], r.reaction_mean[6]),
            r.reaction_mean[3],
            c.reaction_mean[3],
            rel(c.reaction_mean[3], r.reaction_mean[3]),
            rel(c.force.0, r.force.0),
            rel(c.impulse.0, r.impulse.0),
        );
        rows.push(json!({
            "variant": run.variant.name,
            "reference": rn, "compared": cn,
            "peak_tau7_Nm": [r.reaction_mean[6], c.reaction_mean[6]],
            "peak_tau4_Nm": [r.reaction_mean[3], c.reaction_mean[3]],
            "peak_force_N": [r.force.0, c.force.0],
            "impulse_Ns": [r.impulse.0, c.impulse.0],
            "change_tau7_pct": rel(c.reaction_mean[6], r.reaction_mean[6]),
            "change_tau4_pct": rel(c.reaction_mean[3], r.reaction_mean[3]),
            "change_force_pct": rel(c.force.0, r.force.0),
            "change_impulse_pct": rel(c.impulse.0, r.impulse.0),
        }));
    }
    (s, json!({ "ablations": rows }))
}
