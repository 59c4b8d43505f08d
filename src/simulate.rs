//! `hammer simulate`: one strike on embedded (or given) configs: the simple PD strike, or with
//! `--controller FILE` the paper's controller with a preset from that file.

use std::path::PathBuf;
use std::time::Instant;

use hammer_env::config::ConfigFile;
use hammer_env::config::ConfigSource;

use crate::common;
use hammer_env::controller::{ControllerParams, parse_presets};
use hammer_env::experiment::{Experiment, Variant, write_trace};
use hammer_env::metrics::StrikeMetrics;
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
    /// Strike with the paper's controller, preset from this controllers.toml-style file (e.g.
    /// `hammer tune`'s OUT/tuned.toml), in the setting of `--experiment`, instead of the PD
    /// strike. The experiment's trial variation (noise, load-cell error) is off.
    #[arg(long)]
    controller: Option<PathBuf>,
    /// The preset of `--controller`'s file (default: its only preset, else "tuned").
    #[arg(long, requires = "controller")]
    preset: Option<String>,
    /// The setting of `--controller`'s strike (exp1, exp2, exp3 or a path).
    #[arg(long, default_value = "exp2", requires = "controller")]
    experiment: String,
}

/// The preset `name` (or the file's only preset, else "tuned") of the presets file `path`.
fn load_preset(
    path: &std::path::Path,
    name: Option<&str>,
) -> Result<ControllerParams, hammer_env::Error> {
    let text = hammer_env::input::read_to_string(path, hammer_env::input::InputKind::Config)?;
    let mut presets = parse_presets(path, &text)?;
    let key = match name {
        Some(n) => n.to_string(),
        None if presets.len() == 1 => presets.keys().next().cloned().unwrap_or_default(),
        None => "tuned".to_string(),
    };
    presets.remove(&key).ok_or_else(|| {
        hammer_env::Error::config(
            path,
            &key,
            format!(
                "no preset {key:?} (have {:?}); choose one with --preset",
                presets.keys().collect::<Vec<_>>()
            ),
        )
    })
}

/// One strike of the paper's controller with a preset from a file.
fn run_controller(
    a: &Args,
    source: &ConfigSource,
    file: &std::path::Path,
) -> Result<(), hammer_env::Error> {
    let preset = load_preset(file, a.preset.as_deref())?;
    let mut exp = Experiment::load(source, &a.experiment)?;
    exp.spec.variation.q_noise_rad = 0.0;
    exp.spec.variation.qd_noise_rad_s = 0.0;
    exp.spec.variation.target_error_m = 0.0;
    if let Some(dt) = a.fine_dt {
        exp.sim.sim.stepping.fine_dt = dt;
        exp.sim.sim.validate(std::path::Path::new("--fine-dt"))?;
    }
    let exp = exp.for_preset(&preset)?;
    let start = Instant::now();
    let r = exp.run_trial(
        &preset,
        0,
        exp.spec.seed,
        &Variant::nominal(),
        a.out.is_some(),
    )?;
    let wall = start.elapsed().as_secs_f64();
    let m = &r.metrics;
    println!(
        "strike: preset [{}] of {} in the {} setting, {:.3} s simulated, wall {:.1} ms",
        preset.name,
        file.display(),
        exp.name,
        exp.plan.timing.t_l,
        wall * 1e3
    );
    println!("  peak load-cell force   {:10.2} N", m.peak_force_n);
    println!("  impulse, 5 ms window   {:10.4} N s", r.impulse_ns);
    print_contact_and_peaks(m);
    println!(
        "  window peak (N m)      {}",
        r.peak_tau_reaction_nm
            .iter()
            .map(|v| format!("{v:7.2}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    if let Some(dir) = &a.out {
        write_trace(&dir.join("trace.csv"), &r.rows)?;
        let mut summary = trace::summary_json(m, wall);
        // The delivered impulse over IMPULSE_WINDOW_S from the first contact, as in experiments.
        summary["impulse_Ns"] = r.impulse_ns.into();
        summary["preset"] = preset.name.clone().into();
        summary["experiment"] = exp.name.clone().into();
        summary["speed_m_s"] = preset.speed.into();
        summary["peak_tau_window_Nm"] = r.peak_tau_reaction_nm.to_vec().into();
        summary["peak_tau_window_s"] = r.t_peak_reaction_s.to_vec().into();
        trace::write_json(&dir.join("summary.json"), &summary)?;
        println!("wrote {}/trace.csv and summary.json", dir.display());
    }
    Ok(())
}

/// The first-contact time and the per-joint peaks of `m`, as both strikes print them; a strike
/// that never touched the load cell is said so (stdout and a warning on stderr).
fn print_contact_and_peaks(m: &StrikeMetrics) {
    match m.contact_time_s {
        Some(t) => println!("  first contact          {:10.4} s", t),
        None => {
            println!("  first contact                none (NO CONTACT)");
            common::warn(trace::NO_CONTACT_WARNING);
        }
    }
    let row = |v: &[f64]| {
        v.iter()
            .map(|v| format!("{v:7.2}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!("  peak |tau_J - g| (N m) {}", row(&m.peak_tau_nm));
    let Some(t0) = m.contacts.first().map(|c| c.touch_s) else {
        return;
    };
    println!(
        "  contacts (by the head's gap): {}; touch / separation after the first touch, peak force:",
        m.contacts.len()
    );
    for c in &m.contacts {
        println!(
            "    +{:7.2} ms .. {:>9} ms {:9.1} N",
            (c.touch_s - t0) * 1e3,
            c.separation_s
                .map_or_else(|| "open".into(), |s| format!("+{:.2}", (s - t0) * 1e3)),
            c.peak_force_n
        );
    }
    let ms = |ts: &[f64; 7]| ts.map(|t| (t - t0) * 1e3);
    println!("  first contact (N m)    {}", row(&m.first_contact.peak_nm));
    println!(
        "    at (ms after touch)  {}",
        row(&ms(&m.first_contact.time_s))
    );
    println!("  first hit (N m)        {}", row(&m.first_hit.peak_nm));
    println!("    at (ms after touch)  {}", row(&ms(&m.first_hit.time_s)));
}

pub fn run(a: Args) -> Result<(), hammer_env::Error> {
    let source = common::config_source(a.config.as_deref())?;
    let _lock = a.out.as_deref().map(common::lock_out).transpose()?;
    if let Some(file) = &a.controller {
        return run_controller(&a, &source, file);
    }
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
    print_contact_and_peaks(&m);
    if let Some(dir) = a.out {
        trace::write_trace(
            &dir.join("trace.csv"),
            rows.iter().map(trace::TraceTick::from),
        )?;
        trace::write_json(&dir.join("summary.json"), &trace::summary_json(&m, wall))?;
        println!("wrote {}/trace.csv and summary.json", dir.display());
    }
    Ok(())
}
