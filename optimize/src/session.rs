//! A whole `hammer tune` run, shared by the CLI and `hammer_gym.tune`: the base preset's strike,
//! CMA-ES over the exponential pulse, lift-up and strike speed ([`crate::tune`]), then the QP
//! refinement of a free-form pulse ([`crate::refine`]), the report and the tuned preset.
//!
//! With an output directory, every CMA-ES generation and every refinement step writes the
//! best-so-far report (`report.json`, `"partial": true`), the tuned preset (`tuned.toml`) and
//! the optimizer state (`cmaes_state.json`) atomically, so an interrupted run leaves its best on
//! disk; [`TuneRequest::resume`] continues the search from the state (a finished search returns
//! at once; the refinement, being deterministic, is rerun).

use std::path::PathBuf;
use std::time::Instant;

use hammer_env::config::ConfigSource;
use hammer_env::trace::{write_atomic, write_json};
use serde_json::{Value, json};

use crate::cmaes::{Progress, Snapshot};
use crate::error::Error;
use crate::objective::{Candidate, Problem, Target};
use crate::population::Population;
use crate::refine::{RefineStep, refine};
use crate::settings::TuneConfig;
use crate::tune::preset_toml;
use hammer_env::config::ConfigFile as _;

/// What to tune.
#[derive(Clone, Debug)]
pub struct TuneRequest {
    /// Where the configs come from (embedded defaults or a directory).
    pub source: ConfigSource,
    /// `tune.toml`, with any overrides applied (budget, seed, refinement).
    pub config: TuneConfig,
    /// The impact to deliver.
    pub target: Target,
    /// Objective weight per joint (index 0 = joint 1).
    pub weights: [f64; 7],
    /// Output directory (`report.json`, `tuned.toml`, `controllers.toml`, `cmaes_state.json`);
    /// `None`: nothing is written.
    pub out: Option<PathBuf>,
    /// Continue from `out/cmaes_state.json`.
    pub resume: bool,
    /// Where the search's strikes run: `None` on this process's rayon pool, or a cluster's
    /// evaluator ([`crate::population`]; the same report either way, but the wall times).
    pub population: Option<Population>,
}

/// Where a run is, for a progress display.
#[derive(Clone, Copy, Debug)]
pub enum Stage<'a> {
    /// A CMA-ES generation has been evaluated.
    Search(&'a Progress<'a>),
    /// A refinement step has been evaluated.
    Refine(&'a RefineStep),
}

/// The finished run.
#[derive(Clone, Debug)]
pub struct TuneOutcome {
    /// The report (`docs/research/design.md`'s `hammer tune` keys, the histories and the refinement).
    pub report: Value,
    /// The best candidate: the refined pulse if it improved on CMA-ES's, else CMA-ES's, else
    /// (a tiny budget) the base preset's.
    pub best: Candidate,
    /// The base preset's candidate.
    pub baseline: Candidate,
    /// The text of `tuned.toml` (the preset `[tuned]`).
    pub preset: String,
}

/// The key of `cmaes_state.json` that holds the report's history up to the saved generation.
const HISTORY_KEY: &str = "history";

/// The key of `cmaes_state.json` that records what the search was started with.
pub const REQUEST_KEY: &str = "tune_request";

/// What a resumed search must share with the one that wrote the state: the target, the seed,
/// the joint weights, the bounds, the tolerance, the base preset and the experiment (the budget,
/// the restarts and the refinement may change).
fn request_record(req: &TuneRequest) -> Value {
    let c = &req.config;
    json!({
        "target": req.target,
        "seed": c.search.seed,
        "weights": req.weights,
        "bounds": c.bounds,
        "tolerance": c.search.tolerance,
        "base": c.search.base,
        "experiment": c.search.experiment,
    })
}

/// Refuses to resume a state written for another request (or one that records none).
fn check_resume(path: &std::path::Path, stored: Option<Value>, now: &Value) -> Result<(), Error> {
    let Some(stored) = stored else {
        return Err(Error::InvalidParameter {
            name: "resume",
            reason: format!(
                "{} records no tuning request (written by an older hammer): cannot check that it continues this search; rerun without --resume to start over",
                path.display()
            ),
        });
    };
    if &stored == now {
        return Ok(());
    }
    let mut diffs = Vec::new();
    if let (Some(a), Some(b)) = (stored.as_object(), now.as_object()) {
        for (k, v) in b {
            let old = a.get(k).unwrap_or(&Value::Null);
            if old != v {
                diffs.push(format!("{k}: started with {old}, now {v}"));
            }
        }
    }
    Err(Error::InvalidParameter {
        name: "resume",
        reason: format!(
            "{} was started for another search ({}); resume with the same target, seed, joints and tune.toml, or rerun without --resume to start over",
            path.display(),
            diffs.join("; ")
        ),
    })
}

fn io(e: hammer_env::Error) -> Error {
    Error::Env(e)
}

/// Runs the search and the refinement; `progress` sees every generation and step.
pub fn run(req: &TuneRequest, mut progress: impl FnMut(Stage<'_>)) -> Result<TuneOutcome, Error> {
    let start = Instant::now();
    // Up front, before any strike or file: a bad config (NaN, reversed bounds) never reaches
    // the report or the state.
    req.config
        .validate(std::path::Path::new("tune.toml (with the overrides)"))?;
    let record = request_record(req);
    let problem = Problem::new(&req.source, req.config.clone(), req.target, req.weights)?;
    let baseline = problem.evaluate_params(&problem.base_params());
    // The base preset at the speed scaled to the target: the fair comparison for a target far
    // from the base preset's own force.
    let baseline_scaled = problem.evaluate_params(&problem.start_params());
    let state_path = req.out.as_ref().map(|d| d.join("cmaes_state.json"));
    let mut history: Vec<Value> = Vec::new();
    let resume: Option<Snapshot> = if req.resume {
        let path = state_path.as_ref().ok_or_else(|| Error::InvalidParameter {
            name: "resume",
            reason: "needs an output directory holding cmaes_state.json".into(),
        })?;
        let text = hammer_env::input::read_to_string(path, hammer_env::input::InputKind::State)?;
        let mut state: Value = serde_json::from_str(&text)
            .map_err(|e| Error::Env(hammer_env::Error::config(path, "<root>", e.to_string())))?;
        // The history of the interrupted run up to the saved generation, from the state itself
        // (so that a run killed after writing a report but before its state repeats nothing);
        // an older state's, from its report.
        let saved = state
            .as_object_mut()
            .and_then(|o| o.remove(HISTORY_KEY))
            .and_then(|h| h.as_array().cloned());
        if let Some(h) = saved.or_else(|| {
            req.out
                .as_ref()
                .and_then(|d| {
                    hammer_env::input::read_to_string(
                        &d.join("report.json"),
                        hammer_env::input::InputKind::State,
                    )
                    .ok()
                })
                .and_then(|t| serde_json::from_str::<Value>(&t).ok())
                .and_then(|v| v.get("history").and_then(Value::as_array).cloned())
        }) {
            history = h;
        }
        check_resume(
            path,
            state.as_object_mut().and_then(|o| o.remove(REQUEST_KEY)),
            &record,
        )?;
        Some(
            serde_json::from_value(state).map_err(|e| {
                Error::Env(hammer_env::Error::config(path, "<root>", e.to_string()))
            })?,
        )
    } else {
        None
    };
    let target_key = match req.target {
        Target::ForceN(_) => "target_force_N",
        Target::ImpulseNs(_) => "target_impulse_Ns",
    };
    let target_value = problem.target_value();
    let mut write_error: Option<Error> = None;
    let mut best_so_far: Option<Candidate> = Some(baseline.clone());
    // Writes the best-so-far files (report, preset, optionally the optimizer state).
    let save = |best: &Candidate,
                extra: Value,
                snapshot: Option<Value>,
                history: &[Value],
                write_error: &mut Option<Error>| {
        let Some(dir) = &req.out else { return };
        let mut report = json!({
            "partial": true,
            target_key: target_value,
            "best": best,
            "baseline": baseline,
            "history": history,
        });
        if let (Some(r), Value::Object(e)) = (report.as_object_mut(), extra) {
            r.extend(e);
        }
        let ctrl = problem.controller_of(best);
        let mut results = vec![write_json(&dir.join("report.json"), &report)];
        // Only a preset that delivers the target is written as the tuned one.
        if best.feasible {
            results.push(write_atomic(
                &dir.join("tuned.toml"),
                preset_toml("tuned", &ctrl, best).as_bytes(),
            ));
        }
        if let (Some(mut s), Some(p)) = (snapshot, &state_path) {
            s[REQUEST_KEY] = record.clone();
            s[HISTORY_KEY] = history.into();
            results.push(write_json(p, &s));
        }
        for r in results {
            if let Err(e) = r {
                write_error.get_or_insert(io(e));
            }
        }
    };
    let resumed = resume.is_some();
    let searched = problem.run_on(resume, req.population.as_ref(), |p| {
        history.push(
            json!({"stage": "cmaes", "evaluations": p.evaluations, "best_objective": p.best_f}),
        );
        if p.best_f < best_so_far.as_ref().map_or(f64::INFINITY, |b| b.objective) {
            best_so_far = Some(problem.evaluate_params(&problem.decode(p.best_x)));
        }
        let snap = serde_json::to_value(p.optimizer.snapshot()).expect("snapshots serialize");
        if let Some(b) = &best_so_far {
            save(
                b,
                json!({"evaluations": p.evaluations}),
                Some(snap),
                &history,
                &mut write_error,
            );
        }
        progress(Stage::Search(p));
    });
    let (searched, cma_evaluations) = match (searched, &state_path) {
        // A state that parses but does not restore (edited, corrupted, another search's
        // dimensions): named with its file.
        (Err(Error::InvalidSnapshot { reason }), Some(path)) if resumed => {
            return Err(Error::Env(hammer_env::Error::config(
                path,
                "<snapshot>",
                format!("cannot resume: {reason}; rerun without --resume to start over"),
            )));
        }
        (r, _) => r?,
    };
    if let Some(e) = write_error.take() {
        return Err(e);
    }
    let cma_wall = start.elapsed().as_secs_f64();
    // CMA-ES never evaluates its start: a tiny budget may find nothing better than the base.
    let start_point = if searched.objective <= baseline.objective {
        searched.clone()
    } else {
        baseline.clone()
    };
    let refine_cfg = &req.config.refine;
    let refinement = if refine_cfg.iterations > 0 && start_point.objective.is_finite() {
        Some(refine(&problem, &start_point, refine_cfg, |s, b| {
            history.push(json!({
                "stage": "refine",
                "evaluations": cma_evaluations + s.strikes,
                "best_objective": s.best_objective.min(start_point.objective),
            }));
            if s.accepted && b.objective < start_point.objective {
                save(
                    b,
                    json!({"evaluations": cma_evaluations + s.strikes}),
                    None,
                    &history,
                    &mut write_error,
                );
            }
            progress(Stage::Refine(s));
        })?)
    } else {
        None
    };
    if let Some(e) = write_error.take() {
        return Err(e);
    }
    let refine_strikes = refinement.as_ref().map_or(0, |r| r.strikes);
    let best = match &refinement {
        Some(r) if r.best.objective < start_point.objective => r.best.clone(),
        _ => start_point.clone(),
    };
    let wall = start.elapsed().as_secs_f64();
    let change = |x: f64, y: f64| 100.0 * (x / y - 1.0);
    let refine_json = refinement.as_ref().map(|r| {
        json!({
            "exponential": r.exponential,
            "start": r.start,
            "best": r.best,
            "strikes": r.strikes,
            "iterations": r.iterations,
            "history": r.history,
            "tau7_change_vs_exponential_pct": change(r.best.peak_tau_Nm[6], r.exponential.peak_tau_Nm[6]),
            "objective_change_vs_exponential_pct": change(r.best.objective, r.exponential.objective),
        })
    });
    let report = json!({
        target_key: target_value,
        "feasible": best.feasible,
        "best": best,
        "baseline": baseline,
        "baseline_scaled_speed": baseline_scaled,
        "base_preset": req.config.search.base,
        "experiment": req.config.search.experiment,
        "evaluations": cma_evaluations + refine_strikes,
        "wall_s": wall,
        "history": history,
        "cmaes": {"best": searched, "evaluations": cma_evaluations, "wall_s": cma_wall},
        "refine": refine_json,
        "tau7_change_vs_baseline_pct": change(best.peak_tau_Nm[6], baseline.peak_tau_Nm[6]),
        "figure_error_pct": change(
            match req.target { Target::ForceN(_) => best.peak_force_N, Target::ImpulseNs(_) => best.impulse_Ns },
            target_value
        ),
    });
    let ctrl = problem.controller_of(&best);
    let preset = preset_toml("tuned", &ctrl, &best);
    if let Some(dir) = &req.out {
        write_json(&dir.join("report.json"), &report).map_err(io)?;
        if best.feasible {
            write_atomic(&dir.join("tuned.toml"), preset.as_bytes()).map_err(io)?;
            let (_, presets) = req.source.read("controllers.toml")?;
            write_atomic(
                &dir.join("controllers.toml"),
                format!("{presets}\n{preset}").as_bytes(),
            )
            .map_err(io)?;
        } else {
            // No preset for a target it does not deliver, and none left from an earlier run.
            for name in ["tuned.toml", "controllers.toml"] {
                match std::fs::remove_file(dir.join(name)) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => return Err(io(hammer_env::Error::io(dir.join(name), e))),
                }
            }
        }
    }
    Ok(TuneOutcome {
        report,
        best,
        baseline,
        preset,
    })
}
