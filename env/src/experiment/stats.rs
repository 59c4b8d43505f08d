//! Statistics of a [`Comparison`]: per preset, the mean and standard deviation of each figure
//! over its trials.

use serde::Serialize;

use super::Comparison;
use crate::model::DOF;
use crate::trial::TrialResult;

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
    /// Mean and std per joint of the peak over the first contact, touch to separation
    /// ([`crate::metrics::StrikeMetrics::first_contact`], N m).
    pub first_contact_mean: [f64; DOF],
    /// Its standard deviation (N m).
    pub first_contact_std: [f64; DOF],
    /// Mean and std per joint of the peak over the first hit, touch to the next touch
    /// ([`crate::metrics::StrikeMetrics::first_hit`], N m).
    pub first_hit_mean: [f64; DOF],
    /// Its standard deviation (N m).
    pub first_hit_std: [f64; DOF],
    /// Mean time per joint of the window peak after the first touch (ms).
    pub reaction_after_touch_ms: [f64; DOF],
    /// Mean number of head-plate contacts per trial (by the head's gap).
    pub contacts: f64,
    /// Mean delay of the M3 switch after the first contact tick (ms), over the trials with both.
    pub switch_delay_ms: Option<f64>,
    /// Trials whose M3 switch fired.
    pub switched: usize,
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
                let (mut first_contact_mean, mut first_contact_std) = ([0.0; DOF], [0.0; DOF]);
                let (mut first_hit_mean, mut first_hit_std) = ([0.0; DOF], [0.0; DOF]);
                let mut reaction_after_touch_ms = [0.0; DOF];
                for i in 0..DOF {
                    (first_contact_mean[i], first_contact_std[i]) =
                        mean_std(&col(&|t| t.metrics.first_contact.peak_nm[i]));
                    (first_hit_mean[i], first_hit_std[i]) =
                        mean_std(&col(&|t| t.metrics.first_hit.peak_nm[i]));
                    reaction_after_touch_ms[i] = mean_std(&col(&|t| {
                        t.metrics
                            .contacts
                            .first()
                            .map_or(f64::NAN, |c| (t.t_peak_reaction_s[i] - c.touch_s) * 1e3)
                    }))
                    .0;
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
                        first_contact_mean,
                        first_contact_std,
                        first_hit_mean,
                        first_hit_std,
                        reaction_after_touch_ms,
                        contacts: mean_std(&col(&|t| t.metrics.contacts.len() as f64)).0,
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
        self.count_trials(|t| t.metrics.contact_time_s.is_none())
    }

    /// Per preset, the trials that touched the load cell but never switched from M2 to M3 (the
    /// trigger never fired: the lift-up law of Eq. 25 never ran, the hammer was pressed on;
    /// `hammer experiment` warns about them).
    pub fn trials_without_switch(&self) -> Vec<(String, usize)> {
        self.count_trials(|t| t.metrics.contact_time_s.is_some() && t.t_switch.is_none())
    }

    /// Per preset, how many trials `pred` holds for (presets with none left out).
    fn count_trials(&self, pred: impl Fn(&TrialResult) -> bool) -> Vec<(String, usize)> {
        self.results
            .iter()
            .map(|(name, trials)| (name.clone(), trials.iter().filter(|t| pred(t)).count()))
            .filter(|(_, n)| *n > 0)
            .collect()
    }
}
