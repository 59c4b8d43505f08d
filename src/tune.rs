//! `hammer tune --target-force F`: CMA-ES over full strikes for the pulse and lift-up that deliver
//! the target with the least reaction torque. Writes, atomically and after every generation, the
//! best-so-far report and the optimizer's state; `--resume` continues from that state.

use std::path::PathBuf;
use std::time::Instant;

use hammer_env::config::ConfigSource;
use hammer_env::trace::{write_atomic, write_json};
use hammer_optimize::cmaes::Snapshot;
use hammer_optimize::tune::{Problem, Target, TuneConfig, preset_toml};

/// Options of `hammer tune`.
#[derive(clap::Args)]
pub struct Args {
    /// Required peak load-cell force (N).
    #[arg(long, conflicts_with = "target_impulse")]
    target_force: Option<f64>,
    /// Required impulse over the 5 ms after contact (N s).
    #[arg(long)]
    target_impulse: Option<f64>,
    /// Joints whose peak torque is minimised, with weights: "7" or "4:0.5,7:1".
    #[arg(long, default_value = "7")]
    joints: String,
    /// Strikes at most (overrides tune.toml).
    #[arg(long)]
    budget: Option<usize>,
    /// CMA-ES seed (overrides tune.toml).
    #[arg(long)]
    seed: Option<u64>,
    /// Directory of config files overriding the embedded defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory: report.json, controllers.toml (with the tuned preset), cmaes_state.json.
    #[arg(long, default_value = "out/tune")]
    out: PathBuf,
    /// Continue from OUT/cmaes_state.json.
    #[arg(long)]
    resume: bool,
}

fn parse_weights(s: &str) -> Result<[f64; 7], hammer_env::Error> {
    let bad = |m: String| hammer_env::Error::InvalidArgument {
        what: "--joints".into(),
        message: m,
    };
    let mut w = [0.0; 7];
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let (j, v) = part.split_once(':').unwrap_or((part, "1"));
        let j: usize = j
            .trim()
            .parse()
            .map_err(|_| bad(format!("expected a joint number 1..7, found {j:?}")))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("expected a weight, found {v:?}")))?;
        if !((1..=7).contains(&j) && v.is_finite() && v >= 0.0) {
            return Err(bad(format!(
                "expected joint 1..7 with a weight >= 0, found {part:?}"
            )));
        }
        w[j - 1] = v;
    }
    Ok(w)
}

pub fn run(a: Args) -> Result<(), Box<dyn std::error::Error>> {
    let source = a.config.map(ConfigSource::dir).unwrap_or_default();
    let (_, mut cfg) = source.load::<TuneConfig>("tune.toml")?;
    if let Some(b) = a.budget {
        cfg.search.budget = b;
    }
    if let Some(s) = a.seed {
        cfg.search.seed = s;
    }
    let target = match (a.target_force, a.target_impulse) {
        (Some(f), None) if f > 0.0 && f.is_finite() => Target::ForceN(f),
        (None, Some(j)) if j > 0.0 && j.is_finite() => Target::ImpulseNs(j),
        (None, None) => return Err("give --target-force N or --target-impulse N_s".into()),
        _ => return Err("the target must be a positive finite number".into()),
    };
    let weights = parse_weights(&a.joints)?;
    let start = Instant::now();
    let problem = Problem::new(&source, cfg.clone(), target, weights)?;
    let baseline = problem.evaluate_params(&problem.base_params());
    let state_path = a.out.join("cmaes_state.json");
    let resume: Option<Snapshot> = if a.resume {
        let text = std::fs::read_to_string(&state_path)
            .map_err(|e| format!("{}: {e}", state_path.display()))?;
        Some(serde_json::from_str(&text).map_err(|e| format!("{}: {e}", state_path.display()))?)
    } else {
        None
    };
    let mut history = Vec::new();
    let budget = cfg.search.budget;
    let out = a.out.clone();
    let mut write_error = None;
    let mut best_so_far = None;
    let (best, evaluations) = problem.run(resume, |p| {
        history.push(serde_json::json!({"evaluations": p.evaluations, "best_objective": p.best_f}));
        let width = 30;
        let filled = (p.evaluations * width / budget.max(1)).min(width);
        eprint!("\rtune [{}{}] {}/{} strikes, best objective {:.3}", "#".repeat(filled), ".".repeat(width - filled), p.evaluations, budget, p.best_f);
        // Best-so-far and the optimizer state, atomically, so an interrupted run loses nothing.
        let snap = serde_json::to_value(p.optimizer.snapshot()).expect("snapshots serialize");
        if p.best_f < best_so_far.as_ref().map_or(f64::INFINITY, |b: &hammer_optimize::tune::Candidate| b.objective) {
            best_so_far = Some(problem.evaluate_params(&problem.decode(p.best_x)));
        }
        let report = serde_json::json!({"partial": true, "best": best_so_far, "evaluations": p.evaluations, "history": history});
        for r in [write_json(&state_path, &snap), write_json(&out.join("report.json"), &report)] {
            if let Err(e) = r {
                write_error.get_or_insert(e);
            }
        }
    })?;
    eprintln!();
    if let Some(e) = write_error {
        return Err(e.into());
    }
    let wall = start.elapsed().as_secs_f64();
    let (target_key, target_value) = match target {
        Target::ForceN(f) => ("target_force_N", f),
        Target::ImpulseNs(j) => ("target_impulse_Ns", j),
    };
    let report = serde_json::json!({
        target_key: target_value,
        "best": best,
        "baseline": baseline,
        "base_preset": cfg.search.base,
        "experiment": cfg.search.experiment,
        "evaluations": evaluations,
        "wall_s": wall,
        "history": history,
    });
    write_json(&a.out.join("report.json"), &report)?;
    let (_, presets) = source.read("controllers.toml")?;
    write_atomic(
        &a.out.join("controllers.toml"),
        format!("{presets}\n{}", preset_toml("tuned", &best)).as_bytes(),
    )?;
    let change = |x: f64, y: f64| 100.0 * (x / y - 1.0);
    println!(
        "{:<10} {:>12} {:>14} {:>12}",
        "", "peak force N", "|tau7 - g| N m", "feasible"
    );
    println!(
        "{:<10} {:>12.1} {:>14.2} {:>12}",
        cfg.search.base, baseline.peak_force_N, baseline.peak_tau_Nm[6], baseline.feasible
    );
    println!(
        "{:<10} {:>12.1} {:>14.2} {:>12}",
        "tuned", best.peak_force_N, best.peak_tau_Nm[6], best.feasible
    );
    println!(
        "{:<10} {:>11.1}% {:>13.1}%",
        "change",
        change(best.peak_force_N, baseline.peak_force_N),
        change(best.peak_tau_Nm[6], baseline.peak_tau_Nm[6])
    );
    println!(
        "{evaluations} strikes in {wall:.1} s; wrote {}/report.json and controllers.toml (preset [tuned])",
        a.out.display()
    );
    Ok(())
}
