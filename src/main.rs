//! `hammer`: the hammer-gym command line.

mod calibrate;
mod common;
mod compare;
mod experiment;
mod export_mjcf;
mod gearbox_demo;
mod serve;
mod simulate;
mod tune;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Robotic hammering with impact attenuation: simulate, reproduce, tune.
#[derive(Parser)]
#[command(name = "hammer", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one strike (the simple PD plan, or `--controller FILE`) and print its figures.
    Simulate(simulate::Args),
    /// The paper's experiments (exp1, exp2, exp3): table, summary.json, traces, figure.
    Experiment(experiment::Args),
    /// The gearbox's 1-DOF pulse study: table (CSV, JSON) and figure (SVG).
    GearboxDemo(gearbox_demo::Args),
    /// Preset files (tuned, learned) against the paper's presets in an experiment's setting.
    Compare(compare::Args),
    /// CMA-ES over full strikes: the pulse and lift-up that deliver a target with the least torque.
    Tune(tune::Args),
    /// System identification: CMA-ES over config keys to fit target figures of the experiments.
    Calibrate(calibrate::Args),
    /// The FR3, hammer and load cell of the configs as a MuJoCo scene (MJCF XML).
    ExportMjcf(export_mjcf::Args),
    /// The simulated FR3 behind libfranka's network protocol v10 (pylibfranka, franky) on 127.0.0.1.
    Serve(serve::Args),
}

fn main() -> ExitCode {
    // Behave like other command-line tools when stdout is closed early (`hammer ... | head`):
    // end quietly instead of panicking on the broken pipe.
    #[cfg(unix)]
    // SAFETY: restores the default disposition of SIGPIPE before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result: Result<(), Box<dyn std::error::Error>> = match cli.command {
        Command::Simulate(a) => simulate::run(a).map_err(Into::into),
        Command::Experiment(a) => experiment::run(a).map_err(Into::into),
        Command::GearboxDemo(a) => gearbox_demo::run(a).map_err(Into::into),
        Command::Tune(a) => tune::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Compare(a) => compare::run(a).map_err(Into::into),
        Command::ExportMjcf(a) => export_mjcf::run(a).map_err(Into::into),
        Command::Serve(a) => serve::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
