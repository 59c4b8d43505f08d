//! Which contact each peak comes from: the head-plate contacts of a trial, counted by the head's
//! gap to the plate (a contact is a run of physics substeps in which the head pushes on the plate;
//! [`crate::sim::TickOutput::touches`]; it ends when the gap opens past
//! [`crate::sim::TOUCH_GAP_M`]), not by a load-cell threshold that a ringing plate never
//! crosses between two hits. Per contact its touch and separation times and the peak load-cell
//! reading until the next touch; per joint the peak of `|tau_J - g(q)|` over the first contact
//! (its touch tick to its separation tick) and over the first hit (its touch tick to the tick
//! before the next touch: the first contact and what it sets ringing, without a re-strike), with
//! the time of each.

use serde::Serialize;

use crate::model::DOF;
use crate::sim::{MAX_EVENTS, TickOutput};

/// One head-plate contact.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Contact {
    /// Time of the touch (s, trial time): the end of the first substep in which the head pushed on
    /// the plate.
    pub touch_s: f64,
    /// Time of the separation (s): the end of the first substep after it without contact (`None`
    /// while the head still rests on the plate; NaN if more than [`MAX_EVENTS`] events fell in
    /// one tick).
    pub separation_s: Option<f64>,
    /// Largest load-cell reading (N, per tick) from the touch's tick to the tick before the next
    /// contact's touch.
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: f64,
}

/// Per joint, a peak of `|tau_J - g(q)|` (N m) and the end time of its tick (s: `tau_J` is
/// sampled there).
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct JointPeaks {
    /// Peak per joint (N m).
    #[serde(rename = "peak_tau_Nm")]
    pub peak_nm: [f64; DOF],
    /// Its time per joint (s, trial time; 0 if none).
    pub time_s: [f64; DOF],
}

impl JointPeaks {
    /// Takes in the reactions `r` (N m) of the tick ending at `t_end` (s).
    pub fn add(&mut self, r: &[f64; DOF], t_end: f64) {
        for ((p, t), &x) in self.peak_nm.iter_mut().zip(&mut self.time_s).zip(r) {
            if x > *p {
                *p = x;
                *t = t_end;
            }
        }
    }
}

/// The contacts of a trial, accumulated tick by tick.
#[derive(Clone, Debug, Default)]
pub struct ContactLog {
    contacts: Vec<Contact>,
    /// Whether the head touched the plate at the end of the last tick.
    touching: bool,
    /// Whether the first contact's ticks are still running (from its touch on).
    first_open: bool,
    first_contact: JointPeaks,
    first_hit: JointPeaks,
}

impl ContactLog {
    /// An empty log with room for `n` contacts before it allocates.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            contacts: Vec::with_capacity(n),
            ..Default::default()
        }
    }

    /// Adds the tick that started at `t` (s) and lasted `period` (s), its output `out` and its
    /// reactions `r = |tau_J - g(q)|` per joint (N m).
    pub fn add(&mut self, t: f64, period: f64, out: &TickOutput, r: &[f64; DOF]) {
        let t_end = t + period;
        let n_before = self.contacts.len();
        // The tick's events in time order: touches and separations alternate.
        let (nt, ns) = (out.touches as usize, out.separations as usize);
        let (mut it, mut is) = (0, 0);
        let mut touching = self.touching;
        while it < nt || is < ns {
            let at = |arr: &[f64; MAX_EVENTS], k: usize| arr.get(k).map_or(f64::NAN, |&a| t + a);
            if touching {
                if let Some(c) = self.contacts.last_mut() {
                    c.separation_s = Some(at(&out.separation_at, is));
                }
                is += 1;
            } else {
                self.contacts.push(Contact {
                    touch_s: at(&out.touch_at, it),
                    separation_s: None,
                    peak_force_n: 0.0,
                });
                it += 1;
            }
            touching = !touching;
        }
        self.touching = out.touching;
        let n = self.contacts.len();
        if n_before == 0 && n > 0 {
            self.first_open = true;
        }
        // The tick's force belongs to the contacts it began, else to the one current at its start.
        let from = if n > n_before {
            n_before
        } else {
            n.saturating_sub(1)
        };
        for c in &mut self.contacts[from..] {
            c.peak_force_n = c.peak_force_n.max(out.force_peak);
        }
        if n == 0 {
            return;
        }
        if n_before == 0 || n == 1 {
            self.first_hit.add(r, t_end);
        }
        if self.first_open {
            self.first_contact.add(r, t_end);
        }
        // Open from the touch's tick to the separation's tick, inclusive.
        self.first_open = self.contacts[0].separation_s.is_none();
    }

    /// The contacts so far, in order.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Per joint, the peak of `|tau_J - g|` over the ticks of the first contact (touch to
    /// separation) and its time.
    pub fn first_contact(&self) -> &JointPeaks {
        &self.first_contact
    }

    /// Per joint, the peak over the first hit: the first contact's touch tick to the tick before
    /// the next contact's touch (or the trial's end), and its time.
    pub fn first_hit(&self) -> &JointPeaks {
        &self.first_hit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tick of 1 ms with the given events (times from its start), contact state at its end,
    /// and load-cell peak.
    fn tick(touches: &[f64], separations: &[f64], touching: bool, force: f64) -> TickOutput {
        let mut out = TickOutput {
            touches: touches.len() as u32,
            separations: separations.len() as u32,
            touching,
            force_peak: force,
            ..Default::default()
        };
        out.touch_at[..touches.len()].copy_from_slice(touches);
        out.separation_at[..separations.len()].copy_from_slice(separations);
        out
    }

    /// Two hits: the log has both, their times, their forces; the first-contact peaks end at the
    /// separation's tick, the first-hit peaks at the tick before the re-strike.
    #[test]
    fn two_hits_are_two_contacts_with_their_own_peaks() {
        let mut log = ContactLog::with_capacity(4);
        let dt = 1e-3;
        let r = |x: f64| {
            let mut a = [0.0; DOF];
            a[6] = x;
            a
        };
        let ticks = [
            (tick(&[], &[], false, 0.0), 1.0),
            (tick(&[0.5e-3], &[], true, 1300.0), 5.0),
            (tick(&[], &[0.25e-3], false, 900.0), 9.0),
            (tick(&[], &[], false, 40.0), 10.0),
            (tick(&[0.1e-3], &[0.6e-3], false, 700.0), 11.0),
            (tick(&[], &[], false, 30.0), 12.0),
        ];
        for (k, (out, x)) in ticks.iter().enumerate() {
            log.add(k as f64 * dt, dt, out, &r(*x));
        }
        let c = log.contacts();
        assert_eq!(c.len(), 2, "{c:?}");
        assert!((c[0].touch_s - 1.5e-3).abs() < 1e-12);
        assert!((c[0].separation_s.unwrap() - 2.25e-3).abs() < 1e-12);
        assert_eq!(c[0].peak_force_n, 1300.0);
        assert!((c[1].touch_s - 4.1e-3).abs() < 1e-12);
        assert!((c[1].separation_s.unwrap() - 4.6e-3).abs() < 1e-12);
        assert_eq!(c[1].peak_force_n, 700.0);
        // First contact: ticks 1 and 2 (peak 9 at the end of tick 2).
        assert_eq!(log.first_contact().peak_nm[6], 9.0);
        assert!((log.first_contact().time_s[6] - 3e-3).abs() < 1e-12);
        // First hit: ticks 1..=3 (the re-strike's tick 4 excluded).
        assert_eq!(log.first_hit().peak_nm[6], 10.0);
        assert!((log.first_hit().time_s[6] - 4e-3).abs() < 1e-12);
    }

    /// A contact that begins and ends within one tick, then one that stays: both counted, the
    /// second open.
    #[test]
    fn contacts_within_a_tick_are_counted() {
        let mut log = ContactLog::default();
        let out = tick(&[0.1e-3, 0.7e-3], &[0.3e-3], true, 50.0);
        log.add(0.0, 1e-3, &out, &[1.0; DOF]);
        let c = log.contacts();
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].separation_s, Some(0.3e-3));
        assert_eq!(c[1].touch_s, 0.7e-3);
        assert_eq!(c[1].separation_s, None);
        assert_eq!(log.first_contact().peak_nm[0], 1.0);
    }
}
