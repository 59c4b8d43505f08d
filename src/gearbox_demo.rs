//! `hammer gearbox-demo`: the 1-DOF pulse study of the gearbox (peak joint-7 sensor torque
//! against the feedforward pulse's amplitude and timing margin, for four gear settings and three
//! pulse modes, with a prescribed impulse and with a load-cell impact). Writes a table (CSV,
//! JSON) and a figure (SVG) and prints the nominal pulse's decomposition.

use std::path::PathBuf;

use hammer_env::plot::{Figure, Panel, Series};
use hammer_env::trace::{write_atomic, write_json};
use hammer_gearbox_bench::{Bench1Dof, FrictionSetting, Impact, PulseMode, SweepRow, pulse_sweep};

/// Options of `hammer gearbox-demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/gearbox_demo")]
    out: PathBuf,
}

pub fn run(a: Args) -> Result<(), hammer_env::Error> {
    let _lock = crate::common::lock_out(&a.out)?;
    let alphas = [0.0, 2.5, 5.0, 7.5, 10.0, 12.0];
    let margins = [0.0, 1.0, 2.0, 3.0, 5.0];
    let modes = [
        PulseMode::LimiterOn,
        PulseMode::TailCut,
        PulseMode::LimiterOff,
    ];
    let force = Bench1Dof::default();
    let cell = Bench1Dof {
        impact: Impact::LoadCell {
            stiffness: 3.0e6,
            lever: 0.25,
            approach_speed: 0.65,
            wrist_mass: 4.0,
        },
        ..Bench1Dof::default()
    };
    let mut rows = Vec::new();
    for bench in [force, cell] {
        rows.extend(pulse_sweep(
            &bench,
            &FrictionSetting::ALL,
            &modes,
            &alphas,
            &margins,
        ));
    }
    let mut csv = String::from(SweepRow::CSV_HEADER);
    csv.push('\n');
    for r in &rows {
        csv.push_str(&r.csv_line());
        csv.push('\n');
    }
    write_atomic(&a.out.join("pulse_sweep.csv"), csv.as_bytes())?;
    write_json(
        &a.out.join("pulse_sweep.json"),
        &serde_json::json!({ "rows": rows }),
    )?;
    write_atomic(
        &a.out.join("pulse_sweep.svg"),
        figure(&rows).to_svg().as_bytes(),
    )?;

    println!("alpha = 10 N m, margin = 2 ms: attenuation of the peak |tau_J| against no pulse");
    println!(
        "{:<12} {:<13} {:<12} {:>9} {:>9} {:>7} {:>8} {:>8} {:>8} {:>9}",
        "impact",
        "setting",
        "mode",
        "base N m",
        "peak N m",
        "atten%",
        "cmd pk",
        "cmd hit",
        "tail ms",
        "impulse%"
    );
    for r in rows
        .iter()
        .filter(|r| r.alpha_nm == 10.0 && r.margin_ms == 2.0)
    {
        println!(
            "{:<12} {:<13} {:<12} {:>9.2} {:>9.2} {:>7.1} {:>8.2} {:>8.2} {:>8.1} {:>9.2}",
            r.impact,
            r.setting,
            r.mode,
            r.baseline_peak_tau_j_nm,
            r.peak_tau_j_nm,
            r.attenuation_pct,
            r.peak_cmd_nm,
            r.cmd_at_contact_nm,
            r.tail_ms,
            r.impulse_change_pct
        );
    }
    println!(
        "{} rows: {}/pulse_sweep.{{csv,json,svg}}",
        rows.len(),
        a.out.display()
    );
    Ok(())
}

/// Peak sensor torque against the amplitude (margin 2 ms) and against the margin (alpha 10 N m),
/// for each gear setting, limiter on; one row of panels per impact model.
fn figure(rows: &[SweepRow]) -> Figure {
    let mut panels = Vec::new();
    for impact in ["force_pulse", "load_cell"] {
        for (by_alpha, title) in [
            (true, "against alpha (margin 2 ms)"),
            (false, "against margin (alpha 10 N m)"),
        ] {
            let series = FrictionSetting::ALL
                .iter()
                .enumerate()
                .map(|(c, s)| {
                    let pts: Vec<&SweepRow> = rows
                        .iter()
                        .filter(|r| {
                            r.impact == impact
                                && r.setting == s.name()
                                && r.mode == PulseMode::LimiterOn.name()
                        })
                        .filter(|r| {
                            if by_alpha {
                                r.margin_ms == 2.0
                            } else {
                                r.alpha_nm == 10.0
                            }
                        })
                        .collect();
                    Series {
                        label: s.name().to_string(),
                        x: pts
                            .iter()
                            .map(|r| if by_alpha { r.alpha_nm } else { r.margin_ms })
                            .collect(),
                        y: pts.iter().map(|r| r.peak_tau_j_nm).collect(),
                        dashed: false,
                        color: c,
                    }
                })
                .collect();
            panels.push(Panel {
                title: format!("{impact}: peak |tau_J| {title}"),
                xlabel: if by_alpha {
                    "pulse peak alpha (N m)".into()
                } else {
                    "timing margin (ms)".into()
                },
                ylabel: "peak |tau_J| (N m)".into(),
                series,
            });
        }
    }
    Figure {
        title: "Gearbox 1-DOF bench: the feedforward pulse (limiter on)".into(),
        panels,
        columns: 2,
    }
}
