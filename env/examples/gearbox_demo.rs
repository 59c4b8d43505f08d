//! Peak joint-7 sensor torque against the feedforward pulse's amplitude and timing margin, at
//! equal impact, for four gear settings (1-DOF bench of `hammer_env::gearbox::bench1dof`).
//!
//! `cargo run --release -p hammer-env --example gearbox_demo [OUT_DIR]` writes
//! `OUT_DIR/pulse_sweep.csv` and `OUT_DIR/pulse_sweep.json` (default `out/gearbox_demo`) and
//! prints the nominal-pulse decomposition (alpha = 10 N m, margin 2 ms).

use hammer_env::gearbox::bench1dof::{Bench1Dof, FrictionSetting, Impact, PulseMode, pulse_sweep};
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "out/gearbox_demo".to_owned());
    std::fs::create_dir_all(&out)?;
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
    let mut csv = std::fs::File::create(format!("{out}/pulse_sweep.csv"))?;
    writeln!(
        csv,
        "{}",
        hammer_env::gearbox::bench1dof::SweepRow::CSV_HEADER
    )?;
    for r in &rows {
        writeln!(csv, "{}", r.csv_line())?;
    }
    std::fs::write(
        format!("{out}/pulse_sweep.json"),
        serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))?,
    )?;
    println!("alpha = 10 N m, margin = 2 ms (attenuation of peak |tau_J| against no pulse)");
    println!(
        "{:<12} {:<13} {:<12} {:>9} {:>9} {:>8} {:>8} {:>8} {:>7} {:>9}",
        "impact",
        "setting",
        "mode",
        "base_Nm",
        "peak_Nm",
        "atten%",
        "cmd_pk",
        "cmd_hit",
        "tail_ms",
        "impulse%"
    );
    for r in rows
        .iter()
        .filter(|r| r.alpha_nm == 10.0 && r.margin_ms == 2.0)
    {
        println!(
            "{:<12} {:<13} {:<12} {:>9.2} {:>9.2} {:>8.2} {:>8.2} {:>8.2} {:>7.1} {:>9.2}",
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
        "{} rows written to {out}/pulse_sweep.{{csv,json}}",
        rows.len()
    );
    Ok(())
}
