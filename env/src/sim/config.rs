//! The constant setup of a simulation: the robot, hammer, load cell, gearbox and simulation
//! parameters, loaded from the config files.

use std::sync::Arc;

use crate::config::{ConfigFile, ConfigSource};
use crate::controller::Gains;
use crate::error::{Error, Result};
use crate::gearbox::{GearboxConfig, GearboxSet};
use crate::hammer::HammerParams;
use crate::loadcell::LoadCellParams;
use crate::model::RobotModel;
use crate::sim_params::{SimParams, TransmissionModel};

/// Everything constant about a simulated setup.
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// The bare FR3.
    pub robot: Arc<RobotModel>,
    /// The hammer.
    pub hammer: HammerParams,
    /// The load cell.
    pub loadcell: LoadCellParams,
    /// Stepping and torque interface.
    pub sim: SimParams,
    /// The joints' gearboxes and torque sensors (`configs/gearbox.toml`).
    pub gearbox: GearboxSet,
    /// The controller's joint PD gains, Table I (`configs/gains.toml`).
    pub gains: Gains,
}

impl SimConfig {
    /// Loads every file from `source` (embedded defaults for missing files).
    pub fn load(source: &ConfigSource) -> Result<Self> {
        Ok(Self {
            robot: Arc::new(RobotModel::load(source)?),
            hammer: HammerParams::load(source)?,
            loadcell: LoadCellParams::load(source)?,
            sim: SimParams::load(source)?,
            gearbox: load_gearbox(source)?,
            gains: Gains::load(source)?,
        })
    }

    /// The transmissions in use: the gearbox set, or all rigid when `sim.toml` says so.
    pub fn transmissions(&self) -> GearboxSet {
        match self.sim.joints.transmission {
            TransmissionModel::Gearbox => self.gearbox,
            TransmissionModel::Rigid => GearboxSet::all_rigid(),
        }
    }

    /// The embedded defaults.
    pub fn embedded() -> Self {
        Self::load(&ConfigSource::embedded()).expect("the embedded configs are valid")
    }
}

/// Loads `gearbox.toml`; errors name the file and the key.
pub fn load_gearbox(source: &ConfigSource) -> Result<GearboxSet> {
    let (file, cfg) = source.load::<GearboxConfig>("gearbox.toml")?;
    GearboxSet::from_config(&cfg).map_err(|e| match e {
        Error::Config { key, message, .. } => Error::Config { file, key, message },
        other => other,
    })
}
