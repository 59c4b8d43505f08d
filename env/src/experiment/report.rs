//! What a [`Comparison`] reports: `summary.json`, the text table, the ablation table and the
//! files of `hammer experiment --out` (the summary, one trace per trial, the figure).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{Value, json};

use super::Comparison;
use super::stats::PresetStats;
use crate::controller::Timing;
use crate::error::Result;
use crate::model::DOF;
use crate::trace::{write_atomic, write_json};
use crate::trial::{ExpRow, IMPULSE_WINDOW_S, REACTION_WINDOW_S};

impl Comparison {
    /// `summary.json`: `experiment`, `trials`, `seed`, `variant`, `windows` (the rule of each
    /// windowed figure, in words), and per preset `peak_tau_Nm` (the reaction peaks, over
    /// [`REACTION_WINDOW_S`] from the first contact: the documented rule every reported peak
    /// uses), `peak_tau_strike_Nm` (over M2 and M3), `peak_force_N`, `impulse_Ns`,
    /// `peak_tau_ext_Nm`, `switch_delay_ms` and `contact_after_T_h_ms`.
    pub fn summary_json(&self) -> Value {
        let trials = self.results.first().map(|r| r.1.len()).unwrap_or(0);
        let mut ctrls = serde_json::Map::new();
        let missed: std::collections::BTreeMap<String, usize> =
            self.trials_without_contact().into_iter().collect();
        let unswitched: std::collections::BTreeMap<String, usize> =
            self.trials_without_switch().into_iter().collect();
        for (name, s) in self.stats() {
            let no_contact = missed.get(&name).copied().unwrap_or(0);
            let no_switch = unswitched.get(&name).copied().unwrap_or(0);
            let per_trial = self.per_trial(&name);
            ctrls.insert(
                name,
                json!({
                    "peak_tau_Nm": {"mean": s.reaction_mean, "std": s.reaction_std},
                    "peak_tau_strike_Nm": {"mean": s.tau_mean, "std": s.tau_std},
                    "peak_force_N": {"mean": s.force.0, "std": s.force.1},
                    "impulse_Ns": {"mean": s.impulse.0, "std": s.impulse.1},
                    "peak_tau_ext_Nm": {"mean": s.tau_ext_mean},
                    "switch_delay_ms": s.switch_delay_ms,
                    "contact_after_T_h_ms": s.contact_ms,
                    "trials_without_contact": no_contact,
                    "trials_without_switch": no_switch,
                    "peak_tau_first_contact_Nm": {
                        "mean": s.first_contact_mean, "std": s.first_contact_std
                    },
                    "peak_tau_first_hit_Nm": {"mean": s.first_hit_mean, "std": s.first_hit_std},
                    "peak_tau_after_touch_ms": s.reaction_after_touch_ms,
                    "contacts": s.contacts,
                    "per_trial": per_trial,
                }),
            );
        }
        json!({
            "experiment": self.experiment,
            "trials": trials,
            "seed": self.seed,
            "variant": self.variant.name,
            "windows": {
                "peak_tau_Nm": format!(
                    "peak |tau_J - g| per joint from the first contact tick for {} ms",
                    REACTION_WINDOW_S * 1e3
                ),
                "peak_tau_strike_Nm": "peak |tau_J - g| per joint over M2 and M3",
                "peak_tau_first_contact_Nm": "peak |tau_J - g| per joint from the first \
                    touch's tick to its separation's tick (contacts by the head's gap)",
                "peak_tau_first_hit_Nm": "peak |tau_J - g| per joint from the first touch's \
                    tick to the tick before the next touch (the first hit without a re-strike)",
                "peak_tau_after_touch_ms": "mean time of the peak_tau_Nm peak after the first \
                    touch (tau_J at its tick's end)",
                "peak_tau_ext_Nm": "peak |tau_ext_hat| per joint over M2 and M3",
                "impulse_Ns": format!(
                    "load-cell impulse from the first contact tick for {} ms",
                    IMPULSE_WINDOW_S * 1e3
                ),
            },
            "controllers": Value::Object(ctrls),
        })
    }

    /// Per trial of preset `name`: its contacts (touch and separation times after the first
    /// touch, ms; peak force, N) and per joint the first-contact, first-hit and window peaks
    /// (N m) with their times after the first touch (ms).
    fn per_trial(&self, name: &str) -> Value {
        let Some((_, trials)) = self.results.iter().find(|(n, _)| n == name) else {
            return Value::Null;
        };
        let rows: Vec<Value> = trials
            .iter()
            .map(|t| {
                let t0 = t.metrics.contacts.first().map_or(f64::NAN, |c| c.touch_s);
                let ms = |x: f64| (x - t0) * 1e3;
                let times = |ts: &[f64; crate::model::DOF]| ts.map(ms);
                json!({
                    "first_touch_s": t.metrics.contacts.first().map(|c| c.touch_s),
                    "contacts": t.metrics.contacts.iter().map(|c| json!({
                        "touch_ms": ms(c.touch_s),
                        "separation_ms": c.separation_s.map(ms),
                        "peak_force_N": c.peak_force_n,
                    })).collect::<Vec<_>>(),
                    "peak_tau_first_contact_Nm": t.metrics.first_contact.peak_nm,
                    "peak_tau_first_contact_ms": times(&t.metrics.first_contact.time_s),
                    "peak_tau_first_hit_Nm": t.metrics.first_hit.peak_nm,
                    "peak_tau_first_hit_ms": times(&t.metrics.first_hit.time_s),
                    "peak_tau_Nm": t.peak_tau_reaction_nm,
                    "peak_tau_ms": times(&t.t_peak_reaction_s),
                })
            })
            .collect();
        Value::Array(rows)
    }

    /// The human-readable table: the reaction peaks ([`TrialResult::peak_tau_reaction_nm`],
    /// `summary.json`'s `peak_tau_Nm`) of joints 2, 4, 7, force and impulse (mean ± std), then
    /// the relative change of each preset against the first; then the same joints' peaks over M2
    /// and M3 (`peak_tau_strike_Nm`) and their changes.
    pub fn table(&self) -> String {
        let stats = self.stats();
        let base_len = stats.first().map_or(0, |(b, _)| b.len() + 1);
        let w = stats
            .iter()
            .map(|(n, _)| n.len() + base_len)
            .chain([6])
            .max()
            .unwrap_or(6);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "peak_tau_Nm: peak |tau_J - g| within {:.0} ms of the first contact (impulse: {:.0} ms)",
            REACTION_WINDOW_S * 1e3,
            IMPULSE_WINDOW_S * 1e3
        );
        let _ = writeln!(
            s,
            "{:<w$} {:>15} {:>15} {:>15} {:>17} {:>17} {:>9} {:>9}",
            "ctrl",
            "|tau2-g| N m",
            "|tau4-g| N m",
            "|tau7-g| N m",
            "peak force N",
            "impulse N s",
            "switch",
            "contact"
        );
        for (name, st) in &stats {
            let pm = |i: usize| format!("{:.2} ± {:.2}", st.reaction_mean[i], st.reaction_std[i]);
            let _ = writeln!(
                s,
                "{:<w$} {:>15} {:>15} {:>15} {:>17} {:>17} {:>9} {:>9}",
                name,
                pm(1),
                pm(3),
                pm(6),
                format!("{:.1} ± {:.1}", st.force.0, st.force.1),
                format!("{:.4} ± {:.4}", st.impulse.0, st.impulse.1),
                st.switch_delay_ms
                    .map(|d| format!("+{d:.1} ms"))
                    .unwrap_or_else(|| "none".into()),
                format!("T_h{:+.1} ms", st.contact_ms),
            );
        }
        let rel = |x: f64, r: f64| format!("{:+.1} %", 100.0 * (x - r) / r);
        if let Some((base, b)) = stats.first() {
            for (name, st) in stats.iter().skip(1) {
                let _ = writeln!(
                    s,
                    "{:<w$} {:>15} {:>15} {:>15} {:>17} {:>17}",
                    format!("{name}/{base}"),
                    rel(st.reaction_mean[1], b.reaction_mean[1]),
                    rel(st.reaction_mean[3], b.reaction_mean[3]),
                    rel(st.reaction_mean[6], b.reaction_mean[6]),
                    rel(st.force.0, b.force.0),
                    rel(st.impulse.0, b.impulse.0),
                );
            }
        }
        let _ = writeln!(
            s,
            "peak_tau_first_hit_Nm: peak |tau_J - g| from the first touch to the next (contacts by \
             the head's gap); the window peak's time after the first touch"
        );
        for (name, st) in &stats {
            let pm = |i: usize| format!("{:.2} ± {:.2}", st.first_hit_mean[i], st.first_hit_std[i]);
            let _ = writeln!(
                s,
                "{:<w$} {:>15} {:>15} {:>15} {:>9.1} contacts, j7 window peak at +{:.1} ms",
                name,
                pm(1),
                pm(3),
                pm(6),
                st.contacts,
                st.reaction_after_touch_ms[6],
            );
        }
        joint_ratios(&mut s, &stats, w, |st| &st.first_hit_mean);
        let _ = writeln!(
            s,
            "peak_tau_strike_Nm: peak |tau_J - g| over M2 and M3 (with the strike's tracking)"
        );
        for (name, st) in &stats {
            let pm = |i: usize| format!("{:.2} ± {:.2}", st.tau_mean[i], st.tau_std[i]);
            let _ = writeln!(s, "{:<w$} {:>15} {:>15} {:>15}", name, pm(1), pm(3), pm(6));
        }
        joint_ratios(&mut s, &stats, w, |st| &st.tau_mean);
        s
    }

    /// Writes `summary.json`, `trace_<preset>_<k>.csv` and `figure.svg` into `dir`.
    pub fn write(&self, dir: &Path, timing: &Timing) -> Result<()> {
        write_json(&dir.join("summary.json"), &self.summary_json())?;
        for (name, trials) in &self.results {
            for (k, t) in trials.iter().enumerate() {
                write_trace(&dir.join(format!("trace_{name}_{}.csv", k + 1)), &t.rows)?;
            }
        }
        write_atomic(
            &dir.join("figure.svg"),
            self.figure(timing).to_svg().as_bytes(),
        )
    }
}

/// The table's rows `name/base` of joints 2, 4, 7: each preset's `figure` against the first's, in
/// per cent, in columns of width `w`.
fn joint_ratios(
    s: &mut String,
    stats: &[(String, PresetStats)],
    w: usize,
    figure: impl Fn(&PresetStats) -> &[f64; DOF],
) {
    let Some((base, b)) = stats.first() else {
        return;
    };
    let rel = |x: f64, r: f64| format!("{:+.1} %", 100.0 * (x - r) / r);
    for (name, st) in stats.iter().skip(1) {
        let r = |i: usize| rel(figure(st)[i], figure(b)[i]);
        let _ = writeln!(
            s,
            "{:<w$} {:>15} {:>15} {:>15}",
            format!("{name}/{base}"),
            r(1),
            r(3),
            r(6)
        );
    }
}

/// Per-tick trace of a trial ([`crate::trace::trace_csv`]'s layout).
pub fn write_trace(path: &Path, rows: &[ExpRow]) -> Result<()> {
    crate::trace::write_trace(path, rows.iter().map(crate::trace::TraceTick::from))
}

/// The ablation table: per variant, the reference and last preset's joint-7 and joint-4 peaks
/// (over [`REACTION_WINDOW_S`] from the first contact, as `summary.json`'s `peak_tau_Nm`), the
/// relative change (the effect's size) and the delivered force and impulse change.
pub fn ablation_table(runs: &[Comparison]) -> (String, Value) {
    let mut s = String::new();
    let mut rows = Vec::new();
    let _ = writeln!(
        s,
        "{:<30} {:>10} {:>10} {:>9} {:>10} {:>10} {:>9} {:>9} {:>9}",
        "variant",
        "ref tau7",
        "cmp tau7",
        "d tau7",
        "ref tau4",
        "cmp tau4",
        "d tau4",
        "d force",
        "d impulse"
    );
    for run in runs {
        let st = run.stats();
        let (Some((rn, r)), Some((cn, c))) = (st.first(), st.last()) else {
            continue;
        };
        let rel = |x: f64, y: f64| 100.0 * (x - y) / y;
        let _ = writeln!(
            s,
            "{:<30} {:>10.2} {:>10.2} {:>8.1}% {:>10.2} {:>10.2} {:>8.1}% {:>8.1}% {:>8.1}%",
            run.variant.name,
            r.reaction_mean[6],
            c.reaction_mean[6],
            rel(c.reaction_mean[6], r.reaction_mean[6]),
            r.reaction_mean[3],
            c.reaction_mean[3],
            rel(c.reaction_mean[3], r.reaction_mean[3]),
            rel(c.force.0, r.force.0),
            rel(c.impulse.0, r.impulse.0),
        );
        rows.push(json!({
            "variant": run.variant.name,
            "reference": rn, "compared": cn,
            "peak_tau7_Nm": [r.reaction_mean[6], c.reaction_mean[6]],
            "peak_tau4_Nm": [r.reaction_mean[3], c.reaction_mean[3]],
            "peak_force_N": [r.force.0, c.force.0],
            "impulse_Ns": [r.impulse.0, c.impulse.0],
            "change_tau7_pct": rel(c.reaction_mean[6], r.reaction_mean[6]),
            "change_tau4_pct": rel(c.reaction_mean[3], r.reaction_mean[3]),
            "change_force_pct": rel(c.force.0, r.force.0),
            "change_impulse_pct": rel(c.impulse.0, r.impulse.0),
        }));
    }
    (s, json!({ "ablations": rows }))
}
