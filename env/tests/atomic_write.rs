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
