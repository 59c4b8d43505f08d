//! The experiment file (`configs/experiments/expN.toml`): its schema, where it is read from, and
//! its checks.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::config::{Check, ConfigSource};
use crate::controller::{ControllerParams, TaskRow, Timing};
use crate::error::{Error, Result};
use crate::model::DOF;
use crate::sim_params::TransmissionModel;
use crate::trial::Variation;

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

impl ExperimentToml {
    /// The text of experiment `name` and its label: a path (it holds a path separator or ends
    /// in `.toml`) is read as the file itself, never joined to `experiments/`; a bare name
    /// (letters, digits, `_`, `-`) is `experiments/NAME.toml` of `source`.
    pub(super) fn read(source: &ConfigSource, name: &str) -> Result<(PathBuf, String)> {
        let bare = "exp1, exp2, exp3 or another experiments/NAME.toml of --config";
        if name.ends_with(".toml") || name.contains('/') || name.contains('\\') {
            let p = PathBuf::from(name);
            if !p.exists() {
                return Err(Error::InvalidArgument {
                    what: "experiment".into(),
                    message: format!(
                        "{name:?}: no such file; expected a path to an experiment .toml file, or a bare name ({bare})"
                    ),
                });
            }
            let t = crate::input::read_to_string(&p, crate::input::InputKind::Config)?;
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

    /// Checks the file read from `file` (file and key in every error) and picks its presets
    /// from `presets`, in its order.
    pub fn validate(
        &self,
        file: &Path,
        presets: &BTreeMap<String, ControllerParams>,
    ) -> Result<Vec<ControllerParams>> {
        let c = Check { file };
        if self.trials == 0 {
            return Err(c.fail("trials", "expected at least one trial"));
        }
        if self.controllers.is_empty() {
            return Err(c.fail("controllers", "expected at least one preset name"));
        }
        let mut chosen = Vec::new();
        for (i, n) in self.controllers.iter().enumerate() {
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
        let tm = &self.timing;
        c.finite("timing", &[tm.t_p, tm.t_b, tm.t_s, tm.t_h, tm.t_l])?;
        self.timing.check().map_err(|m| c.fail("timing", m))?;
        c.within(
            "timing.t_l",
            tm.t_l,
            (0.0, crate::strike::MAX_EPISODE_S),
            true,
            "s",
        )?;
        let v = &self.variation;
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
        c.finite("target.surface_center", &self.target.surface_center)?;
        c.finite("plan.v_t", &self.plan.v_t)?;
        // Every other number the plan reads: a NaN would reach the IK and the SVD of the strike
        // velocity (which panicked on it) instead of being named here.
        c.finite("plan.q_default", &self.plan.q_default)?;
        c.finite("plan.handle", &self.plan.handle)?;
        c.finite("target.inclination_deg", &[self.target.inclination_deg])?;
        c.finite("target.inclination_axis", &self.target.inclination_axis)?;
        c.finite("target.standoff", &[self.target.standoff])?;
        if Vector3::from(self.target.inclination_axis).norm() < 1e-9 {
            return Err(c.fail("target.inclination_axis", "expected a non-zero axis"));
        }
        for (key, js) in [
            ("plan.ik_joints", &self.plan.ik_joints),
            ("plan.strike_joints", &self.plan.strike_joints),
        ] {
            if js.is_empty() || js.iter().any(|&j| j == 0 || j > DOF) {
                return Err(c.fail(
                    key,
                    format!("expected joint numbers in 1..=7, found {js:?}"),
                ));
            }
        }
        Ok(chosen)
    }
}
