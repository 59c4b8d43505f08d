//! The paper's experiments (Section IV): a comparison of controller presets over seeded trials,
//! with the metrics, `summary.json`, per-trial traces, the figures (Fig. 5-7) and the ablations.
//!
//! An experiment file (`configs/experiments/expN.toml`) fixes the timing, the target pose (the
//! hammer face on the load cell), the strike velocity, the compared presets and the trial-to-trial
//! variation. Trial `k` of every controller uses the seed `seed + k` (common random numbers: the
//! same load-cell position error and sensor-noise sequence for each controller of a comparison).
//!
//! The files: `spec.rs` (the experiment file), `setup.rs` (the strike planned on the setup: IK,
//! strike velocity, plan), `variant.rs` (the ablations), `run.rs` (the trials into a
//! [`Comparison`]), `stats.rs` (means and deviations over the trials), `report.rs`
//! (`summary.json`, the tables, the files) and `figure.rs` (Fig. 5-7). The trial itself, its row
//! and its result are [`crate::trial`]'s.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::config::{Check, ConfigSource};
use crate::controller::{ControllerParams, Plan, load_presets};
use crate::error::{Error, Result};
use crate::sim::SimConfig;

mod figure;
mod report;
mod run;
mod setup;
mod spec;
mod stats;
mod variant;

pub use report::{ablation_table, write_trace};
pub use run::Comparison;
use setup::plan_strike;
pub use spec::{ExperimentToml, PlanToml, TargetToml};
pub use stats::{PresetStats, mean_std};
pub use variant::Variant;

// The trial-level types of this module's signatures, also under `experiment::`.
pub use crate::trial::{ExpRow, IMPULSE_WINDOW_S, REACTION_WINDOW_S, TrialResult, Variation};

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
    /// Whether [`Self::for_preset`] puts the load cell back at the planned target, as it did
    /// before 2026-12-18 (an episode's drawn height and tilt were lost on every strike that set
    /// its own speed; kept for the environment versions registered before the fix). Default
    /// false: the plate stays where it is.
    pub replan_resets_plate: bool,
}

impl Experiment {
    /// Loads experiment `name` ("exp2": `experiments/exp2.toml` of `source`; or a path to a
    /// `.toml` file) with the other configs from `source`, and plans it.
    pub fn load(source: &ConfigSource, name: &str) -> Result<Self> {
        let (file, text) = ExperimentToml::read(source, name)?;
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

    /// Plans `spec` on `sim` (its load-cell pose replaced by the target) with presets from
    /// `presets`.
    pub fn build(
        name: String,
        file: PathBuf,
        spec: ExperimentToml,
        mut sim: SimConfig,
        presets: &BTreeMap<String, ControllerParams>,
    ) -> Result<Self> {
        let chosen = spec.validate(&file, presets)?;
        if let Some(t) = spec.transmission {
            sim.sim.joints.transmission = t;
        }
        let plan = plan_strike(&spec, &mut sim)?;
        Ok(Self {
            name,
            file,
            spec,
            sim,
            plan,
            presets: chosen,
            replan_resets_plate: false,
        })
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
        // The replanned strike meets the load cell where it is (an episode's drawn height and
        // tilt): the plan aims at the target, it does not move the plate.
        e.replan_resets_plate = self.replan_resets_plate;
        if !self.replan_resets_plate {
            e.sim.loadcell.pose = self.sim.loadcell.pose;
        }
        Ok(std::borrow::Cow::Owned(e))
    }

    /// The experiment with other controllers: its presets replaced by `names` in that order
    /// (each the experiment's own or one of `source`'s `controllers.toml`; empty: kept), then
    /// every preset of each file of `files` (a `controllers.toml`-style file, e.g. a tuned or
    /// learned pulse) added, replacing a preset of the same name. The first is the baseline of
    /// the comparison's relative changes.
    ///
    /// Refused, naming the file and the preset: a preset that two of `files` both define (one
    /// would silently replace the other), and a table pulse that starts outside the trial
    /// `[0, T_l)` (it would never act).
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
        let mut from_files: BTreeMap<String, PathBuf> = BTreeMap::new();
        let t_l = self.spec.timing.t_l;
        for file in files {
            let text = crate::input::read_to_string(file, crate::input::InputKind::Config)?;
            for (name, p) in crate::controller::parse_presets(file, &text)? {
                if let Some(first) = from_files.insert(name.clone(), file.clone()) {
                    return Err(Error::config(
                        file,
                        &name,
                        format!(
                            "expected preset names distinct across the files compared, found \
                             [{name}] also in {} (rename one)",
                            first.display()
                        ),
                    ));
                }
                if let Some(t) = &p.pulse_table {
                    if !(0.0..t_l).contains(&t.t0) {
                        return Err(Error::config(
                            file,
                            format!("{name}.pulse.t0"),
                            format!(
                                "expected a table pulse that starts within the trial [0, {t_l}) s \
                                 (T_l of experiment {}), found t0 = {} s (it would never act)",
                                self.name, t.t0
                            ),
                        ));
                    }
                }
                match self.presets.iter_mut().find(|q| q.name == name) {
                    Some(q) => *q = p,
                    None => self.presets.push(p),
                }
            }
        }
        Ok(self)
    }
}
