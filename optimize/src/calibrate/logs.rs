//! The logged strikes: read and checked, simulated and aligned at the first contact, and their
//! normalized trace errors.

use std::path::Path;

use hammer_env::config::ConfigSource;
use hammer_env::experiment::Experiment;
use hammer_env::franka_log::{FrankaLog, PERIOD_S, Signal};
use hammer_env::sim::PULSE_THRESHOLD_N;
use hammer_env::trial::{Trial, Variation};

use super::spec::{CalibrationSpec, LogTarget};
use crate::error::Error;

/// The logs of `spec`, read (a relative path from `spec_dir`) and checked against their
/// targets on `base`: the compared columns present, the first contact found (by the rule of the
/// module's doc, with the controller's trigger of `base`) and the window inside the log.
pub fn load_logs(
    spec: &CalibrationSpec,
    spec_dir: &Path,
    base: &ConfigSource,
) -> Result<Vec<FrankaLog>, Error> {
    let presets = hammer_env::controller::load_presets(base)?;
    spec.log
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let path = if l.file.is_absolute() {
                l.file.clone()
            } else {
                spec_dir.join(&l.file)
            };
            let log = FrankaLog::read(&path)?;
            let bad = |key: &str, m: String| Error::from(hammer_env::Error::config(&path, key, m));
            if l.signals.contains(&Signal::Force) && log.force.is_none() {
                return Err(bad(
                    "column force",
                    format!(
                        "log[{i}] ({:?}) compares the force: expected a force column",
                        l.name
                    ),
                ));
            }
            let trigger = presets
                .get(&l.controller)
                .map(|p| p.trigger_nm)
                .ok_or_else(|| {
                    bad(
                        "controller",
                        format!(
                            "log[{i}]: no preset named {:?} in the configs",
                            l.controller
                        ),
                    )
                })?;
            let Some(c) = contact_tick(&log, log.force.is_some(), trigger) else {
                return Err(bad(
                    "<rows>",
                    format!(
                        "found no contact to align on: no force above {PULSE_THRESHOLD_N} N, or \
                         (without a force column) no |tau_ext_hat_filtered7| above the trigger \
                         {trigger} N m"
                    ),
                ));
            };
            let (from, to) = window_ticks(l);
            if (c as i64 + from) < 0 || (c as i64 + to) >= log.len() as i64 {
                return Err(bad(
                    "<rows>",
                    format!(
                        "log[{i}].window_s {:?} about the contact at {} s reaches outside the \
                         log ({} s to {} s)",
                        l.window_s,
                        log.time[c],
                        log.time[0],
                        log.time[log.len() - 1]
                    ),
                ));
            }
            Ok(log)
        })
        .collect()
}

/// The first contact tick of a log: by the force if `by_force`, else by the joint-7 trigger.
fn contact_tick(log: &FrankaLog, by_force: bool, trigger_nm: f64) -> Option<usize> {
    if by_force {
        log.first_contact(PULSE_THRESHOLD_N)
    } else {
        log.first_trigger(trigger_nm)
    }
}

/// The compared (signal, joint) pairs of a log, in residual order (the force once).
pub(super) fn log_pairs(l: &LogTarget) -> Vec<(Signal, usize)> {
    l.signals
        .iter()
        .flat_map(|&s| {
            let joints: &[usize] = if s == Signal::Force { &[7] } else { &l.joints };
            joints.iter().map(move |&j| (s, j))
        })
        .collect()
}

/// The number of compared samples of a log (its residuals).
pub(super) fn log_samples(l: &LogTarget) -> usize {
    let (from, to) = window_ticks(l);
    log_pairs(l).len() * (to - from + 1) as usize
}

/// The window's first and last tick about the contact.
pub(super) fn window_ticks(l: &LogTarget) -> (i64, i64) {
    let t = |s: f64| (s / PERIOD_S).round() as i64;
    (t(l.window_s[0]), t(l.window_s[1]))
}

/// The simulated counterpart of log target `l` on `source`: the experiment's trial with its
/// preset, without trial variation, as a log, run until the log's window has passed the first
/// contact (or to the trial's end); and the preset's trigger (N m).
pub fn simulate_log(source: &ConfigSource, l: &LogTarget) -> Result<(FrankaLog, f64), Error> {
    let mut e = Experiment::load(source, &l.experiment)?.with_presets(
        source,
        std::slice::from_ref(&l.controller),
        &[],
    )?;
    e.spec.variation = Variation {
        q_noise_rad: 0.0,
        qd_noise_rad_s: 0.0,
        target_error_m: 0.0,
    };
    let preset = e.presets[0].clone();
    let exp = e.for_preset(&preset)?;
    let mut trial = Trial::new(
        exp.sim.clone(),
        &exp.plan,
        &exp.spec.variation,
        preset.clone(),
        e.spec.seed,
        true,
    )?;
    // Both alignment rules (force, trigger) fire within a few ticks of the first contact.
    let tail = l.window_s[1].max(0.0) + 0.01;
    let mut contact = None;
    while !trial.is_done() {
        let row = trial.step(0.0)?;
        if contact.is_none() && row.out.force_peak > PULSE_THRESHOLD_N {
            contact = Some(row.t);
        }
        if contact.is_some_and(|c| row.t > c + tail) {
            break;
        }
    }
    Ok((
        FrankaLog::from_rows(&trial.finish().rows),
        preset.trigger_nm,
    ))
}

/// One log's residuals `sqrt(w / N) (sim - logged) / scale` over its compared samples (appended
/// to `out`; NaN where the simulation has no contact or ends early) and their RMS normalized
/// error.
pub(super) fn log_residuals(
    l: &LogTarget,
    logged: &FrankaLog,
    sim: &FrankaLog,
    trigger_nm: f64,
    out: &mut Vec<f64>,
) -> f64 {
    let by_force = logged.force.is_some();
    let cl = contact_tick(logged, by_force, trigger_nm).expect("checked by load_logs") as i64;
    let cs = contact_tick(sim, by_force, trigger_nm).map(|c| c as i64);
    let (from, to) = window_ticks(l);
    let n = log_samples(l) as f64;
    let w = (l.weight / n).sqrt();
    let mut sum = 0.0;
    for (s, j) in log_pairs(l) {
        let logged_at = |off: i64| logged.value(s, j, (cl + off) as usize).expect("checked");
        let scale = (from..=to).map(|o| logged_at(o).abs()).fold(1e-9, f64::max);
        for off in from..=to {
            let sim_at = cs
                .map(|c| c + off)
                .filter(|&k| k >= 0 && (k as usize) < sim.len())
                .and_then(|k| sim.value(s, j, k as usize))
                .unwrap_or(f64::NAN);
            let e = (sim_at - logged_at(off)) / scale;
            sum += e * e;
            out.push(w * e);
        }
    }
    (sum / n).sqrt()
}
