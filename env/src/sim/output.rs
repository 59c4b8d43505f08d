//! What a control tick produces (torques, the load-cell readings over the tick, the first load
//! pulse's impulse) and the physics work counters.

use crate::model::JointVec;

/// What one control tick produced.
#[derive(Clone, Copy, Debug, Default)]
pub struct TickOutput {
    /// Command after the torque interface (N m, without gravity).
    pub tau_cmd: JointVec,
    /// Measured link-side joint torque `tau_J` over the tick's last substep (N m, with gravity):
    /// the torque-sensor spring of each geared joint, the motor torque of a rigid one.
    pub tau_j: JointVec,
    /// Gravity torque `g(q)` of the arm with its load at the tick's start (N m).
    pub gravity: JointVec,
    /// External-torque estimate `tau_ext_hat_filtered` at the tick's end (N m): `tau_J` minus
    /// the model's expected `M(q) qdd + C(q, qd) qd + g(q)` (arm with its load; `qdd` the
    /// backward difference over the tick), first-order low-pass filtered (libfranka's signal of
    /// the same name; see [`ExtTorqueEstimator`]).
    pub tau_ext: JointVec,
    /// Largest load-cell reading within the tick (N).
    pub force_peak: f64,
    /// Load-cell reading at the end of the tick (N).
    pub force_end: f64,
    /// Load-cell impulse within the tick, of the positive reading (N s).
    pub impulse: f64,
    /// The part of `impulse` that belongs to the first load pulse of the episode: from the first
    /// reading above [`PULSE_THRESHOLD_N`] to the first reading below it after that, resolved
    /// at the physics substeps (N s).
    pub pulse_impulse: f64,
    /// Whether the tick was stepped finely.
    pub fine: bool,
}

/// Counters of physics work.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepCounts {
    /// Coarse physics steps.
    pub coarse: u64,
    /// Fine physics steps.
    pub fine: u64,
    /// Control ticks stepped finely.
    pub fine_ticks: u64,
    /// Physics steps of resting contact.
    pub contact: u64,
    /// Free-flight steps of the analytic integrator (no rapier step).
    pub flight: u64,
}

/// Threshold of the first load pulse (N).
pub const PULSE_THRESHOLD_N: f64 = 0.5;

/// Where the episode is with respect to its first load pulse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Pulse {
    Before,
    Open,
    Done,
}

/// The running tally of the load-cell signal over one tick.
pub(super) struct ForceTally<'a> {
    pub(super) out: &'a mut TickOutput,
    pub(super) pulse: &'a mut Pulse,
    pub(super) f_prev: f64,
}

impl ForceTally<'_> {
    /// Adds the reading `f` (N) at the end of a step of `dt` (s).
    pub(super) fn add(&mut self, f: f64, dt: f64) {
        self.out.force_peak = self.out.force_peak.max(f);
        let di = 0.5 * (self.f_prev.max(0.0) + f.max(0.0)) * dt;
        self.out.impulse += di;
        if *self.pulse == Pulse::Before && f > PULSE_THRESHOLD_N {
            *self.pulse = Pulse::Open;
        }
        if *self.pulse == Pulse::Open {
            self.out.pulse_impulse += di;
            if f < PULSE_THRESHOLD_N {
                *self.pulse = Pulse::Done;
            }
        }
        self.f_prev = f;
    }
}
