//! Ablation variants: a change of the model or the controller for `hammer experiment --ablate`.

use serde::Serialize;

use crate::controller::ControllerParams;
use crate::error::{Error, Result};
use crate::gearbox::{GearboxSet, Transmission};
use crate::model::DOF;
use crate::sim::SimConfig;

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

    /// Applies the variant to a copy of the setup and the preset.
    pub fn apply(&self, cfg: &mut SimConfig, params: &mut ControllerParams) -> Result<()> {
        if self.frictionless || self.lock_gear_7 {
            let mut t: [Transmission; DOF] = std::array::from_fn(|i| *cfg.gearbox.transmission(i));
            for (i, tr) in t.iter_mut().enumerate() {
                if let Transmission::Geared(g) = tr {
                    if self.frictionless {
                        g.mu = 0.0;
                    }
                    if self.lock_gear_7 && i == 6 {
                        g.locked = true;
                    }
                }
            }
            cfg.gearbox = GearboxSet::new(t).map_err(|e| Error::InvalidArgument {
                what: "ablation".into(),
                message: e.to_string(),
            })?;
        }
        if self.rate_limiter_off {
            cfg.sim.torque_interface.rate_limiter = false;
        }
        if self.pulse_cut_at_switch {
            params.pulse_after_switch = false;
        }
        params.t_margin -= self.pulse_delay_s;
        Ok(())
    }
}
