//! Simulation and torque-interface parameters (`configs/sim.toml`).

use std::path::Path;

use serde::Deserialize;

use crate::config::{Check, ConfigFile};
use crate::error::Result;

/// The smallest physics step (s) `sim.toml` (and `--fine-dt`) may give: 10,000 steps a 1 ms
/// tick. The shipped fine step is 2.5e-5 s; the convergence tests halve it a few times.
pub const MIN_DT: f64 = 1e-7;

/// The most flight steps a coarse step may take while an impact rings (`ring_substeps`; the
/// shipped 16). At 1,024 a strike's 2 s of flight takes 2 million steps.
pub const MAX_RING_SUBSTEPS: u32 = 1024;

/// The most ticks fine stepping may be held after its last reason (`hold_ticks`; shipped 2).
pub const MAX_HOLD_TICKS: u32 = 1000;

/// The control loop.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Control {
    /// Control period (s); the FCI runs at 1 kHz.
    pub period: f64,
}

/// The robot's torque interface (FCI / libfranka).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TorqueInterfaceParams {
    /// libfranka's rate limiter (1000 N m/s) on the command (default: on).
    pub rate_limiter: bool,
    /// Clip the command to the joint torque limits (default: on).
    pub torque_limits: bool,
    /// The robot adds gravity compensation g(q) to the command (default: on).
    pub gravity_compensation: bool,
    /// Cut-off of libfranka's optional first-order low-pass on the command (Hz); 0 = off.
    pub lowpass_cutoff_hz: f64,
}

/// Adaptive physics stepping: coarse away from contact, fine around it.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Stepping {
    /// Step away from contact (s); must divide the control period.
    pub coarse_dt: f64,
    /// Step around an impact (s); must divide the control period.
    pub fine_dt: f64,
    /// Step while the head rests on the plate (s); must divide the control period.
    pub contact_dt: f64,
    /// How far ahead (control ticks) an approaching head switches to fine steps.
    pub lookahead: f64,
    /// Added to the predicted travel when testing for an approaching contact (m).
    pub gap_margin: f64,
    /// Below this relative speed (m/s) contact and plate motion count as settled.
    pub settle_speed: f64,
    /// Ticks that stay fine after the last reason for fine steps.
    pub hold_ticks: u32,
    /// Gripped hammer: flight steps per coarse step while the impact still rings, i.e. within
    /// [`Self::ring_time`] after the last fine or contact tick (at least the flight integrator's
    /// own count). After an impact the hammer, the grip, link 7 and joint 7's motor ring at about
    /// 50 Hz, and the pulse's effect on joint 7's peak is a small difference of two such
    /// ringings: it needs a finer flight step than the swing (`docs/calibration.md`, "The flight
    /// step after an impact").
    pub ring_substeps: u32,
    /// How long (s) after the last fine or contact tick the flight takes `ring_substeps`.
    pub ring_time: f64,
    /// Gripped hammer: how the flight steps integrate the grip's spring and damper,
    /// `"trapezoidal"` (no numerical damping of the grip's slow mode) or `"backward_euler"` (the
    /// first-order step of `FR3Hammer-v1`'s model, `configs/fitted_v1`).
    pub grip_flight: crate::reduced::GripScheme,
    /// Reduced world: how long (s) its impulse steps hold `M(q)`, `C qd + g` and the contact
    /// Jacobian before evaluating them again (at least every step).
    pub terms_dt: f64,
    /// The world's integrator (default: reduced, for the rigid and the gripped hammer).
    pub integrator: Integrator,
    /// With the rapier integrator: integrate the arm with the analytic model on coarse ticks of
    /// free flight (rigid mount, plate at rest) instead of stepping rapier (default: on).
    pub free_flight: bool,
}

/// Which world integrates the physics.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// The rigid-mount world in reduced coordinates (`hammer_env::reduced`): the arm on its own
    /// model, the plate's exact flow, speculative contact impulses. Far cheaper than a rapier
    /// step and tested against rapier.
    Reduced,
    /// The rapier world (the reference, for the rigid and the gripped hammer).
    Rapier,
}

/// How the joints transmit the motor torque to the links.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum TransmissionModel {
    /// Each joint's gearbox and torque sensor per `configs/gearbox.toml` (joints marked
    /// `rigid = true` there stay rigid).
    Gearbox,
    /// Every joint rigid: the link receives the motor torque, `tau_J = tau_m` (ablation).
    Rigid,
}

/// The joints.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Joints {
    /// Gearbox or rigid transmission (default: gearbox).
    pub transmission: TransmissionModel,
}

/// `configs/sim.toml`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimParams {
    /// Control loop.
    pub control: Control,
    /// Torque interface.
    pub torque_interface: TorqueInterfaceParams,
    /// Adaptive stepping.
    pub stepping: Stepping,
    /// The joints' transmission.
    pub joints: Joints,
}

impl ConfigFile for SimParams {
    const FILE: &'static str = "sim.toml";

    /// Validity: positive steps that divide the control period.
    fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        c.positive("control.period", self.control.period, "s")?;
        // 10 kHz to 100 Hz (the FCI runs at 1 kHz): a period of 1e300 s would give strikes of
        // no tick, one of 1e-9 s a billion ticks a second.
        c.within(
            "control.period",
            self.control.period,
            (1e-4, 1e-2),
            false,
            "s",
        )?;
        for (key, dt) in [
            ("stepping.coarse_dt", self.stepping.coarse_dt),
            ("stepping.fine_dt", self.stepping.fine_dt),
            ("stepping.contact_dt", self.stepping.contact_dt),
        ] {
            c.positive(key, dt, "s")?;
            // At most 10,000 steps a 1 ms tick: `fine_dt = 1e-12` would take a billion a
            // tick and never finish (the shipped steps: 2.5e-5 to 1e-3 s).
            c.within(key, dt, (MIN_DT, 1e-2), false, "s")?;
            let n = self.control.period / dt;
            if (n - n.round()).abs() > 1e-6 || n.round() < 1.0 {
                return Err(c.fail(
                    key,
                    format!(
                        "expected a step that divides the control period {} s, found {dt} s",
                        self.control.period
                    ),
                ));
            }
        }
        if self.stepping.fine_dt > self.stepping.coarse_dt {
            return Err(c.fail(
                "stepping.fine_dt",
                format!(
                    "expected fine_dt <= coarse_dt = {}, found {}",
                    self.stepping.coarse_dt, self.stepping.fine_dt
                ),
            ));
        }
        c.non_negative("stepping.lookahead", self.stepping.lookahead, "ticks")?;
        c.within(
            "stepping.lookahead",
            self.stepping.lookahead,
            (0.0, 1e3),
            false,
            "ticks",
        )?;
        c.non_negative("stepping.gap_margin", self.stepping.gap_margin, "m")?;
        c.within(
            "stepping.gap_margin",
            self.stepping.gap_margin,
            (0.0, 1.0),
            false,
            "m",
        )?;
        c.non_negative("stepping.settle_speed", self.stepping.settle_speed, "m/s")?;
        c.within(
            "stepping.settle_speed",
            self.stepping.settle_speed,
            (0.0, 100.0),
            false,
            "m/s",
        )?;
        c.non_negative("stepping.terms_dt", self.stepping.terms_dt, "s")?;
        c.within(
            "stepping.terms_dt",
            self.stepping.terms_dt,
            (0.0, 1e-2),
            false,
            "s",
        )?;
        if self.stepping.hold_ticks > MAX_HOLD_TICKS {
            return Err(c.fail(
                "stepping.hold_ticks",
                format!(
                    "expected at most {MAX_HOLD_TICKS} ticks, found {}",
                    self.stepping.hold_ticks
                ),
            ));
        }
        if !(1..=MAX_RING_SUBSTEPS).contains(&self.stepping.ring_substeps) {
            return Err(c.fail(
                "stepping.ring_substeps",
                format!(
                    "expected 1 to {MAX_RING_SUBSTEPS} flight steps per coarse step, found {}",
                    self.stepping.ring_substeps
                ),
            ));
        }
        c.non_negative("stepping.ring_time", self.stepping.ring_time, "s")?;
        c.within(
            "stepping.ring_time",
            self.stepping.ring_time,
            (0.0, 1.0),
            false,
            "s",
        )?;
        c.non_negative(
            "torque_interface.lowpass_cutoff_hz",
            self.torque_interface.lowpass_cutoff_hz,
            "Hz",
        )?;
        Ok(())
    }
}

impl SimParams {
    /// Coarse substeps per control tick.
    pub fn coarse_substeps(&self) -> u32 {
        (self.control.period / self.stepping.coarse_dt).round() as u32
    }

    /// Fine substeps per control tick.
    pub fn fine_substeps(&self) -> u32 {
        (self.control.period / self.stepping.fine_dt).round() as u32
    }
}
