//! Configuration files: where they come from, how they are parsed, how errors are reported.
//!
//! Every file has an embedded default (the repository's `configs/` directory, compiled in), so
//! the simulator runs with no files at all. A user directory given with [`ConfigSource::dir`]
//! overrides the defaults file by file: a file present there replaces the embedded one whole.
//!
//! Errors name the file, the dotted key and what was expected:
//! `configs/hammer.toml: head.mass: invalid type: string "heavy", expected f64 (line 12)`.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

/// Embedded copies of `configs/*.toml`.
const EMBEDDED: &[(&str, &str)] = &[
    ("fr3.toml", include_str!("../../../configs/fr3.toml")),
    ("hammer.toml", include_str!("../../../configs/hammer.toml")),
    (
        "loadcell.toml",
        include_str!("../../../configs/loadcell.toml"),
    ),
    ("nail.toml", include_str!("../../../configs/nail.toml")),
    ("sim.toml", include_str!("../../../configs/sim.toml")),
    ("strike.toml", include_str!("../../../configs/strike.toml")),
    (
        "gearbox.toml",
        include_str!("../../../configs/gearbox.toml"),
    ),
    ("tune.toml", include_str!("../../../configs/tune.toml")),
    ("gains.toml", include_str!("../../../configs/gains.toml")),
    (
        "controllers.toml",
        include_str!("../../../configs/controllers.toml"),
    ),
    (
        "experiments/exp1.toml",
        include_str!("../../../configs/experiments/exp1.toml"),
    ),
    (
        "experiments/exp2.toml",
        include_str!("../../../configs/experiments/exp2.toml"),
    ),
    (
        "experiments/exp3.toml",
        include_str!("../../../configs/experiments/exp3.toml"),
    ),
];

/// `configs/stiff`, embedded: the earlier default model (the hammer rigid on link 7, the stiff
/// joint-7 sensor, the paper's trigger), for `hammer_gym`'s `-v0` environments.
const STIFF: &[(&str, &str)] = &[
    (
        "hammer.toml",
        include_str!("../../../configs/stiff/hammer.toml"),
    ),
    (
        "gearbox.toml",
        include_str!("../../../configs/stiff/gearbox.toml"),
    ),
    (
        "controllers.toml",
        include_str!("../../../configs/stiff/controllers.toml"),
    ),
    (
        "loadcell.toml",
        include_str!("../../../configs/stiff/loadcell.toml"),
    ),
    (
        "experiments/exp1.toml",
        include_str!("../../../configs/stiff/experiments/exp1.toml"),
    ),
    (
        "experiments/exp2.toml",
        include_str!("../../../configs/stiff/experiments/exp2.toml"),
    ),
    (
        "experiments/exp3.toml",
        include_str!("../../../configs/stiff/experiments/exp3.toml"),
    ),
];

/// `configs/fitted_v1`, embedded: the fitted default until 2026-12-17 (fitted on the
/// first-order flight step, which it keeps), for `hammer_gym`'s `-v1` environments.
const FITTED_V1: &[(&str, &str)] = &[
    (
        "hammer.toml",
        include_str!("../../../configs/fitted_v1/hammer.toml"),
    ),
    (
        "gearbox.toml",
        include_str!("../../../configs/fitted_v1/gearbox.toml"),
    ),
    (
        "sim.toml",
        include_str!("../../../configs/fitted_v1/sim.toml"),
    ),
    (
        "experiments/exp1.toml",
        include_str!("../../../configs/fitted_v1/experiments/exp1.toml"),
    ),
    (
        "experiments/exp2.toml",
        include_str!("../../../configs/fitted_v1/experiments/exp2.toml"),
    ),
    (
        "experiments/exp3.toml",
        include_str!("../../../configs/fitted_v1/experiments/exp3.toml"),
    ),
];

/// `configs/fitted_v2`, embedded: the fitted default until 2026-12-18 (one gear friction for
/// every joint, Exp 1's B at joint 4 not fitted), for `hammer_gym`'s `-v2` environments and the
/// held and adapt environments' `-v0`.
const FITTED_V2: &[(&str, &str)] = &[
    (
        "hammer.toml",
        include_str!("../../../configs/fitted_v2/hammer.toml"),
    ),
    (
        "gearbox.toml",
        include_str!("../../../configs/fitted_v2/gearbox.toml"),
    ),
    (
        "experiments/exp1.toml",
        include_str!("../../../configs/fitted_v2/experiments/exp1.toml"),
    ),
    (
        "experiments/exp2.toml",
        include_str!("../../../configs/fitted_v2/experiments/exp2.toml"),
    ),
    (
        "experiments/exp3.toml",
        include_str!("../../../configs/fitted_v2/experiments/exp3.toml"),
    ),
];

/// The embedded models by name: `"fitted"` (the default), `"fitted_v2"` and `"fitted_v1"`
/// (`configs/fitted_v2`, `configs/fitted_v1`: the earlier fits) and `"stiff"` (`configs/stiff`).
pub const MODELS: [&str; 4] = ["fitted", "fitted_v2", "fitted_v1", "stiff"];

/// Where configuration files are read from: in-memory texts, then a directory, then an embedded
/// model's files, then the embedded defaults, file by file.
#[derive(Clone, Debug, Default)]
pub struct ConfigSource {
    dir: Option<PathBuf>,
    /// The embedded model's name and files over the defaults (`None`: the fitted default's).
    model: Option<(&'static str, &'static [(&'static str, &'static str)])>,
    /// Files given as text (name, text), read before the directory: a calibration's candidate
    /// configs, edited in memory.
    texts: std::sync::Arc<Vec<(String, String)>>,
}

impl ConfigSource {
    /// The embedded defaults only.
    pub fn embedded() -> Self {
        Self::default()
    }

    /// Files in `dir` override the embedded defaults of the same name.
    pub fn dir(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: Some(dir.into()),
            ..Self::default()
        }
    }

    /// [`ConfigSource::dir`], checked first: `dir` must be a directory holding at least one
    /// known config file (see [`file_names`]), and every `.toml` file at its top level must be
    /// one of them (or [`IGNORED_FILES`]: `hammer tune`'s `tuned.toml` beside its
    /// `controllers.toml`). `experiments/` may hold experiments of any name; other files
    /// (JSON, CSV, SVG, subdirectories) are ignored. Without this check a misspelled or missing
    /// directory would silently run the embedded defaults.
    pub fn checked_dir(dir: impl Into<PathBuf>) -> Result<Self> {
        let dir = dir.into();
        check_config_dir(&dir)?;
        Ok(Self::dir(dir))
    }

    /// The embedded model `name` (one of [`MODELS`]) under this source's directory and texts.
    pub fn with_model(mut self, name: &str) -> Result<Self> {
        self.model = match name {
            "fitted" => None,
            "fitted_v2" => Some(("fitted_v2", FITTED_V2)),
            "fitted_v1" => Some(("fitted_v1", FITTED_V1)),
            "stiff" => Some(("stiff", STIFF)),
            _ => {
                return Err(Error::InvalidArgument {
                    what: "model".into(),
                    message: format!("expected one of {MODELS:?}, found {name:?}"),
                });
            }
        };
        Ok(self)
    }

    /// This source with the file `name` replaced by `text` (labelled `<memory>/name` in errors).
    pub fn with_text(&self, name: &str, text: String) -> Self {
        let mut texts: Vec<(String, String)> = self
            .texts
            .iter()
            .filter(|(n, _)| n != name)
            .cloned()
            .collect();
        texts.push((name.to_string(), text));
        Self {
            texts: std::sync::Arc::new(texts),
            ..self.clone()
        }
    }

    /// The text of config file `name` and the label used in error messages.
    pub fn read(&self, name: &str) -> Result<(PathBuf, String)> {
        if let Some((_, text)) = self.texts.iter().find(|(n, _)| n == name) {
            return Ok((Path::new("<memory>").join(name), text.clone()));
        }
        if let Some(dir) = &self.dir {
            let path = dir.join(name);
            if path.exists() {
                let text = crate::input::read_to_string(&path, crate::input::InputKind::Config)?;
                return Ok((path, text));
            }
        }
        if let Some((model, files)) = self.model {
            if let Some((n, text)) = files.iter().find(|(n, _)| *n == name) {
                return Ok((
                    Path::new("<embedded>/configs").join(model).join(n),
                    text.to_string(),
                ));
            }
        }
        embedded(name)
    }

    /// Reads and parses config file `name`.
    pub fn load<T: DeserializeOwned>(&self, name: &str) -> Result<(PathBuf, T)> {
        let (label, text) = self.read(name)?;
        let value = parse(&label, &text)?;
        Ok((label, value))
    }
}

/// The names of every config file (relative to a config directory, e.g. `experiments/exp1.toml`).
pub fn file_names() -> impl Iterator<Item = &'static str> {
    EMBEDDED.iter().map(|(n, _)| *n)
}

/// `.toml` files a config directory may hold beside the config files, unread: `hammer tune`'s
/// `tuned.toml` (its output directory is a config directory through its `controllers.toml`).
pub const IGNORED_FILES: [&str; 1] = ["tuned.toml"];

/// What a config directory must be (see [`ConfigSource::checked_dir`]); errors name the path.
pub fn check_config_dir(dir: &Path) -> Result<()> {
    let known: Vec<&str> = file_names().collect();
    let fail = |message: String| Error::config(dir, "<directory>", message);
    let expected = "a directory holding at least one config file";
    let meta = match std::fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(fail(format!("no such directory; expected {expected}")));
        }
        Err(e) => return Err(Error::io(dir, e)),
    };
    if !meta.is_dir() {
        return Err(fail(format!(
            "not a directory; expected {expected} ({})",
            known.join(", ")
        )));
    }
    let mut found = 0;
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut names: Vec<String> = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        names.push(entry.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    for name in &names {
        let path = dir.join(name);
        if name == "experiments" && path.is_dir() {
            let sub = std::fs::read_dir(&path).map_err(|e| Error::io(&path, e))?;
            for e in sub.flatten() {
                if e.file_name().to_string_lossy().ends_with(".toml") {
                    found += 1;
                }
            }
        } else if name.ends_with(".toml") {
            if known.contains(&name.as_str()) {
                found += 1;
            } else if !IGNORED_FILES.contains(&name.as_str()) {
                return Err(Error::config(
                    path,
                    "<file>",
                    format!(
                        "not a config file name; expected one of {}",
                        known
                            .iter()
                            .filter(|n| !n.contains('/'))
                            .copied()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
    }
    if found == 0 {
        return Err(fail(format!(
            "holds no config file; expected {expected} ({})",
            known.join(", ")
        )));
    }
    Ok(())
}

/// The embedded default of config file `name`.
pub fn embedded(name: &str) -> Result<(PathBuf, String)> {
    EMBEDDED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, text)| (Path::new("<embedded>/configs").join(n), text.to_string()))
        .ok_or_else(|| {
            let known: Vec<&str> = EMBEDDED.iter().map(|(n, _)| *n).collect();
            Error::config(
                name,
                "<file>",
                format!("no such config file; expected one of {}", known.join(", ")),
            )
        })
}

/// Parses TOML `text` (from file `label`) into `T`, reporting the key path of any error.
///
/// A NaN or an infinity anywhere in the file is refused first, naming its key: no config value
/// means anything as NaN, and one a check misses (an unused key, a key checked only for its
/// sign) would reach the simulation silently (issue 14's config fuzz found `fr3.toml`'s
/// `flange.origin_rpy = [nan, ...]` loading and panicking in the first strike).
pub fn parse<T: DeserializeOwned>(label: &Path, text: &str) -> Result<T> {
    let de = toml::Deserializer::parse(text).map_err(|e| toml_error(label, "", text, &e))?;
    if let Ok(table) = text.parse::<toml::Table>() {
        if let Some((key, v)) = non_finite(&toml::Value::Table(table), String::new()) {
            return Err(Error::config(
                label,
                key,
                format!("expected a finite number, found {v}"),
            ));
        }
    }
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        let key = if key == "." { String::new() } else { key };
        toml_error(label, &key, text, e.inner())
    })
}

/// The dotted key (`a.b[2].c`) and value of the first NaN or infinity in `v`.
fn non_finite(v: &toml::Value, key: String) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(f) if !f.is_finite() => Some((key, *f)),
        toml::Value::Table(t) => t.iter().find_map(|(k, x)| {
            let key = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            non_finite(x, key)
        }),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| non_finite(x, format!("{key}[{i}]"))),
        _ => None,
    }
}

fn toml_error(label: &Path, key: &str, text: &str, e: &toml::de::Error) -> Error {
    let mut message = e.message().trim().to_string();
    if let Some(span) = e.span() {
        let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
        message = format!("{message} (line {line})");
    }
    Error::config(label, if key.is_empty() { "<root>" } else { key }, message)
}

/// A parameter struct read from one config file and validated after parsing.
pub trait ConfigFile: DeserializeOwned {
    /// The file name in `configs/` (e.g. `hammer.toml`).
    const FILE: &'static str;

    /// Physical validity; errors name `file` and the key.
    fn validate(&self, file: &Path) -> Result<()>;

    /// Reads, parses and validates the file from `source`.
    fn load(source: &ConfigSource) -> Result<Self> {
        let (file, value) = source.load::<Self>(Self::FILE)?;
        value.validate(&file)?;
        Ok(value)
    }
}

/// `v` as written by hand: `20`, `0.5`, `1e11`, `1e300`.
pub(crate) fn short(v: f64) -> String {
    let a = v.abs();
    if v != 0.0 && a.is_finite() && !(1e-3..1e4).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Validation helpers: each returns a [`Error::Config`] naming `file` and `key`.
pub(crate) struct Check<'a> {
    pub file: &'a Path,
}

impl Check<'_> {
    /// `value` must be finite and > 0.
    pub fn positive(&self, key: &str, value: f64, unit: &str) -> Result<()> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(Error::config(
                self.file,
                key,
                format!("expected a positive value in {unit}, found {value}"),
            ))
        }
    }

    /// `value` must be finite and >= 0.
    pub fn non_negative(&self, key: &str, value: f64, unit: &str) -> Result<()> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(Error::config(
                self.file,
                key,
                format!("expected a non-negative value in {unit}, found {value}"),
            ))
        }
    }

    /// `value` must be finite and within `[lo, hi]` (`lo` excluded if `open_lo`): the plausible
    /// range of a physical parameter, so that a typo (`1e300`) is named before a simulation
    /// diverges on it.
    pub fn within(
        &self,
        key: &str,
        value: f64,
        (lo, hi): (f64, f64),
        open_lo: bool,
        unit: &str,
    ) -> Result<()> {
        let above = if open_lo { value > lo } else { value >= lo };
        if value.is_finite() && above && value <= hi {
            Ok(())
        } else {
            let open = if open_lo { "(" } else { "[" };
            Err(Error::config(
                self.file,
                key,
                format!(
                    "expected a value in {unit} within the plausible range {open}{}, {}], found {}",
                    short(lo),
                    short(hi),
                    short(value)
                ),
            ))
        }
    }

    /// `value` must be finite.
    pub fn finite(&self, key: &str, values: &[f64]) -> Result<()> {
        match values.iter().find(|v| !v.is_finite()) {
            None => Ok(()),
            Some(v) => Err(Error::config(
                self.file,
                key,
                format!("expected finite numbers, found {v}"),
            )),
        }
    }

    /// A free-form failed condition.
    pub fn fail(&self, key: &str, message: impl Into<String>) -> Error {
        Error::config(self.file, key, message)
    }
}
