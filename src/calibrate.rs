//! `hammer calibrate FILE`: fits config keys to target figures of the experiments with CMA-ES
//! (hammer_optimize::calibrate). Writes, atomically after every generation, the best-so-far
//! report, the fitted config files and the optimizer's state; `--resume` continues from it.

use std::io::Write as _;
use std::path::PathBuf;

use hammer_optimize::calibrate::{self, CalibrateRequest};

use crate::common;

/// Options of `hammer calibrate`.
#[derive(clap::Args)]
pub struct Args {
    /// The calibration file: [[parameter]]s (config keys with bounds), [[target]]s (the figures
    /// to fit or predict) and [search] (configs/calibration/paper.toml is the paper's).
    file: PathBuf,
    /// Directory of config files the parameters edit (default: the embedded configs).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Evaluations at most (overrides the file's [search].budget).
    #[arg(long)]
    budget: Option<usize>,
    /// Output directory: report.json, config/ (every config file, the fitted ones edited: use it
    /// with --config), cmaes_state.json.
    #[arg(long, default_value = "out/calibrate")]
    out: PathBuf,
    /// Continue from OUT/cmaes_state.json.
    #[arg(long)]
    resume: bool,
}

pub fn run(a: Args) -> Result<(), Box<dyn std::error::Error>> {
    if a.budget == Some(0) {
        // Refused, not read as "no override": the file's budget would run in its place.
        return Err(Box::new(hammer_env::Error::InvalidArgument {
            what: "--budget".into(),
            message: "expected at least 1 evaluation, found 0".into(),
        }));
    }
    let source = common::config_source(a.config.as_deref())?;
    let _lock = common::lock_out(&a.out)?;
    let spec_text =
        hammer_env::input::read_to_string(&a.file, hammer_env::input::InputKind::Config)?;
    let req = CalibrateRequest {
        source,
        spec_text,
        spec_file: a.file.clone(),
        budget: a.budget,
        out: Some(a.out.clone()),
        resume: common::resume_state(&a.out, a.resume),
    };
    let outcome = calibrate::calibrate(&req, |p| {
        eprint!(
            "\rcalibrate: {} evaluations, generation {}, best objective {:.5}   ",
            p.evaluations, p.generation, p.best_f
        );
        let _ = std::io::stderr().flush();
    })?;
    eprintln!();
    print!("{}", calibrate::table(&outcome.report));
    println!(
        "wrote {}/report.json and {}/config/ (the whole fitted model; {} files edited)",
        a.out.display(),
        a.out.display(),
        outcome.files.len()
    );
    Ok(())
}
