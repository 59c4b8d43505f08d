//! A parameter's config keys (`FILE:dotted.key[index]`) and the config files edited to its value.

use std::collections::BTreeMap;

use hammer_env::config::ConfigSource;

use super::spec::{CalibrationSpec, Mode};
use crate::error::Error;

/// `FILE:a.b[2].c`: a file and the path to a number in it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct KeyPath {
    file: String,
    path: Vec<(String, Option<usize>)>,
}

impl KeyPath {
    pub(super) fn parse(key: &str) -> Result<Self, String> {
        let (file, rest) = key
            .split_once(':')
            .ok_or_else(|| format!("expected FILE:dotted.key, found {key:?}"))?;
        let mut path = Vec::new();
        for seg in rest.split('.') {
            let (name, index) = match seg.split_once('[') {
                Some((n, i)) => {
                    let i = i
                        .strip_suffix(']')
                        .and_then(|i| i.parse::<usize>().ok())
                        .ok_or_else(|| format!("expected name[index] in {key:?}, found {seg:?}"))?;
                    (n, Some(i))
                }
                None => (seg, None),
            };
            if name.is_empty() {
                return Err(format!("empty key segment in {key:?}"));
            }
            path.push((name.to_string(), index));
        }
        Ok(Self {
            file: file.to_string(),
            path,
        })
    }

    /// Sets (or offsets) the number at the path of `doc`, creating a missing last key.
    fn apply(&self, doc: &mut toml::Value, value: f64, mode: Mode) -> Result<(), String> {
        let mut cur = doc;
        let n = self.path.len();
        for (k, (name, index)) in self.path.iter().enumerate() {
            let table = cur
                .as_table_mut()
                .ok_or_else(|| format!("{}: {name} is not in a table", self.file))?;
            let last = k + 1 == n && index.is_none();
            if last && mode == Mode::Set {
                table.insert(name.clone(), toml::Value::Float(value));
                return Ok(());
            }
            cur = table
                .get_mut(name)
                .ok_or_else(|| format!("{}: no key {name}", self.file))?;
            if let Some(i) = index {
                let len = cur.as_array().map_or(0, Vec::len);
                cur = cur
                    .as_array_mut()
                    .and_then(|a| a.get_mut(*i))
                    .ok_or_else(|| {
                        format!("{}: {name}[{i}] out of range (length {len})", self.file)
                    })?;
            }
        }
        let base = match cur {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => return Err(format!("{}: expected a number, found {other}", self.file)),
        };
        *cur = toml::Value::Float(match mode {
            Mode::Set => value,
            Mode::Offset => base + value,
        });
        Ok(())
    }
}

/// The config files of `base` with the parameters at `values`: (file name, text) per edited file.
pub fn edited_files(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
) -> Result<BTreeMap<String, String>, Error> {
    let mut docs: BTreeMap<String, toml::Value> = BTreeMap::new();
    for (p, &v) in spec.parameter.iter().zip(values) {
        for (i, key) in p.keys.iter().enumerate() {
            let v = v + p.key_offsets.get(i).copied().unwrap_or(0.0);
            let kp = KeyPath::parse(key).map_err(|m| hammer_env::Error::InvalidArgument {
                what: format!("parameter {:?}: key {key:?}", p.name),
                message: m,
            })?;
            if !docs.contains_key(&kp.file) {
                let (label, text) = base.read(&kp.file)?;
                let doc: toml::Value = hammer_env::config::parse(&label, &text)?;
                docs.insert(kp.file.clone(), doc);
            }
            let doc = docs.get_mut(&kp.file).expect("inserted");
            kp.apply(doc, v, p.mode)
                .map_err(|m| hammer_env::Error::InvalidArgument {
                    what: format!("parameter {:?}", p.name),
                    message: m,
                })?;
        }
    }
    Ok(docs
        .into_iter()
        .map(|(f, d)| (f, toml::to_string(&d).expect("TOML values serialize")))
        .collect())
}

/// The source `base` with the parameters at `values`.
pub fn source_at(
    spec: &CalibrationSpec,
    base: &ConfigSource,
    values: &[f64],
) -> Result<ConfigSource, Error> {
    let mut s = base.clone();
    for (f, t) in edited_files(spec, base, values)? {
        s = s.with_text(&f, t);
    }
    Ok(s)
}
