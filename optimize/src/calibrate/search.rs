//! The CMA-ES search of a calibration: the request, the generations with their best-so-far
//! files written atomically, resume, and the outcome.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use hammer_env::config::ConfigSource;
use hammer_env::trace::{write_atomic, write_json};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::keys::edited_files;
use super::logs::load_logs;
use super::objective::{evaluate, objective};
use super::report::report;
use super::spec::CalibrationSpec;
use crate::cmaes::{Bounds, CmaEs, Options, Progress, Snapshot};
use crate::error::Error;

/// What to calibrate.
#[derive(Clone, Debug)]
pub struct CalibrateRequest {
    /// The base configs (embedded defaults or a directory).
    pub source: ConfigSource,
    /// The calibration file's text and where it came from.
    pub spec_text: String,
    /// Its path (for errors and the report).
    pub spec_file: PathBuf,
    /// Evaluation budget, overriding `[search]`.
    pub budget: Option<usize>,
    /// Output directory (`report.json`, `config/`, `cmaes_state.json`); `None`: nothing written.
    pub out: Option<PathBuf>,
    /// Continue from `out/cmaes_state.json`.
    pub resume: bool,
}

/// The resume file: the optimizer's snapshot and what it was started with.
#[derive(Serialize, Deserialize)]
struct State {
    spec: String,
    snapshot: Snapshot,
}

/// A finished (or interrupted) calibration.
#[derive(Clone, Debug)]
pub struct CalibrateOutcome {
    /// `report.json`.
    pub report: Value,
    /// The fitted parameter values, in the file's order.
    pub values: Vec<f64>,
    /// The fitted config files (name, text).
    pub files: BTreeMap<String, String>,
}

/// Runs a calibration; `progress` after every generation.
pub fn calibrate(
    req: &CalibrateRequest,
    mut progress: impl FnMut(&Progress<'_>),
) -> Result<CalibrateOutcome, Error> {
    let start = Instant::now();
    let mut spec = CalibrationSpec::parse(&req.spec_file, &req.spec_text)?;
    if let Some(b) = req.budget {
        spec.search.budget = b;
    }
    let spec_dir = req.spec_file.parent().unwrap_or(Path::new("."));
    let logs = load_logs(&spec, spec_dir, &req.source)?;
    let n = spec.parameter.len();
    // The search starts at the center of the normalized box, whatever the base configs hold.
    let x0 = vec![0.5; n];
    let options = Options {
        seed: spec.search.seed,
        bounds: Some(Bounds::uniform(n, 0.0, 1.0)),
        max_fevals: Some(spec.search.budget),
        ..Options::default()
    };
    let state_path = req.out.as_ref().map(|d| d.join("cmaes_state.json"));
    let mut es = match (&state_path, req.resume) {
        (Some(p), true) if p.exists() => {
            let text = std::fs::read_to_string(p).map_err(|e| hammer_env::Error::io(p, e))?;
            let state: State = serde_json::from_str(&text).map_err(|e| {
                Error::from(hammer_env::Error::config(
                    p,
                    "<root>",
                    format!("not a calibration state: {e}"),
                ))
            })?;
            if state.spec != req.spec_text {
                return Err(Error::from(hammer_env::Error::config(
                    p,
                    "spec",
                    "the state was started from another calibration file: refusing to resume; \
                     remove it or use another --out",
                )));
            }
            CmaEs::from_snapshot(state.snapshot, Some(&options)).map_err(|e| {
                Error::from(hammer_env::Error::config(
                    p,
                    "snapshot",
                    format!("cannot resume: {e}; remove it or use another --out"),
                ))
            })?
        }
        _ => CmaEs::new(&x0, spec.search.sigma, &options)?,
    };
    if let Some(dir) = &req.out {
        std::fs::create_dir_all(dir).map_err(|e| hammer_env::Error::io(dir, e))?;
    }
    let mut write_error = None;
    let f = |u: &[f64]| objective(&evaluate(&spec, &req.source, &spec.values(u), &logs, true));
    es.run(f, |p| {
        progress(p);
        if let (Some(dir), Some(sp)) = (&req.out, &state_path) {
            let state = State {
                spec: req.spec_text.clone(),
                snapshot: p.optimizer.snapshot(),
            };
            let text = serde_json::to_string(&state).expect("state serializes");
            let values = spec.values(p.best_x);
            let r = write_atomic(sp, text.as_bytes())
                .map_err(Error::from)
                .and_then(|()| write_config(dir, &spec, &req.source, &values))
                .and_then(|()| {
                    write_json(
                        &dir.join("report.json"),
                        &json!({"partial": true, "evaluations": p.evaluations,
                                "best_objective": p.best_f,
                                "values": named(&spec, &values)}),
                    )
                    .map_err(Error::from)
                });
            if let Err(e) = r {
                write_error = Some(e);
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    })?;
    if let Some(e) = write_error {
        return Err(e);
    }
    let best = es.best_x().to_vec();
    let values = spec.values(&best);
    let report = report(
        &spec,
        &req.source,
        &logs,
        &best,
        es.evaluations(),
        start.elapsed().as_secs_f64(),
    )?;
    let files = edited_files(&spec, &req.source, &values)?;
    if let Some(dir) = &req.out {
        write_config(dir, &spec, &req.source, &values)?;
        write_json(&dir.join("report.json"), &report)?;
    }
    Ok(CalibrateOutcome {
        report,
        values,
        files,
    })
}

fn named(spec: &CalibrationSpec, values: &[f64]) -> Value {
    spec.parameter
        .iter()
        .zip(values)
        .map(|(p, v)| (p.name.clone(), json!(v)))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// Writes the fitted configs into `dir/config/`: every config file of `base`, the edited ones
/// with the fitted values, so that the directory is the whole fitted model whatever `base` was.
fn write_config(
    dir: &Path,
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
) -> Result<(), Error> {
    let edited = edited_files(spec, base, values)?;
    for name in hammer_env::config::file_names() {
        let text = match edited.get(name) {
            Some(t) => format!(
                "# Written by `hammer calibrate` (report.json beside this directory): the base\n\
                 # config with the fitted parameters.\n{t}"
            ),
            None => base.read(name)?.1,
        };
        write_atomic(&dir.join("config").join(name), text.as_bytes())?;
    }
    Ok(())
}
