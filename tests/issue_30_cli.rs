//! Regression tests for issue 30 (faults, round two) end to end: `hammer export-mjcf` refuses a
//! misspelled `--config` and writes atomically (a full disk leaves the old scene whole),
//! `hammer calibrate --budget 0` is refused, a preset file that is a FIFO or a link to
//! /dev/zero is refused at once, and `--fine-dt 1e-12` is refused before any strike.

#[path = "common/cli.rs"]
mod cli;

use std::ffi::OsStr;
use std::process::Command;

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

#[test]
fn export_mjcf_refuses_an_empty_or_misspelled_config_as_every_command_does() {
    let dir = cli::scratch("issue30-mjcf-config");
    let empty = dir.join("empty");
    std::fs::create_dir(&empty).unwrap();
    let err = cli::hammer_fails(&[&"export-mjcf", &"--config" as &dyn AsRef<OsStr>, &empty]);
    assert_mentions(&err, &["empty", "holds no config file"]);
    let typo = dir.join("typo");
    std::fs::create_dir(&typo).unwrap();
    std::fs::write(typo.join("hammr.toml"), "").unwrap();
    let err = cli::hammer_fails(&[&"export-mjcf", &"--config" as &dyn AsRef<OsStr>, &typo]);
    assert_mentions(&err, &["hammr.toml", "not a config file name"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_mjcf_on_a_full_disk_leaves_the_old_scene_whole() {
    let dir = cli::scratch("issue30-mjcf-full");
    let mnt = dir.join("mnt");
    std::fs::create_dir(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&mnt)
        .output();
    match mounted {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            eprintln!(
                "skipped: a 64 KiB tmpfs cannot be mounted here ({})",
                String::from_utf8_lossy(&o.stderr).trim()
            );
            let _ = std::fs::remove_dir_all(&dir);
            return;
        }
        Err(e) => {
            eprintln!("skipped: no mount(8) here ({e})");
            let _ = std::fs::remove_dir_all(&dir);
            return;
        }
    }
    let scene = mnt.join("scene.xml");
    let result = std::panic::catch_unwind(|| {
        cli::hammer(&[&"export-mjcf", &"--out" as &dyn AsRef<OsStr>, &scene]);
        let old = std::fs::read(&scene).unwrap();
        // Fill the disk but for less than another scene.
        let mut filler = Vec::new();
        let mut n = 0;
        loop {
            let f = mnt.join(format!("fill{n}"));
            if std::fs::write(&f, vec![0u8; 4096]).is_err() {
                let _ = std::fs::remove_file(&f);
                break;
            }
            filler.push(f);
            n += 1;
        }
        let err = cli::hammer_fails(&[&"export-mjcf", &"--out" as &dyn AsRef<OsStr>, &scene]);
        assert_mentions(&err, &["No space left on device"]);
        assert_eq!(
            std::fs::read(&scene).unwrap(),
            old,
            "the old scene was torn"
        );
        let left: Vec<_> = std::fs::read_dir(&mnt)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect();
        assert!(left.is_empty(), "temporaries left: {left:?}");
    });
    let _ = Command::new("umount").arg(&mnt).status();
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = result {
        std::panic::resume_unwind(e);
    }
}

#[test]
fn calibrate_budget_zero_is_refused_not_the_files_budget() {
    let dir = cli::scratch("issue30-calibrate-budget");
    let file = dir.join("cal.toml");
    std::fs::write(&file, cli::small_calibration(4)).unwrap();
    let out = dir.join("out");
    let err = cli::hammer_fails(&[
        &"calibrate",
        &file as &dyn AsRef<OsStr>,
        &"--budget",
        &"0",
        &"--out",
        &out,
    ]);
    assert_mentions(
        &err,
        &["--budget", "expected at least 1 evaluation, found 0"],
    );
    assert!(!out.join("report.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_preset_file_that_is_a_fifo_or_dev_zero_is_refused_at_once() {
    let dir = cli::scratch("issue30-fifo");
    let fifo = dir.join("learned.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let out = dir.join("out");
    let err = cli::hammer_fails(&[&"compare", &fifo as &dyn AsRef<OsStr>, &"--out", &out]);
    assert_mentions(&err, &["learned.toml", "found a named pipe (FIFO)"]);
    std::fs::remove_file(&fifo).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &fifo).unwrap();
    let err = cli::hammer_fails(&[&"compare", &fifo as &dyn AsRef<OsStr>, &"--out", &out]);
    assert_mentions(&err, &["learned.toml", "found a character device"]);
    let err = cli::hammer_fails(&[&"simulate", &"--fine-dt", &"1e-12"]);
    assert_mentions(&err, &["--fine-dt", "stepping.fine_dt", "[1e-7, 0.01]"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn trials_that_never_switch_to_m3_are_warned_and_counted() {
    let dir = cli::scratch("issue30-no-switch");
    let file = dir.join("never.toml");
    // B's pulse with a trigger no impact reaches: the controller stays in M2.
    std::fs::write(
        &file,
        "[never]\nalpha = 0.0\nbeta = 0.0\ngamma = 0.0\nzeta = 0.0\ntrigger_nm = 1e6\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_hammer"))
        .args(["compare"])
        .arg(&file)
        .args(["--presets", "B", "--trials", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_mentions(
        &err,
        &["warning: never: 1 of 1 trials", "never switched to M3"],
    );
    assert!(!err.contains("B: 1 of 1"), "{err}");
    let s = cli::json(&out.join("summary.json"));
    assert_eq!(s["controllers"]["never"]["trials_without_switch"], 1);
    assert_eq!(s["controllers"]["B"]["trials_without_switch"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}
