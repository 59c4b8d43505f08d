//! `hammer export-mjcf`: the FR3, the hammer and the load cell of the configs as a MuJoCo scene
//! (MJCF XML; `hammer_env::mjcf` says what is and is not exported).

use std::path::PathBuf;

use hammer_env::config::ConfigSource;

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
    if let Some(dir) = a.config.as_ref().filter(|d| !d.is_dir()) {
        let e = std::io::Error::new(std::io::ErrorKind::NotFound, "no such config directory");
        return Err(hammer_env::Error::io(dir, e));
    }
    let source = a
        .config
        .map_or_else(ConfigSource::embedded, ConfigSource::dir);
    let xml = hammer_env::mjcf::export(&source)?;
    match a.out {
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| hammer_env::Error::io(dir, e))?;
            }
            std::fs::write(&path, xml).map_err(|e| hammer_env::Error::io(&path, e))?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{xml}"),
    }
    Ok(())
}
