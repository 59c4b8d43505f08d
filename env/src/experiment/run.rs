//! Running an experiment: its trials, every preset's, the ablations and the force-matched
//! reference, into a [`Comparison`].

use super::{Experiment, Variant};
use crate::controller::ControllerParams;
use crate::error::{Error, Result};
use crate::trial::{Trial, TrialResult};

/// The trials of every preset of one run.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Experiment name.
    pub experiment: String,
    /// The model variant.
    pub variant: Variant,
    /// The base seed.
    pub seed: u64,
    /// The planned impact time `T_h` (s).
    pub t_h: f64,
    /// Per preset, in order: its name and trials.
    pub results: Vec<(String, Vec<TrialResult>)>,
}

impl Experiment {
    /// Runs trial `trial` of `params` under `variant` with base seed `seed` (the trial's random
    /// numbers are drawn from `seed + trial`: common random numbers across the presets); keeps
    /// the trace if `keep_trace`. The plan is this experiment's: see [`Self::for_preset`] for a
    /// preset with its own strike speed.
    pub fn run_trial(
        &self,
        params: &ControllerParams,
        trial: usize,
        seed: u64,
        variant: &Variant,
        keep_trace: bool,
    ) -> Result<TrialResult> {
        let mut cfg = self.sim.clone();
        let mut params = params.clone();
        variant.apply(&mut cfg, &mut params)?;
        let seed = seed.wrapping_add(trial as u64);
        let mut t = Trial::new(
            cfg,
            &self.plan,
            &self.spec.variation,
            params,
            seed,
            keep_trace,
        )?;
        while !t.is_done() {
            t.step(0.0)?;
        }
        Ok(t.finish())
    }

    /// Runs every preset's trials under `variant`; `progress(done, total)` after each trial.
    pub fn run(
        &self,
        seed: u64,
        variant: &Variant,
        keep_trace: bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Comparison> {
        let total = self.presets.len() * self.spec.trials;
        let mut done = 0;
        let mut results = Vec::new();
        for p in &self.presets {
            let mut trials = Vec::new();
            let exp = self.for_preset(p)?;
            for k in 0..self.spec.trials {
                trials.push(exp.run_trial(p, k, seed, variant, keep_trace)?);
                done += 1;
                progress(done, total);
            }
            results.push((p.name.clone(), trials));
        }
        Ok(Comparison {
            experiment: self.name.clone(),
            variant: variant.clone(),
            seed,
            t_h: self.plan.timing.t_h,
            results,
        })
    }

    /// The ablations of `hammer experiment --ablate` after the nominal comparison `nominal`:
    /// each of [`Variant::ablations`] but the nominal, the pulse delayed by the first preset's
    /// mean contact delay after `T_h` (the contact comes later than planned: the PD lags), and,
    /// with two presets or more, the first struck at the last one's force
    /// ([`Self::at_matched_force`], within 0.5 %). Returns the runs, `nominal` first, for
    /// [`super::ablation_table`]; `progress(label, done, total)` reports on each run.
    pub fn ablate(
        &self,
        seed: u64,
        nominal: Comparison,
        progress: &mut dyn FnMut(&str, usize, usize),
    ) -> Result<Vec<Comparison>> {
        let delay_ms = nominal.stats().first().map_or(0.0, |s| s.1.contact_ms);
        let mut variants = Variant::ablations();
        if delay_ms.is_finite() {
            variants.push(Variant {
                name: format!("pulse delayed {delay_ms:+.1} ms"),
                pulse_delay_s: delay_ms * 1e-3,
                ..Variant::nominal()
            });
        }
        let mut runs = vec![nominal];
        for v in variants.into_iter().skip(1) {
            let label = v.name.clone();
            runs.push(self.run(seed, &v, false, &mut |d, t| progress(&label, d, t))?);
        }
        if self.presets.len() > 1 {
            let matched = self
                .at_matched_force(seed, &runs[0], 0.005, &mut |d, t| progress("matched", d, t))?;
            runs.push(matched);
        }
        Ok(runs)
    }

    /// The first preset struck at the speed where it delivers the last preset's mean peak force
    /// (within `tolerance`, relative; up to four proportional corrections of the speed, the peak
    /// force growing nearly linearly with it), beside the last preset, on the same seeded
    /// trials: the compared preset's effect at equal force, and the first preset's from the
    /// softer (or harder) hit alone. `nominal` is this experiment's nominal comparison; the
    /// result's variant is named with the speed found.
    pub fn at_matched_force(
        &self,
        seed: u64,
        nominal: &Comparison,
        tolerance: f64,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Comparison> {
        let stats = nominal.stats();
        let (Some((_, first)), Some((_, last))) = (stats.first(), stats.last()) else {
            return Err(Error::InvalidArgument {
                what: "at_matched_force".into(),
                message: "expected a comparison with presets".into(),
            });
        };
        let (reference, compared) = (&self.presets[0], &self.presets[self.presets.len() - 1]);
        let (target, mut force) = (last.force.0, first.force.0);
        let mut speed = reference.speed.unwrap_or(self.spec.plan.face_speed());
        let mut exp = self.clone();
        let mut run = nominal.clone();
        for _ in 0..4 {
            if (force / target - 1.0).abs() <= tolerance {
                break;
            }
            speed *= target / force;
            let mut slow = reference.clone();
            slow.speed = Some(speed);
            exp.presets = vec![slow, compared.clone()];
            run = exp.run(seed, &Variant::nominal(), false, progress)?;
            force = run.stats()[0].1.force.0;
        }
        run.variant.name = format!(
            "{} at {}'s force ({speed:.3} m/s)",
            reference.name, compared.name
        );
        Ok(run)
    }
}
