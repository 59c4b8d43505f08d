//! The figure of a [`Comparison`] (the paper's Fig. 5-7): the joint torques of every trial and
//! the load-cell force (SVG).

use super::Comparison;
use crate::controller::Timing;
use crate::plot::{Figure, Panel, Series};
use crate::trial::ExpRow;

impl Comparison {
    /// The figure of Fig. 5-7: per preset, joints 2, 4, 7 measured `tau_J - g` (solid) and the
    /// command (dashed), the trials overlaid, each panel's title with the mean peak over the first
    /// hit and over the window (`peak_tau_first_hit_Nm`, `peak_tau_Nm`) and the window peak's
    /// time after the first touch; then the load-cell force of every preset.
    pub fn figure(&self, timing: &Timing) -> Figure {
        let (t0, t1) = (timing.t_h - 0.05, timing.t_h + 0.15);
        let mut panels = Vec::new();
        let stats = self.stats();
        for ((name, trials), (_, st)) in self.results.iter().zip(&stats) {
            for j in [1usize, 3, 6] {
                let mut series = Vec::new();
                for (k, tr) in trials.iter().enumerate() {
                    let rows: Vec<&ExpRow> =
                        tr.rows.iter().filter(|r| r.t >= t0 && r.t <= t1).collect();
                    let x: Vec<f64> = rows.iter().map(|r| r.t).collect();
                    // One legend entry per line style; the trials differ by colour.
                    let label = |what: &str| if k == 0 { what.into() } else { String::new() };
                    series.push(Series {
                        label: label("measured"),
                        x: x.clone(),
                        y: rows
                            .iter()
                            .map(|r| r.out.tau_j[j] - r.out.gravity[j])
                            .collect(),
                        dashed: false,
                        color: k,
                    });
                    series.push(Series {
                        label: label("command"),
                        x,
                        y: rows.iter().map(|r| r.out.tau_cmd[j]).collect(),
                        dashed: true,
                        color: k,
                    });
                }
                panels.push(Panel {
                    title: format!(
                        "{name}: joint {} (first hit {:.2}, window {:.2} N m at +{:.0} ms)",
                        j + 1,
                        st.first_hit_mean[j],
                        st.reaction_mean[j],
                        st.reaction_after_touch_ms[j]
                    ),
                    xlabel: "t (s)".into(),
                    ylabel: "tau_J - g (N m)".into(),
                    series,
                });
            }
        }
        let (f0, f1) = (timing.t_h - 0.005, timing.t_h + 0.025);
        let mut series = Vec::new();
        for (c, (name, trials)) in self.results.iter().enumerate() {
            for (k, tr) in trials.iter().enumerate() {
                let rows: Vec<&ExpRow> =
                    tr.rows.iter().filter(|r| r.t >= f0 && r.t <= f1).collect();
                series.push(Series {
                    label: if k == 0 { name.clone() } else { String::new() },
                    x: rows.iter().map(|r| r.t).collect(),
                    y: rows.iter().map(|r| r.out.force_peak).collect(),
                    dashed: c % 2 == 1,
                    color: c,
                });
            }
        }
        panels.push(Panel {
            title: "load-cell force (peak per tick)".into(),
            xlabel: "t (s)".into(),
            ylabel: "F (N)".into(),
            series,
        });
        Figure {
            title: format!(
                "{}: {} ({} trials overlaid, one colour each)",
                self.experiment,
                self.results
                    .iter()
                    .map(|r| r.0.as_str())
                    .collect::<Vec<_>>()
                    .join(" vs "),
                self.results.first().map(|r| r.1.len()).unwrap_or(0)
            ),
            panels,
            columns: 3,
        }
    }
}
