//! The target figures of the model at a point and their weighted relative errors.

use std::collections::BTreeMap;

use hammer_env::config::ConfigSource;
use hammer_env::experiment::{Experiment, PresetStats, Variant};

use super::keys::source_at;
use super::spec::{CalibrationSpec, Quantity, TargetFigure, Window};
use crate::error::Error;

/// Every target's model figure at `values` (NaN where a preset had no contact), or the error
/// that made the setup fail (an infeasible posture, a diverged strike). With `fitted_only`, the
/// predictions are not run (NaN): the search needs only the fitted targets' experiments.
pub fn figures(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
    fitted_only: bool,
) -> Result<Vec<f64>, Error> {
    let source = source_at(spec, base, values)?;
    let wanted = |t: &TargetFigure| t.fit || !fitted_only;
    let mut by_exp: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for t in spec.target.iter().filter(|t| wanted(t)) {
        let names = by_exp.entry(t.experiment.as_str()).or_default();
        for c in std::iter::once(&t.controller).chain(t.relative_to.iter()) {
            if !names.contains(c) {
                names.push(c.clone());
            }
        }
    }
    let mut stats: BTreeMap<(&str, String), PresetStats> = BTreeMap::new();
    for (exp, names) in &by_exp {
        let mut e = Experiment::load(&source, exp)?.with_presets(&source, names, &[])?;
        e.spec.trials = spec.search.trials;
        let seed = e.spec.seed;
        let run = e.run(seed, &Variant::nominal(), false, &mut |_, _| {})?;
        for (name, s) in run.stats() {
            stats.insert((exp, name), s);
        }
    }
    let figure = |t: &TargetFigure, controller: &str| -> f64 {
        let s = &stats[&(t.experiment.as_str(), controller.to_string())];
        match t.quantity {
            Quantity::Force => s.force.0,
            Quantity::Tau => {
                let j = t.joint.unwrap_or(7) - 1;
                match t.window {
                    Window::Reaction => s.reaction_mean[j],
                    Window::Strike => s.tau_mean[j],
                }
            }
        }
    };
    Ok(spec
        .target
        .iter()
        .map(|t| {
            if !wanted(t) {
                return f64::NAN;
            }
            let f = figure(t, &t.controller);
            match &t.relative_to {
                Some(r) => f / figure(t, r),
                None => f,
            }
        })
        .collect())
}

/// The weighted relative errors `sqrt(w) (model / target - 1)` of the fitted targets.
pub(super) fn residuals(spec: &CalibrationSpec, figures: &[f64]) -> Vec<f64> {
    spec.target
        .iter()
        .zip(figures)
        .filter(|(t, _)| t.fit)
        .map(|(t, &f)| t.weight.sqrt() * (f / t.value - 1.0))
        .collect()
}
