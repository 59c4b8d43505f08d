//! Bounded reads of input files: every config, experiment, presets file, libfranka log and
//! resume state the crate (and the CLI and the optimizer on top) reads goes through
//! [`read_to_string`], which opens a path only if it is a regular file and reads at most the
//! size limit of its [`InputKind`] (`docs/faults.md`, "What an input file may be").
//!
//! Without it a FIFO given as a preset blocks a run for ever (`open(2)` waits for a writer) and a
//! link to `/dev/zero` is read until the memory runs out. The path is opened non-blocking (a
//! FIFO opened so returns at once) and checked by `fstat(2)` on the open handle, so a file
//! swapped after the check is checked again.

use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

use crate::error::{Error, Result};

/// What an input file holds, and so how large it may be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum InputKind {
    /// A TOML config file, an experiment, a presets file (`controllers.toml`, `tuned.toml`,
    /// `learned.toml`) or a calibration file: 1 MiB, forty times the largest shipped one
    /// (`configs/fr3.toml`, 25 KiB).
    Config,
    /// A libfranka strike log (CSV at 1 kHz): 64 MiB, twice a 60 s log (the longest trial
    /// `timing.t_l` allows) of its 36 columns at 15 characters each (32 MB).
    Log,
    /// A resume state or a report (`cmaes_state.json`, `report.json`): 16 MiB; a state holds one
    /// mean, covariance and history of at most a few thousand generations of a search of tens of
    /// parameters (the shipped runs': under 200 KiB).
    State,
}

impl InputKind {
    /// The size limit in bytes.
    pub const fn limit(self) -> u64 {
        match self {
            InputKind::Config => 1 << 20,
            InputKind::Log => 64 << 20,
            InputKind::State => 16 << 20,
        }
    }

    /// What the kind is, for error messages.
    pub const fn what(self) -> &'static str {
        match self {
            InputKind::Config => "a TOML config file",
            InputKind::Log => "a libfranka log (CSV)",
            InputKind::State => "a JSON state or report",
        }
    }
}

/// `n` bytes as `1 MiB`, `64 MiB`, `512 B`.
fn bytes(n: u64) -> String {
    if n >= 1 << 20 && n % (1 << 20) == 0 {
        format!("{} MiB", n >> 20)
    } else if n >= 1 << 10 && n % (1 << 10) == 0 {
        format!("{} KiB", n >> 10)
    } else {
        format!("{n} B")
    }
}

/// What a file type is, in words.
fn type_name(t: std::fs::FileType) -> &'static str {
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a named pipe (FIFO)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// Refuses `meta` unless it is a regular file of at most the kind's limit.
fn check(path: &Path, kind: InputKind, meta: &std::fs::Metadata) -> Result<()> {
    let expected = format!(
        "expected a regular file of at most {} ({})",
        bytes(kind.limit()),
        kind.what()
    );
    if !meta.file_type().is_file() {
        return Err(Error::config(
            path,
            "<file>",
            format!("{expected}, found {}", type_name(meta.file_type())),
        ));
    }
    if meta.len() > kind.limit() {
        return Err(Error::config(
            path,
            "<file>",
            format!("{expected}, found {} bytes", meta.len()),
        ));
    }
    Ok(())
}

/// The bytes of `path`, a regular file of at most `kind`'s limit; errors name the path
/// (`PATH: <file>: expected a regular file of at most 1 MiB (a TOML config file), found a named
/// pipe (FIFO)`), or are the I/O error on it (a missing file: `PATH: No such file ...`).
pub fn read(path: &Path, kind: InputKind) -> Result<Vec<u8>> {
    // A stat first: a directory opens fine, a device may have side effects on open.
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    check(path, kind, &meta)?;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    check(path, kind, &meta)?;
    let mut buf = Vec::with_capacity(meta.len() as usize);
    file.take(kind.limit() + 1)
        .read_to_end(&mut buf)
        .map_err(|e| Error::io(path, e))?;
    if buf.len() as u64 > kind.limit() {
        return Err(Error::config(
            path,
            "<file>",
            format!(
                "expected a regular file of at most {} ({}), found one that grew past it while read",
                bytes(kind.limit()),
                kind.what()
            ),
        ));
    }
    Ok(buf)
}

/// The text of `path` ([`read`], then UTF-8).
pub fn read_to_string(path: &Path, kind: InputKind) -> Result<String> {
    String::from_utf8(read(path, kind)?).map_err(|e| {
        Error::config(
            path,
            "<file>",
            format!(
                "expected UTF-8 text ({}), found a byte that is not at offset {}",
                kind.what(),
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("hammer-input-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn message(r: Result<String>) -> String {
        r.expect_err("refused").to_string()
    }

    #[test]
    fn a_regular_file_under_the_limit_reads_back() {
        let d = tmp("ok");
        let p = d.join("a.toml");
        std::fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_to_string(&p, InputKind::Config).unwrap(), "x = 1\n");
        // Exactly the limit is accepted, one byte more refused naming the size.
        std::fs::write(&p, vec![b'#'; InputKind::Config.limit() as usize]).unwrap();
        assert!(read_to_string(&p, InputKind::Config).is_ok());
        std::fs::write(&p, vec![b'#'; InputKind::Config.limit() as usize + 1]).unwrap();
        let m = message(read_to_string(&p, InputKind::Config));
        assert!(
            m.contains("<file>: expected a regular file of at most 1 MiB (a TOML config file), found 1048577 bytes"),
            "{m}"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_directory_a_fifo_a_device_and_not_utf8_are_refused_naming_the_path() {
        let d = tmp("kinds");
        let m = message(read_to_string(&d, InputKind::Config));
        assert!(m.starts_with(&format!("{}: <file>: expected a regular file", d.display())));
        assert!(m.ends_with("found a directory"), "{m}");
        let fifo = d.join("fifo.toml");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let m = message(read_to_string(&fifo, InputKind::Log));
        assert!(m.ends_with("found a named pipe (FIFO)"), "{m}");
        assert!(m.contains("at most 64 MiB (a libfranka log (CSV))"), "{m}");
        let zero = d.join("zero.json");
        std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
        let m = message(read_to_string(&zero, InputKind::State));
        assert!(m.ends_with("found a character device"), "{m}");
        let bin = d.join("bin.toml");
        std::fs::write(&bin, [b'a', 0xff, b'b']).unwrap();
        let m = message(read_to_string(&bin, InputKind::Config));
        assert!(m.contains("expected UTF-8 text"), "{m}");
        assert!(m.ends_with("at offset 1"), "{m}");
        let missing = d.join("missing.toml");
        let m = message(read_to_string(&missing, InputKind::Config));
        assert!(m.starts_with(&missing.display().to_string()), "{m}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
