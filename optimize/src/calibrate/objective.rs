//! The objective at one point: the target figures and the logs' residuals, and their sum.

use hammer_env::config::ConfigSource;
use hammer_env::franka_log::FrankaLog;

use super::keys::source_at;
use super::logs::{log_residuals, simulate_log};
use super::spec::CalibrationSpec;
use super::targets::{figures, residuals};
use crate::error::Error;

/// The model at one point: every target's figure ([`figures`]), the residuals of the fitted
/// targets and the logs, and each log's RMS normalized error.
pub(super) struct Evaluation {
    pub(super) figures: Vec<f64>,
    pub(super) residuals: Vec<f64>,
    pub(super) log_rms: Vec<f64>,
}

pub(super) fn evaluate(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
    logs: &[FrankaLog],
    fitted_only: bool,
) -> Result<Evaluation, Error> {
    let figures = figures(spec, base, values, fitted_only)?;
    let mut residuals = residuals(spec, &figures);
    let mut log_rms = Vec::with_capacity(logs.len());
    if !logs.is_empty() {
        let source = source_at(spec, base, values)?;
        for (l, logged) in spec.log.iter().zip(logs) {
            let (sim, trigger) = simulate_log(&source, l)?;
            log_rms.push(log_residuals(l, logged, &sim, trigger, &mut residuals));
        }
    }
    Ok(Evaluation {
        figures,
        residuals,
        log_rms,
    })
}

/// The objective: the sum of squared residuals (`+inf` for a failed setup or a missing figure).
pub(super) fn objective(e: &Result<Evaluation, Error>) -> f64 {
    match e {
        Ok(e) => {
            let v: f64 = e.residuals.iter().map(|r| r * r).sum();
            if v.is_finite() { v } else { f64::INFINITY }
        }
        Err(_) => f64::INFINITY,
    }
}
