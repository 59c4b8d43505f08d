//! The report at the best point (each target's fit, each parameter's standard error and whether
//! the data identify it, the sensitivities) and its table.

use hammer_env::config::ConfigSource;
use hammer_env::franka_log::{FrankaLog, Signal};
use serde_json::{Value, json};

use super::logs::{log_pairs, log_samples, window_ticks};
use super::objective::evaluate;
use super::spec::CalibrationSpec;
use super::{IDENTIFIED_FRACTION, TARGET_UNCERTAINTY};
use crate::error::Error;

/// The report at the normalized point `best`: each target's fit, each parameter with its
/// standard error and whether the data identify it, and the sensitivity matrix.
pub fn report(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    logs: &[FrankaLog],
    best: &[f64],
    evaluations: usize,
    wall_s: f64,
) -> Result<Value, Error> {
    let values = spec.values(best);
    let at_best = evaluate(spec, base, &values, logs, false)?;
    let (figs, r0) = (&at_best.figures, &at_best.residuals);
    // Central differences of the residuals in the normalized coordinates (one-sided at a bound).
    let h = 0.02;
    let n = spec.parameter.len();
    let mut jac = vec![vec![0.0; n]; r0.len()];
    for j in 0..n {
        let (mut up, mut dn) = (best.to_vec(), best.to_vec());
        up[j] = (best[j] + h).min(1.0);
        dn[j] = (best[j] - h).max(0.0);
        let ru = evaluate(spec, base, &spec.values(&up), logs, true)?.residuals;
        let rd = evaluate(spec, base, &spec.values(&dn), logs, true)?.residuals;
        for (row, (u, d)) in jac.iter_mut().zip(ru.iter().zip(&rd)) {
            row[j] = (u - d) / (up[j] - dn[j]);
        }
    }
    // Each residual's uncertainty: a target's TARGET_UNCERTAINTY; a log sample's noise, scaled
    // as its residual is (so a log's weight cancels).
    let mut sigma = vec![TARGET_UNCERTAINTY; spec.target.iter().filter(|t| t.fit).count()];
    for l in &spec.log {
        let rows = log_samples(l);
        let s = (l.weight / rows as f64).sqrt() * l.noise;
        sigma.extend(std::iter::repeat_n(s, rows));
    }
    let fisher = nalgebra::DMatrix::from_fn(n, n, |a, b| {
        jac.iter()
            .zip(&sigma)
            .filter(|(_, s)| **s > 0.0)
            .map(|(row, s)| row[a] * row[b] / (s * s))
            .sum::<f64>()
    });
    let cov = (fisher + nalgebra::DMatrix::identity(n, n) * 1e-12).try_inverse();
    let params: Vec<Value> = spec
        .parameter
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let se = cov
                .as_ref()
                .map_or(f64::INFINITY, |c| c[(j, j)].max(0.0).sqrt());
            let on_bound = best[j] < 0.01 || best[j] > 0.99;
            let identified = se < IDENTIFIED_FRACTION && !on_bound;
            json!({
                "name": p.name, "keys": p.keys, "value": values[j],
                "lower": p.lower, "upper": p.upper, "log": p.log, "source": p.source,
                "normalized": best[j], "standard_error_normalized": se,
                "on_bound": on_bound, "identified": identified,
            })
        })
        .collect();
    let targets: Vec<Value> = spec
        .target
        .iter()
        .zip(figs)
        .map(|(t, &f)| {
            json!({
                "name": t.name, "experiment": t.experiment, "controller": t.controller,
                "relative_to": t.relative_to, "quantity": t.quantity, "joint": t.joint,
                "window": t.window, "paper": t.value, "model": f,
                "relative_error": f / t.value - 1.0, "fit": t.fit, "note": t.note,
            })
        })
        .collect();
    Ok(json!({
        "partial": false,
        "description": spec.description,
        "objective": r0.iter().map(|r| r * r).sum::<f64>(),
        "evaluations": evaluations,
        "wall_s": wall_s,
        "parameters": params,
        "targets": targets,
        "logs": spec.log.iter().zip(&at_best.log_rms).map(|(l, rms)| json!({
            "name": l.name, "file": l.file, "experiment": l.experiment,
            "controller": l.controller, "signals": l.signals, "joints": l.joints,
            "window_s": l.window_s, "weight": l.weight, "noise": l.noise,
            "samples": log_samples(l), "rms_normalized_error": rms,
        })).collect::<Vec<_>>(),
        "sensitivity": {
            "rows": sensitivity_rows(spec),
            "columns": spec.parameter.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
            "d_relative_error_d_normalized": jac,
            "assumed_target_uncertainty": TARGET_UNCERTAINTY,
            "identified_if_standard_error_below": IDENTIFIED_FRACTION,
        },
    }))
}

/// The names of the residuals, in order: the fitted targets', then per log each compared
/// sample's (`name: signal joint at +ms`).
fn sensitivity_rows(spec: &CalibrationSpec) -> Vec<String> {
    let mut rows: Vec<String> = spec
        .target
        .iter()
        .filter(|t| t.fit)
        .map(|t| t.name.clone())
        .collect();
    for l in &spec.log {
        let (from, to) = window_ticks(l);
        for (s, j) in log_pairs(l) {
            let sig = if s == Signal::Force {
                "force".to_string()
            } else {
                format!("{}{j}", s.name())
            };
            for off in from..=to {
                rows.push(format!("{}: {sig} at {:+} ms", l.name, off));
            }
        }
    }
    rows
}

/// The report as a table for the terminal.
pub fn table(report: &Value) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<34} {:>10} {:>10} {:>8}  fit",
        "target", "paper", "model", "error"
    );
    for t in report["targets"].as_array().into_iter().flatten() {
        let _ = writeln!(
            s,
            "{:<34} {:>10.3} {:>10.3} {:>+7.1}%  {}",
            t["name"].as_str().unwrap_or(""),
            t["paper"].as_f64().unwrap_or(f64::NAN),
            t["model"].as_f64().unwrap_or(f64::NAN),
            100.0 * t["relative_error"].as_f64().unwrap_or(f64::NAN),
            if t["fit"].as_bool() == Some(true) {
                "yes"
            } else {
                "predicted"
            }
        );
    }
    for l in report["logs"].as_array().into_iter().flatten() {
        let rms = l["rms_normalized_error"].as_f64().unwrap_or(f64::NAN);
        let noise = l["noise"].as_f64().unwrap_or(f64::NAN);
        // A trace error above the logs' noise: the search ended in a local minimum or the model
        // cannot match the log; the standard errors below are then local only.
        let warning = if rms > noise {
            format!(
                "  ABOVE the logs' noise ({:.2} %): a local minimum or a model that cannot \
                 match; try another seed or a larger budget",
                100.0 * noise
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{:<34} trace RMS error {:>6.2} % of the logged scale{warning}",
            format!("log {}", l["name"].as_str().unwrap_or("")),
            100.0 * rms
        );
    }
    let _ = writeln!(
        s,
        "\n{:<34} {:>12} {:>24}  {:>8} identified",
        "parameter", "value", "bounds", "s.e."
    );
    for p in report["parameters"].as_array().into_iter().flatten() {
        let _ = writeln!(
            s,
            "{:<34} {:>12.5} [{:>10.4}, {:>10.4}]  {:>8.3} {}{}",
            p["name"].as_str().unwrap_or(""),
            p["value"].as_f64().unwrap_or(f64::NAN),
            p["lower"].as_f64().unwrap_or(f64::NAN),
            p["upper"].as_f64().unwrap_or(f64::NAN),
            p["standard_error_normalized"].as_f64().unwrap_or(f64::NAN),
            if p["identified"].as_bool() == Some(true) {
                "yes"
            } else {
                "NO"
            },
            if p["on_bound"].as_bool() == Some(true) {
                " (on a bound)"
            } else {
                ""
            },
        );
    }
    s
}
