//! `hammer export-mjcf`: the FR3, the hammer and the load cell of the configs as a MuJoCo scene
//! (MJCF XML; `hammer_env::mjcf` says what is and is not exported).

use std::path::PathBuf;

use crate::common;

/// Options of `hammer export-mjcf`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory of config files overriding the embedded defaults (file by file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write the XML to this file (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<(), hammer_env::Error> {
    // Checked as every other command checks it: a missing, empty or misspelled directory is an
    // error, never the embedded defaults exported under its name.
    let source = common::config_source(a.config.as_deref())?;
    let xml = hammer_env::mjcf::export(&source)?;
    match a.out {
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| hammer_env::Error::io(dir, e))?;
            }
            // Through a temporary file and a rename: a full disk leaves the old scene whole.
            hammer_env::trace::write_atomic(&path, xml.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{xml}"),
    }
    Ok(())
}
