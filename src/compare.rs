//! `hammer compare FILE...`: controllers from preset files (a tuned pulse, a learned pulse
//! exported as a table) against the paper's presets, in an experiment's setting: the
//! experiment's table, summary.json, traces and figure, with the first preset as the baseline.

use std::path::PathBuf;

use crate::experiment;

/// Options of `hammer compare`.
#[derive(clap::Args)]
pub struct Args {
    /// controllers.toml-style files whose presets join the comparison (e.g. `hammer tune`'s
    /// OUT/tuned.toml, or a `pulse = { kind = "table", ... }` preset of a learned pulse).
    files: Vec<PathBuf>,
    /// The setting: exp1, exp2, exp3 or an experiment .toml (default exp2).
    #[arg(long, default_value = "exp2")]
    experiment: String,
    /// The built-in presets to compare against, first = baseline (default: the experiment's own).
    #[arg(long, value_delimiter = ',')]
    presets: Vec<String>,
    /// Directory of config files overriding the embedded defaults (file by file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (default out/compare).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Base seed, overriding the experiment file's.
    #[arg(long)]
    seed: Option<u64>,
    /// Trials per controller, overriding the experiment file's.
    #[arg(long)]
    trials: Option<usize>,
}

pub fn run(a: Args) -> Result<(), hammer_env::Error> {
    experiment::run(experiment::Args {
        name: a.experiment,
        config: a.config,
        out: Some(a.out.unwrap_or_else(|| PathBuf::from("out/compare"))),
        seed: a.seed,
        trials: a.trials,
        ablate: false,
        presets: a.presets,
        controller: a.files,
        decompose: None,
        franka_logs: false,
    })
}
