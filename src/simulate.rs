//! `hammer simulate`: one strike on embedded (or given) configs.

use std::path::PathBuf;
use std::time::Instant;

use hammer_env::config::ConfigFile;
use hammer_env::config::ConfigSource;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::sim_params::Integrator;
use hammer_env::strike::{self, StrikeParams, StrikePlan};
use hammer_env::trace;

/// Options of `hammer simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory of config files overriding the embedded defaults (file by file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write the per-tick trace (trace.csv) and summary.json into this directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Fine physics step around contact (s), overriding sim.toml.
    #[arg(long)]
    fine_dt: Option<f64>,
}

pub fn run(a: Args) -> Result<(), hammer_env::Error> {
    let source = a.config.map(ConfigSource::dir).unwrap_or_default();
    let mut cfg = SimConfig::load(&source)?;
    if let Some(dt) = a.fine_dt {
        cfg.sim.stepping.fine_dt = dt;
        cfg.sim.validate(std::path::Path::new("--fine-dt"))?;
    }
    let params = StrikeParams::load(&source)?;
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &params)?;
    let mut sim = Sim::new(cfg)?;
    let integrator = sim.integrator();
    let mut rows = Vec::new();
    let start = Instant::now();
    let m = strike::run_pd_strike(&mut sim, &plan, params.t_end, Some(&mut rows))?;
    let wall = start.elapsed().as_secs_f64();
    println!(
        "strike: {:.3} s simulated ({} world), {} free-flight ticks, {} coarse + {} contact + {} fine physics steps, wall {:.1} ms",
        params.t_end,
        match integrator {
            Integrator::Reduced => "reduced",
            Integrator::Rapier => "rapier",
        },
        m.flight_steps,
        m.coarse_steps,
        m.contact_steps,
        m.fine_steps,
        wall * 1e3
    );
    println!("  peak load-cell force   {:10.2} N", m.peak_force_n);
    println!("  impulse, first pulse   {:10.4} N s", m.impulse_ns);
    println!("  impulse, whole strike  {:10.4} N s", m.impulse_total_ns);
    if let Some(t) = m.contact_time_s {
        println!("  first contact          {:10.4} s", t);
    }
    println!(
        "  peak |tau_J - g| (N m) {}",
        m.peak_tau_nm
            .iter()
            .map(|v| format!("{v:7.2}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    if let Some(dir) = a.out {
        trace::write_trace_csv(&dir.join("trace.csv"), &rows)?;
        trace::write_json(&dir.join("summary.json"), &trace::summary_json(&m, wall))?;
        println!("wrote {}/trace.csv and summary.json", dir.display());
    }
    Ok(())
}
