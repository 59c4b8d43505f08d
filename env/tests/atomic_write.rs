//! Regression test for issue 14's torn files: `write_atomic` used one fixed temporary name
//! (`<file>.tmp`), so two writers of one file collided (ENOENT, torn or mixed files). Now each
//! write has its own temporary file, and `DirLock` keeps a second run out of a locked directory.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use hammer_env::Error;
use hammer_env::trace::{DirLock, write_atomic};

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hammer-atomic-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writer `w`'s payload number `k`: 64 KiB of one letter, so a torn or mixed file shows.
fn payload(w: usize, k: usize) -> Vec<u8> {
    let mut v = vec![b'a' + (w % 26) as u8; 64 * 1024];
    v.extend(format!("\n{w} {k}\n").bytes());
    v
}

#[test]
fn concurrent_writers_of_one_file_never_tear_it() {
    let dir = scratch("writers");
    let path = dir.join("summary.json");
    write_atomic(&path, &payload(0, 0)).unwrap();
    let done = AtomicBool::new(false);
    std::thread::scope(|s| {
        let writers: Vec<_> = (0..4)
            .map(|w| {
                let path = &path;
                s.spawn(move || {
                    for k in 0..50 {
                        write_atomic(path, &payload(w, k)).unwrap();
                    }
                })
            })
            .collect();
        let reader = s.spawn(|| {
            let mut reads = 0;
            while !done.load(Ordering::Relaxed) {
                let bytes = std::fs::read(&path).unwrap();
                let tail = String::from_utf8_lossy(&bytes[64 * 1024..]).into_owned();
                let mut it = tail.split_whitespace().map(|x| x.parse::<usize>().unwrap());
                let (w, k) = (it.next().unwrap(), it.next().unwrap());
                assert_eq!(bytes, payload(w, k), "a torn or mixed file");
                reads += 1;
            }
            reads
        });
        for w in writers {
            w.join().unwrap();
        }
        done.store(true, Ordering::Relaxed);
        assert!(reader.join().unwrap() > 0);
    });
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["summary.json"], "temporary files left behind");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_locked_directory_refuses_a_second_lock_until_released() {
    let dir = scratch("lock");
    let first = DirLock::acquire(&dir).unwrap();
    match DirLock::acquire(&dir) {
        Err(Error::Locked { dir: d, .. }) => assert_eq!(d, dir),
        other => panic!("expected Error::Locked, found {other:?}"),
    }
    let msg = DirLock::acquire(&dir).unwrap_err().to_string();
    assert!(
        msg.contains("another hammer run") && msg.contains(".hammer.lock"),
        "{msg}"
    );
    drop(first);
    let again = DirLock::acquire(&dir).unwrap();
    assert!(again.path().ends_with(".hammer.lock"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_directory_is_refused_at_once() {
    let dir = scratch("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let err = DirLock::acquire(&file.join("out")).unwrap_err();
    assert!(matches!(err, Error::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("a-file"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run killed between writing a temporary file and renaming it leaves `.NAME.PID.N.tmp`; the
/// next run that locks the directory removes it (its process is gone), also in a subdirectory,
/// but keeps a live process's, other hidden files, and a subdirectory that is another run's
/// locked output directory.
#[test]
fn the_next_lock_removes_temporaries_of_dead_runs() {
    let dir = scratch("stale");
    // A pid no process has: above the kernel's pid_max (at most 2^22).
    let dead = 4_194_999u32;
    let live = std::process::id();
    let stale = [
        dir.join(format!(".report.json.{dead}.0.tmp")),
        dir.join(format!("config/.hammer.toml.{dead}.17.tmp")),
        dir.join(format!("config/experiments/.exp1.toml.{dead}.3.tmp")),
    ];
    let kept = [
        dir.join(format!(".report.json.{live}.0.tmp")),
        dir.join(".hidden.tmp"),
        dir.join(format!("report.json.{dead}.0.tmp")),
        dir.join(format!("other/.summary.json.{dead}.1.tmp")),
    ];
    for f in stale.iter().chain(&kept) {
        std::fs::create_dir_all(f.parent().unwrap()).unwrap();
        std::fs::write(f, b"{\"torn").unwrap();
    }
    std::fs::write(dir.join("other/.hammer.lock"), b"").unwrap();
    let lock = DirLock::acquire(&dir).unwrap();
    for f in &stale {
        assert!(!f.exists(), "{} left", f.display());
    }
    for f in &kept {
        assert!(f.exists(), "{} removed", f.display());
    }
    drop(lock);
    let _ = std::fs::remove_dir_all(&dir);
}
