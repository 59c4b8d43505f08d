//! The figures of a strike, shared by `hammer simulate`'s PD strike ([`crate::strike`]), the
//! experiments' trials ([`crate::trial`]) and the RL tasks: the peak load-cell force, the
//! impulses, the peak joint torques, the head-plate contacts ([`crate::contacts`]) and the step
//! counts, accumulated tick by tick.

use serde::Serialize;

use crate::contacts::{Contact, ContactLog, JointPeaks};
use crate::model::DOF;
use crate::sim::{PULSE_THRESHOLD_N, StepCounts, TickOutput};

/// The figures of one strike.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct StrikeMetrics {
    /// Largest load-cell reading (N).
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: f64,
    /// Impulse of the first load pulse: from the first reading above 0.5 N to the first return
    /// below 0.5 N after it, at the physics substeps (N s).
    #[serde(rename = "impulse_first_pulse_Ns")]
    pub impulse_ns: f64,
    /// Impulse of the positive reading over the whole episode (N s).
    #[serde(rename = "impulse_total_Ns")]
    pub impulse_total_ns: f64,
    /// Per joint, the peak of `|tau_J - g(q)|` from the strike phase on (N m).
    #[serde(rename = "peak_tau_Nm")]
    pub peak_tau_nm: [f64; DOF],
    /// Time of the first reading above 0.5 N (s), if any.
    pub contact_time_s: Option<f64>,
    /// The head-plate contacts, counted by the head's gap to the plate (touch and separation
    /// times, s; peak load-cell force until the next touch, N).
    pub contacts: Vec<Contact>,
    /// Per joint, the peak of `|tau_J - g(q)|` over the first contact (its touch tick to its
    /// separation tick, N m) and its time (s).
    pub first_contact: JointPeaks,
    /// Per joint, the peak over the first hit (the first touch's tick to the tick before the
    /// next touch: no re-strike in it, N m) and its time (s).
    pub first_hit: JointPeaks,
    /// Physics steps taken.
    pub coarse_steps: u64,
    /// Fine physics steps taken.
    pub fine_steps: u64,
    /// Resting-contact physics steps taken.
    pub contact_steps: u64,
    /// Free-flight ticks integrated by the analytic model (no rapier step).
    pub flight_steps: u64,
}

/// Accumulates [`StrikeMetrics`] tick by tick.
#[derive(Clone, Debug, Default)]
pub struct MetricsAccumulator {
    m: StrikeMetrics,
    contacts: ContactLog,
}

impl MetricsAccumulator {
    /// An accumulator with room for `n` contacts before it allocates.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            m: StrikeMetrics::default(),
            contacts: ContactLog::with_capacity(n),
        }
    }

    /// Adds one tick that started at `t` (s) and lasted `period` (s); `count_torque` selects the
    /// phases that count for `peak_tau_nm` (the contacts count in every phase).
    pub fn add(&mut self, t: f64, period: f64, out: &TickOutput, count_torque: bool) {
        let reaction: [f64; DOF] = std::array::from_fn(|i| (out.tau_j[i] - out.gravity[i]).abs());
        self.contacts.add(t, period, out, &reaction);
        let m = &mut self.m;
        m.peak_force_n = m.peak_force_n.max(out.force_peak);
        m.impulse_total_ns += out.impulse;
        m.impulse_ns += out.pulse_impulse;
        if m.contact_time_s.is_none() && out.force_peak > PULSE_THRESHOLD_N {
            m.contact_time_s = Some(t);
        }
        if count_torque {
            for (p, &r) in m.peak_tau_nm.iter_mut().zip(&reaction) {
                *p = p.max(r);
            }
        }
    }

    /// The figures so far (the step counts and contacts are filled in by
    /// [`MetricsAccumulator::finish`]; the contacts so far: [`MetricsAccumulator::contacts`]).
    pub fn current(&self) -> &StrikeMetrics {
        &self.m
    }

    /// The contacts so far.
    pub fn contacts(&self) -> &ContactLog {
        &self.contacts
    }

    /// The figures, with the step counts.
    pub fn finish(mut self, counts: StepCounts) -> StrikeMetrics {
        self.m.coarse_steps = counts.coarse;
        self.m.fine_steps = counts.fine;
        self.m.contact_steps = counts.contact;
        self.m.flight_steps = counts.flight;
        self.m.contacts = self.contacts.contacts().to_vec();
        self.m.first_contact = *self.contacts.first_contact();
        self.m.first_hit = *self.contacts.first_hit();
        self.m
    }
}
