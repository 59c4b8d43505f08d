//! What a joint's measured torque is made of, tick by tick: the paper's Eq. (25) lifting command,
//! the rest of the controller's command (M2's tracking PD and pulse, M3's ramped PD return to
//! `q_ini`), what the torque interface (limit, rate limiter) changed, and the reaction: the part
//! of `tau_J - g` beyond the command that went in, carried by the transmission from the impact
//! and the arm's motion.
//!
//! Per tick, with `tau_d` the command before the interface and `tau_cmd` after it:
//!
//! `tau_J - g = lift + return + interface + reaction`, `return = tau_d - lift`,
//! `interface = tau_cmd - tau_d`, `reaction = (tau_J - g) - tau_cmd`.
//!
//! The sum is exact by construction; what the split shows is where a peak comes from. Peaks are
//! reported over the experiments' documented reaction window (from the first contact tick for
//! [`REACTION_WINDOW_S`]) and after it until the end of the trial, where Eq. (25)'s return
//! dominates.

use std::fmt::Write as _;

use serde::Serialize;
use serde_json::{Value, json};

use crate::experiment::Comparison;
use crate::model::DOF;
use crate::plot::{Figure, Panel, Series};
use crate::sim::PULSE_THRESHOLD_N;
use crate::trial::{ExpRow, REACTION_WINDOW_S, contact_window_end, in_contact_window};

/// The components, in the order of [`Decomposition::components`].
pub const COMPONENTS: [&str; 5] = ["measured", "lift", "return", "interface", "reaction"];

/// One joint's torque over a trial, split by [`COMPONENTS`] (N m, per tick start).
#[derive(Clone, Debug, Serialize)]
pub struct Decomposition {
    /// Joint number (1..7).
    pub joint: usize,
    /// Tick start times (s).
    pub t: Vec<f64>,
    /// `tau_J - g` (N m).
    pub measured: Vec<f64>,
    /// Eq. (25)'s lifting term (N m).
    pub lift: Vec<f64>,
    /// The rest of the controller's command (N m).
    pub ret: Vec<f64>,
    /// What the torque interface added to the command (N m).
    pub interface: Vec<f64>,
    /// The measured torque beyond the command that went in (N m).
    pub reaction: Vec<f64>,
    /// The first contact tick's start (s), if the head touched the plate.
    pub t_contact: Option<f64>,
}

/// Per component: its value when the measured torque peaks in the reaction window, its own peak
/// `|x|` in the window, and after it (N m).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct ComponentPeaks {
    /// Value at the tick of the measured torque's peak `|tau_J - g|` in the window (signed).
    pub at_peak: f64,
    /// Peak `|x|` from the first contact tick for [`REACTION_WINDOW_S`].
    pub in_window: f64,
    /// Peak `|x|` after the window, to the trial's end.
    pub after_window: f64,
}

impl Decomposition {
    /// Splits joint `joint` (1..7) of a trial's trace.
    ///
    /// # Panics
    /// If `joint` is not in 1..=7 (a caller's bug: the CLI and Python check it first).
    pub fn new(rows: &[ExpRow], joint: usize) -> Self {
        assert!((1..=DOF).contains(&joint), "joint {joint} is not in 1..=7");
        let j = joint - 1;
        let measured: Vec<f64> = rows
            .iter()
            .map(|r| r.out.tau_j[j] - r.out.gravity[j])
            .collect();
        Self {
            joint,
            t: rows.iter().map(|r| r.t).collect(),
            lift: rows.iter().map(|r| r.lift[j]).collect(),
            ret: rows.iter().map(|r| r.tau_d[j] - r.lift[j]).collect(),
            interface: rows.iter().map(|r| r.out.tau_cmd[j] - r.tau_d[j]).collect(),
            reaction: rows
                .iter()
                .zip(&measured)
                .map(|(r, m)| m - r.out.tau_cmd[j])
                .collect(),
            measured,
            t_contact: rows
                .iter()
                .find(|r| r.out.force_peak > PULSE_THRESHOLD_N)
                .map(|r| r.t),
        }
    }

    /// The components' series, in the order of [`COMPONENTS`].
    pub fn components(&self) -> [&[f64]; 5] {
        [
            &self.measured,
            &self.lift,
            &self.ret,
            &self.interface,
            &self.reaction,
        ]
    }

    /// Whether the tick starting at `t` (s) lies in the reaction window (the rule of
    /// [`crate::trial::Trial`]'s reaction peaks, [`in_contact_window`]).
    fn in_window(&self, t: f64, period: f64) -> Option<bool> {
        let tc = self.t_contact?;
        Some(in_contact_window(t, tc, period, REACTION_WINDOW_S))
    }

    /// Each component's [`ComponentPeaks`], in the order of [`COMPONENTS`]; `None` without a
    /// contact.
    pub fn peaks(&self) -> Option<[ComponentPeaks; 5]> {
        self.t_contact?;
        let period = if self.t.len() > 1 {
            self.t[1] - self.t[0]
        } else {
            1e-3
        };
        let mut at = 0;
        let mut best = f64::NEG_INFINITY;
        for (k, (&t, &m)) in self.t.iter().zip(&self.measured).enumerate() {
            if self.in_window(t, period) == Some(true) && m.abs() > best {
                (best, at) = (m.abs(), k);
            }
        }
        let after_start = contact_window_end(self.t_contact?, period, REACTION_WINDOW_S);
        Some(self.components().map(|x| {
            let mut p = ComponentPeaks {
                at_peak: x[at],
                ..Default::default()
            };
            for (&t, &v) in self.t.iter().zip(x) {
                if self.in_window(t, period) == Some(true) {
                    p.in_window = p.in_window.max(v.abs());
                } else if t >= after_start {
                    p.after_window = p.after_window.max(v.abs());
                }
            }
            p
        }))
    }

    /// A panel of the components over `[t0, t1]` (s): the measured torque solid, the parts
    /// dashed.
    pub fn panel(&self, title: String, t0: f64, t1: f64) -> Panel {
        let keep: Vec<usize> = (0..self.t.len())
            .filter(|&k| self.t[k] >= t0 && self.t[k] <= t1)
            .collect();
        let x: Vec<f64> = keep.iter().map(|&k| self.t[k]).collect();
        let series = COMPONENTS
            .iter()
            .zip(self.components())
            .enumerate()
            .map(|(c, (name, y))| Series {
                label: (*name).into(),
                x: x.clone(),
                y: keep.iter().map(|&k| y[k]).collect(),
                dashed: c > 0,
                color: c,
            })
            .collect();
        Panel {
            title,
            xlabel: "t (s)".into(),
            ylabel: format!("joint {} (N m)", self.joint),
            series,
        }
    }
}

/// The decomposition of joint `joint` (1..7) in the first trial of every preset of `cmp`: a
/// table (per preset and component, the value at the measured peak in the reaction window and
/// the peaks in and after the window), its JSON (`decomposition_j<J>.json`) and a figure of the
/// components over `[T_h - 0.05, T_l]` (one panel per preset).
pub fn decompose_comparison(
    cmp: &Comparison,
    joint: usize,
    t0: f64,
    t1: f64,
) -> (String, Value, Figure) {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "joint {joint}, first trial of each preset: tau_J - g = lift + return + interface + \
         reaction (N m; window: {:.0} ms from the first contact)",
        REACTION_WINDOW_S * 1e3
    );
    let _ = writeln!(
        s,
        "{:<10} {:<10} {:>10} {:>10} {:>10}",
        "ctrl", "component", "at peak", "window", "after"
    );
    let mut presets = serde_json::Map::new();
    let mut panels = Vec::new();
    for (name, trials) in &cmp.results {
        let Some(trial) = trials.first() else {
            continue;
        };
        let d = Decomposition::new(&trial.rows, joint);
        let peaks = d.peaks();
        match &peaks {
            Some(p) => {
                for (c, pk) in COMPONENTS.iter().zip(p) {
                    let _ = writeln!(
                        s,
                        "{:<10} {:<10} {:>10.2} {:>10.2} {:>10.2}",
                        name, c, pk.at_peak, pk.in_window, pk.after_window
                    );
                }
            }
            None => {
                let _ = writeln!(s, "{name:<10} no contact");
            }
        }
        let peaks_json = peaks.map(|p| {
            COMPONENTS
                .iter()
                .zip(p)
                .map(|(c, pk)| ((*c).to_string(), json!(pk)))
                .collect::<serde_json::Map<_, _>>()
        });
        presets.insert(name.clone(), json!({ "peaks_Nm": peaks_json, "trace": d }));
        panels.push(d.panel(format!("{name}: joint {joint}"), t0, t1));
    }
    let json = json!({
        "experiment": cmp.experiment,
        "joint": joint,
        "rule": "tau_J - g = lift (Eq. 25's lifting term) + return (the rest of the command: \
                 M2's PD and pulse, M3's ramped PD to q_ini) + interface (torque limit and \
                 rate limiter) + reaction (the measured torque beyond the command)",
        "window": format!("from the first contact tick for {} ms", REACTION_WINDOW_S * 1e3),
        "presets": Value::Object(presets),
    });
    let figure = Figure {
        title: format!(
            "{}: joint {joint}, measured (solid) and its parts (dashed), first trial",
            cmp.experiment
        ),
        columns: panels.len().clamp(1, 3),
        panels,
    };
    (s, json, figure)
}
