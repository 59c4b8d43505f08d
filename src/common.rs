//! Pieces every command shares: the checked `--config` directory and the locked `--out`.

use std::path::Path;

use hammer_env::config::ConfigSource;
use hammer_env::trace::DirLock;

/// The config source of `--config DIR`: the embedded defaults without it; with it, `DIR` must
/// be a directory of known config files (a missing, empty or misspelled directory is an error
/// naming the path, never a silent run on the defaults).
pub fn config_source(dir: Option<&Path>) -> Result<ConfigSource, hammer_env::Error> {
    match dir {
        None => Ok(ConfigSource::embedded()),
        Some(d) => ConfigSource::checked_dir(d),
    }
}

/// Locks the output directory `dir` for this run (created if needed), before any work: an
/// unwritable `--out` fails at once, and a second run into the same directory is refused
/// while this one writes it.
pub fn lock_out(dir: &Path) -> Result<DirLock, hammer_env::Error> {
    DirLock::acquire(dir)
}

/// Prints `message` as a warning on stderr.
pub fn warn(message: &str) {
    eprintln!("warning: {message}");
}

/// `--resume` into `dir` without `dir/cmaes_state.json` (a run stopped before its first
/// generation was saved, or a first run): said on stderr, and the search starts from the
/// beginning (which is what the stopped run had done). Returns whether to resume.
pub fn resume_state(dir: &Path, resume: bool) -> bool {
    let state = dir.join("cmaes_state.json");
    if resume && !state.exists() {
        warn(&format!(
            "--resume: {} does not exist (no generation of an earlier run was saved); starting the search from the beginning",
            state.display()
        ));
        return false;
    }
    resume
}
