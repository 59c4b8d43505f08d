//! The 7-joint gearbox configuration (`configs/gearbox.toml`) and the per-step set update.

use serde::{Deserialize, Serialize};

use super::params::{GEARBOX_FILE, GearParams, Transmission};
use super::step::GearState;
use crate::error::{Error, Result};
use crate::model::JointVec;

/// Number of FR3 joints.
pub const N_JOINTS: usize = 7;

/// The embedded default, `configs/gearbox.toml`.
pub const DEFAULT_TOML: &str = include_str!("../../../configs/gearbox.toml");

/// One `[[joint]]` entry: the joint's index and the values it overrides from `[defaults]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointEntry {
    /// Joint index, 1..=7 (FR3 numbering).
    pub index: usize,
    /// Ablation: no gear dynamics, `tau_J = tau_m` (default: false).
    #[serde(default)]
    pub rigid: bool,
    /// Override of [`GearParams::inertia_motor`] (kg m^2).
    pub inertia_motor: Option<f64>,
    /// Override of [`GearParams::inertia_output`] (kg m^2).
    pub inertia_output: Option<f64>,
    /// Override of [`GearParams::contact_angle_m_deg`] (deg).
    pub contact_angle_m_deg: Option<f64>,
    /// Override of [`GearParams::contact_angle_s_deg`] (deg).
    pub contact_angle_s_deg: Option<f64>,
    /// Override of [`GearParams::mu`].
    pub mu: Option<f64>,
    /// Override of [`GearParams::stiffness`] (N m/rad).
    pub stiffness: Option<f64>,
    /// Override of [`GearParams::damping`] (N m s/rad).
    pub damping: Option<f64>,
    /// Override of [`GearParams::locked`].
    pub locked: Option<bool>,
    /// Override of [`GearParams::torque_gain`].
    pub torque_gain: Option<f64>,
}

impl JointEntry {
    /// The joint's parameters: `defaults` with this entry's overrides applied.
    pub fn params(&self, defaults: &GearParams) -> GearParams {
        GearParams {
            inertia_motor: self.inertia_motor.unwrap_or(defaults.inertia_motor),
            inertia_output: self.inertia_output.unwrap_or(defaults.inertia_output),
            contact_angle_m_deg: self
                .contact_angle_m_deg
                .unwrap_or(defaults.contact_angle_m_deg),
            contact_angle_s_deg: self
                .contact_angle_s_deg
                .unwrap_or(defaults.contact_angle_s_deg),
            mu: self.mu.unwrap_or(defaults.mu),
            stiffness: self.stiffness.unwrap_or(defaults.stiffness),
            damping: self.damping.unwrap_or(defaults.damping),
            locked: self.locked.unwrap_or(defaults.locked),
            torque_gain: self.torque_gain.unwrap_or(defaults.torque_gain),
        }
    }
}

/// The gearbox table of the configuration: `[defaults]` plus seven `[[joint]]` overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearboxConfig {
    /// Values every joint starts from.
    pub defaults: GearParams,
    /// Exactly one entry per joint index 1..=7 (any order).
    pub joint: Vec<JointEntry>,
}

impl GearboxConfig {
    /// Parses TOML text (does not validate: see [`GearboxConfig::validate`]).
    pub fn from_toml_str(text: &str) -> Result<Self> {
        crate::config::parse(std::path::Path::new(GEARBOX_FILE), text)
    }

    /// Checks that each joint 1..=7 appears once and that every joint's parameters are valid
    /// (messages name the key, e.g. `joint7.stiffness`).
    pub fn validate(&self) -> Result<()> {
        self.defaults.validate_named("defaults")?;
        self.per_joint().map(|_| ())
    }

    /// The seven transmissions in joint order, validated.
    pub fn per_joint(&self) -> Result<[Transmission; N_JOINTS]> {
        let mut out: [Option<Transmission>; N_JOINTS] = [None; N_JOINTS];
        for e in &self.joint {
            if !(1..=N_JOINTS).contains(&e.index) {
                return Err(joint_list(format!("found index {}", e.index)));
            }
            let slot = &mut out[e.index - 1];
            if slot.is_some() {
                return Err(joint_list(format!("found index {} twice", e.index)));
            }
            let p = e.params(&self.defaults);
            p.validate_named(&format!("joint{}", e.index))?;
            *slot = Some(if e.rigid {
                Transmission::Rigid
            } else {
                Transmission::Geared(p)
            });
        }
        let mut res = [Transmission::Rigid; N_JOINTS];
        for (i, t) in out.iter().enumerate() {
            res[i] = t.ok_or_else(|| joint_list(format!("joint {} is missing", i + 1)))?;
        }
        Ok(res)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct JointGear {
    transmission: Transmission,
    alpha_i: f64,
    alpha_o: f64,
}

/// The seven joints' transmissions with their friction coefficients precomputed; steps all
/// joints per physics substep without allocating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearboxSet {
    joints: [JointGear; N_JOINTS],
}

impl GearboxSet {
    /// From seven transmissions in joint order (validates each geared joint).
    pub fn new(transmissions: [Transmission; N_JOINTS]) -> Result<Self> {
        let mut joints = [JointGear {
            transmission: Transmission::Rigid,
            alpha_i: 0.0,
            alpha_o: 0.0,
        }; N_JOINTS];
        for (i, t) in transmissions.into_iter().enumerate() {
            let (alpha_i, alpha_o) = match &t {
                Transmission::Rigid => (0.0, 0.0),
                Transmission::Geared(p) => {
                    p.validate_named(&format!("joint{}", i + 1))?;
                    (p.alpha_i(), p.alpha_o())
                }
            };
            joints[i] = JointGear {
                transmission: t,
                alpha_i,
                alpha_o,
            };
        }
        Ok(Self { joints })
    }

    /// From a parsed configuration.
    pub fn from_config(cfg: &GearboxConfig) -> Result<Self> {
        cfg.defaults.validate_named("defaults")?;
        Self::new(cfg.per_joint()?)
    }

    /// From TOML text in the format of `configs/gearbox.toml`.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::from_config(&GearboxConfig::from_toml_str(text)?)
    }

    /// The embedded default configuration ([`DEFAULT_TOML`]).
    pub fn nominal() -> Self {
        Self::from_toml_str(DEFAULT_TOML).expect("configs/gearbox.toml is valid")
    }

    /// The transmission of joint `i` (0-based).
    pub fn transmission(&self, i: usize) -> &Transmission {
        &self.joints[i].transmission
    }

    /// Per joint, the torque-sensor spring's stiffness `k` (N m/rad) and damping `d`
    /// (N m s/rad) of Eq. (4); zero for a rigid joint.
    pub fn sensor_springs(&self) -> (JointVec, JointVec) {
        let (mut k, mut d) = (JointVec::zeros(), JointVec::zeros());
        for (i, j) in self.joints.iter().enumerate() {
            if let Transmission::Geared(p) = &j.transmission {
                (k[i], d[i]) = (p.stiffness, p.damping);
            }
        }
        (k, d)
    }

    /// Every joint rigid: `tau_J = tau_m` (ablation).
    pub fn all_rigid() -> Self {
        Self::new([Transmission::Rigid; N_JOINTS]).expect("rigid is valid")
    }

    /// Initial states at rest, springs preloaded to carry `tau_static` (N m) at link angles `q`
    /// (rad): see [`GearParams::initial_state`]. Rigid joints get `theta = q`,
    /// `tau_J = tau_static`.
    pub fn initial_states(
        &self,
        q: &[f64; N_JOINTS],
        tau_static: &[f64; N_JOINTS],
    ) -> [GearState; N_JOINTS] {
        let mut s = [GearState::default(); N_JOINTS];
        for i in 0..N_JOINTS {
            s[i] = match &self.joints[i].transmission {
                Transmission::Rigid => GearState {
                    theta: q[i],
                    tau_j: tau_static[i],
                    ..GearState::default()
                },
                Transmission::Geared(p) => p.initial_state(q[i], tau_static[i]),
            };
        }
        s
    }

    /// One substep of all seven joints (see [`GearParams::step`]): motor torques `tau_m`
    /// (N m, command plus gravity compensation), link angles `q` (rad) and velocities `qd`
    /// (rad/s) at the substep's start, step `dt` (s). Returns `tau_J` (N m) per joint, to be
    /// applied to the links over the substep. Rigid joints return `tau_m` exactly and record
    /// `theta = q`, `dtheta = qd`.
    #[inline]
    pub fn step_all(
        &self,
        states: &mut [GearState; N_JOINTS],
        tau_m: &[f64; N_JOINTS],
        q: &[f64; N_JOINTS],
        qd: &[f64; N_JOINTS],
        dt: f64,
    ) -> [f64; N_JOINTS] {
        let mut tau_j = [0.0; N_JOINTS];
        for i in 0..N_JOINTS {
            let j = &self.joints[i];
            let s = &mut states[i];
            tau_j[i] = match &j.transmission {
                Transmission::Rigid => {
                    *s = GearState {
                        theta: q[i],
                        dtheta: qd[i],
                        tau_j: tau_m[i],
                        tau_f: 0.0,
                        stuck: false,
                    };
                    tau_m[i]
                }
                Transmission::Geared(p) => {
                    p.step_link_with(j.alpha_i, j.alpha_o, s, tau_m[i], q[i], qd[i], dt)
                }
            };
        }
        tau_j
    }
}

fn joint_list(detail: String) -> Error {
    Error::config(
        GEARBOX_FILE,
        "joint",
        format!("expected one [[joint]] entry for each index 1..=7, {detail}"),
    )
}
