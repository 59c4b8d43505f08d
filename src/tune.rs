//! `hammer tune --target-force F`: CMA-ES over full strikes for the pulse, lift-up and strike speed
//! that deliver the target with the least reaction torque, then the QP refinement of a free-form
//! pulse (hammer_optimize::session). Writes, atomically after every generation and refinement
//! step, the best-so-far report, the tuned preset and the optimizer's state; `--resume`
//! continues from that state.

use std::io::Write as _;
use std::path::PathBuf;

use hammer_env::config::ConfigFile as _;
use hammer_optimize::objective::{Candidate, Target};
use hammer_optimize::session::{self, Stage, TuneRequest};
use hammer_optimize::settings::TuneConfig;

use crate::common;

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
    /// CMA-ES strikes at most (overrides tune.toml; at least 1): no generation that would exceed
    /// it is started. The refinement (`--refine-iterations`) and a few fixed strikes (the base
    /// preset, the start) come on top; the report's `cmaes.evaluations` is never above it.
    #[arg(long)]
    budget: Option<usize>,
    /// CMA-ES seed (overrides tune.toml).
    #[arg(long)]
    seed: Option<u64>,
    /// Directory of config files overriding the embedded defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory: report.json, tuned.toml (the preset [tuned], for `hammer simulate
    /// --controller` and `hammer experiment --controller`), controllers.toml (every preset plus
    /// [tuned], for `--config OUT`), cmaes_state.json. A path ending in `.json` names the final
    /// report itself; the other files (and the best-so-far report) go to that path without
    /// its extension.
    #[arg(long, default_value = "out/tune")]
    out: PathBuf,
    /// Continue from OUT/cmaes_state.json.
    #[arg(long)]
    resume: bool,
    /// Linearizations of the QP refinement of the free-form pulse (overrides tune.toml; 0: none).
    #[arg(long)]
    refine_iterations: Option<usize>,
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
    let source = common::config_source(a.config.as_deref())?;
    // tune.toml checked up front (file and key in the error), before any strike or file.
    let mut cfg = TuneConfig::load(&source)?;
    if let Some(b) = a.budget {
        if b == 0 {
            return Err(hammer_env::Error::InvalidArgument {
                what: "--budget".into(),
                message: "expected at least 1 CMA-ES strike, found 0".into(),
            }
            .into());
        }
        cfg.search.budget = b;
    }
    if let Some(s) = a.seed {
        cfg.search.seed = s;
    }
    if let Some(n) = a.refine_iterations {
        cfg.refine.iterations = n;
    }
    let target = match (a.target_force, a.target_impulse) {
        (Some(f), None) if f > 0.0 && f.is_finite() => Target::ForceN(f),
        (None, Some(j)) if j > 0.0 && j.is_finite() => Target::ImpulseNs(j),
        (None, None) => return Err("give --target-force N or --target-impulse N_s".into()),
        _ => return Err("the target must be a positive finite number".into()),
    };
    let (dir, report_file) = if a.out.extension().is_some_and(|e| e == "json") {
        (a.out.with_extension(""), Some(a.out.clone()))
    } else {
        (a.out.clone(), None)
    };
    let _lock = common::lock_out(&dir)?;
    let req = TuneRequest {
        source,
        config: cfg.clone(),
        target,
        weights: parse_weights(&a.joints)?,
        out: Some(dir.clone()),
        resume: common::resume_state(&dir, a.resume),
        population: None,
    };
    let budget = cfg.search.budget;
    let iterations = cfg.refine.iterations;
    // The population of the first generation (CMA-ES's default for the 6 variables).
    let lambda = 4 + (3.0 * 6f64.ln()).floor() as usize;
    if budget < lambda {
        common::warn(&format!(
            "--budget {budget} is below one CMA-ES generation ({lambda} strikes): no search runs; the start ({} at the scaled speed) goes to the refinement",
            cfg.search.base
        ));
    }
    let width = 30;
    let bar = |done: usize, total: usize| {
        let filled = (done * width / total.max(1)).min(width);
        format!("[{}{}]", "#".repeat(filled), ".".repeat(width - filled))
    };
    let mut refining = false;
    let outcome = session::run(&req, |stage| {
        match stage {
            Stage::Search(p) => eprint!(
                "\rsearch {} {}/{} strikes, best objective {:.3}   ",
                bar(p.evaluations, budget),
                p.evaluations,
                budget,
                p.best_f
            ),
            Stage::Refine(s) => {
                if !refining {
                    eprintln!();
                    refining = true;
                }
                eprint!(
                    "\rrefine {} {}/{} linearizations, {} strikes, best objective {:.3}   ",
                    bar(s.iteration, iterations),
                    s.iteration,
                    iterations,
                    s.strikes,
                    s.best_objective
                )
            }
        }
        let _ = std::io::stderr().flush();
    })?;
    eprintln!();
    let r = &outcome.report;
    let (b, t) = (&outcome.baseline, &outcome.best);
    let change = |x: f64, y: f64| 100.0 * (x / y - 1.0);
    println!(
        "{:<16} {:>12} {:>14} {:>10}",
        "", "peak force N", "|tau7 - g| N m", "feasible"
    );
    let line = |name: &str, c: &Candidate| {
        println!(
            "{:<16} {:>12.1} {:>14.2} {:>10}",
            name, c.peak_force_N, c.peak_tau_Nm[6], c.feasible
        )
    };
    line(&cfg.search.base, b);
    let scaled: Candidate = serde_json::from_value(r["baseline_scaled_speed"].clone())?;
    if (scaled.params.speed_m_s / b.params.speed_m_s - 1.0).abs() > 1e-3 {
        line(
            &format!("{} {:.3} m/s", cfg.search.base, scaled.params.speed_m_s),
            &scaled,
        );
    }
    let cma: Candidate = serde_json::from_value(r["cmaes"]["best"].clone())?;
    line("CMA-ES (exp)", &cma);
    if !r["refine"].is_null() {
        let q: Candidate = serde_json::from_value(r["refine"]["best"].clone())?;
        line("QP (table)", &q);
    }
    println!(
        "{:<16} {:>11.1}% {:>13.1}%   (best vs {})",
        "change",
        change(t.peak_force_N, b.peak_force_N),
        change(t.peak_tau_Nm[6], b.peak_tau_Nm[6]),
        cfg.search.base
    );
    println!(
        "{} strikes ({} CMA-ES + {} refinement) in {:.1} s; wrote {}/report.json{}",
        r["evaluations"],
        r["cmaes"]["evaluations"],
        r["refine"]["strikes"].as_u64().unwrap_or(0),
        r["wall_s"].as_f64().unwrap_or(0.0),
        dir.display(),
        if t.feasible {
            ", tuned.toml (preset [tuned]) and controllers.toml"
        } else {
            " only (infeasible)"
        }
    );
    if let Some(file) = report_file {
        hammer_env::trace::write_json(&file, r)?;
        println!("wrote {}", file.display());
    }
    if !t.feasible {
        let (what, got) = match target {
            Target::ForceN(_) => ("peak force", format!("{:.1} N", t.peak_force_N)),
            Target::ImpulseNs(_) => ("impulse", format!("{:.4} N s", t.impulse_Ns)),
        };
        return Err(format!(
            "infeasible target: the best strike found delivers a {what} of {got}, not {} within the tolerance {}; tuned.toml and controllers.toml were not written ({}/report.json has \"feasible\": false)",
            match target {
                Target::ForceN(f) => format!("{f} N"),
                Target::ImpulseNs(j) => format!("{j} N s"),
            },
            cfg.search.tolerance,
            dir.display()
        )
        .into());
    }
    Ok(())
}
