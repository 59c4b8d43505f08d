//! `hammer experiment NAME`: the paper's comparisons (Exp 1-3) with table, summary.json, traces
//! and figures; `--ablate` adds the ablation table.

use std::io::Write as _;
use std::path::PathBuf;

use hammer_env::decomposition::decompose_comparison;
use hammer_env::experiment::{Experiment, Variant, ablation_table};
use hammer_env::franka_log::write_comparison_logs;
use hammer_env::trace;

use crate::common;

/// Options of `hammer experiment`.
#[derive(clap::Args)]
pub struct Args {
    /// exp1, exp2, exp3 (configs/experiments/NAME.toml), or a path to an experiment .toml.
    pub name: String,
    /// Directory of config files overriding the embedded defaults (file by file).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory (default out/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Base seed, overriding the experiment file's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Trials per controller, overriding the experiment file's.
    #[arg(long)]
    pub trials: Option<usize>,
    /// Also rerun the comparison with the gear frictionless, the joint-7 gear locked, the rate
    /// limiter off and the pulse cut at contact, and with the first preset struck at the last
    /// one's force, and tabulate each effect.
    #[arg(long)]
    pub ablate: bool,
    /// Keep only these of the experiment's own presets, in this order (comma-separated, e.g.
    /// `B,P1`); the first is the baseline of the table's relative changes.
    #[arg(long, value_delimiter = ',')]
    pub presets: Vec<String>,
    /// Also compare the presets of this controllers.toml-style file (e.g. `hammer tune`'s
    /// OUT/tuned.toml), after the experiment's own; a preset of the same name replaces it.
    /// Repeatable.
    #[arg(long)]
    pub controller: Vec<PathBuf>,
    /// Also split this joint's (1..7) measured torque in the first trial of each preset into
    /// Eq. (25)'s lift, the rest of the command, the torque interface's change and the reaction;
    /// prints the peaks and writes decomposition_j<J>.json and .svg (e.g. `--decompose 4`).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=7))]
    pub decompose: Option<u8>,
    /// Also write each trial as the CSV a libfranka user logs at 1 kHz
    /// (franka_<preset>_<k>.csv: time, q, dq, tau_J, tau_J_d, tau_ext_hat_filtered, force), the
    /// input of `hammer calibrate`'s [[log]] targets.
    #[arg(long)]
    pub franka_logs: bool,
}

/// A progress bar on stderr: `label [####....] done/total`, ended at `total`.
fn bar(label: &str, done: usize, total: usize) {
    let width = 30;
    let filled = done * width / total.max(1);
    eprint!(
        "\r{label:<24} [{}{}] {done}/{total}",
        "#".repeat(filled),
        ".".repeat(width - filled)
    );
    if done == total {
        eprintln!();
    }
    let _ = std::io::stderr().flush();
}

fn progress(label: &str) -> impl FnMut(usize, usize) + '_ {
    move |done, total| bar(label, done, total)
}

pub fn run(a: Args) -> Result<(), hammer_env::Error> {
    let source = common::config_source(a.config.as_deref())?;
    let mut exp = Experiment::load(&source, &a.name)?;
    if let Some(n) = a.trials {
        if n == 0 {
            return Err(hammer_env::Error::InvalidArgument {
                what: "--trials".into(),
                message: "expected at least 1".into(),
            });
        }
        exp.spec.trials = n;
    }
    let exp = exp.with_presets(&source, &a.presets, &a.controller)?;
    let seed = a.seed.unwrap_or(exp.spec.seed);
    let dir = a
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(&exp.name));
    let _lock = common::lock_out(&dir)?;
    let p = &exp.plan;
    println!("{}: {}", exp.name, exp.spec.description);
    println!(
        "  q_t   = {:?} rad\n  qd_t  = {:?} rad/s\n  q_ini = {:?} rad",
        p.q_t
            .iter()
            .map(|v| (v * 1e4).round() / 1e4)
            .collect::<Vec<_>>(),
        p.qd_t
            .iter()
            .map(|v| (v * 1e4).round() / 1e4)
            .collect::<Vec<_>>(),
        p.q_ini
            .iter()
            .map(|v| (v * 1e4).round() / 1e4)
            .collect::<Vec<_>>(),
    );
    let nominal = Variant::nominal();
    let cmp = exp.run(seed, &nominal, true, &mut progress(&exp.name))?;
    println!(
        "{} trials per controller, seed {seed}; mean ± std over the trials:",
        exp.spec.trials
    );
    print!("{}", cmp.table());
    for (name, n) in cmp.trials_without_contact() {
        common::warn(&format!(
            "{name}: {n} of {} trials never touched the load cell (placed out of reach?); their peaks are zero and mean nothing (summary.json: trials_without_contact)",
            exp.spec.trials
        ));
    }
    for (name, n) in cmp.trials_without_switch() {
        common::warn(&format!(
            "{name}: {n} of {} trials touched the load cell but never switched to M3 (the trigger never fired: no lift-up, the hammer pressed on); their reaction peaks are not the paper's (summary.json: trials_without_switch)",
            exp.spec.trials
        ));
    }
    cmp.write(&dir, &exp.plan.timing)?;
    println!(
        "wrote {0}/summary.json, {0}/figure.svg and {1} traces",
        dir.display(),
        cmp.results.iter().map(|r| r.1.len()).sum::<usize>()
    );
    if a.franka_logs {
        write_comparison_logs(&cmp, &dir)?;
        println!("wrote {}/franka_<preset>_<k>.csv", dir.display());
    }
    if let Some(j) = a.decompose {
        let tm = &exp.plan.timing;
        let (table, json, figure) =
            decompose_comparison(&cmp, usize::from(j), tm.t_h - 0.05, tm.t_l);
        print!("{table}");
        let stem = dir.join(format!("decomposition_j{j}"));
        trace::write_json(&stem.with_extension("json"), &json)?;
        trace::write_atomic(&stem.with_extension("svg"), figure.to_svg().as_bytes())?;
        println!("wrote {0}.json and {0}.svg", stem.display());
    }
    if a.ablate {
        let runs = exp.ablate(seed, cmp, &mut bar)?;
        let (table, json) = ablation_table(&runs);
        println!("ablations (ref = first controller, cmp = last; d = cmp vs ref):");
        print!("{table}");
        trace::write_json(&dir.join("ablation.json"), &json)?;
        println!("wrote {}/ablation.json", dir.display());
    }
    Ok(())
}
