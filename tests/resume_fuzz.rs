//! Fuzz of the resume files (issue 14): `cmaes_state.json` of a finished `hammer tune` and
//! `hammer calibrate` run, damaged in every way a user or a crash can damage it (truncated at many
//! byte offsets, garbage, empty, not UTF-8, another JSON type, a field removed or of another
//! type, another format version, a step size of zero, a vector of another length, the state of
//! another seed, target or command), then `--resume`d.
//!
//! The property: the run is refused with exit 1 and an error naming `cmaes_state.json` (never a
//! panic, never a silent restart: the directory's files are left as they were), or it resumes
//! and its report equals the uninterrupted run's (a truncation that keeps the JSON whole).
//! `RESUME_FUZZ_OFFSETS` (default 16) sets the truncation offsets per file.

#[path = "common/cli.rs"]
mod cli;

use std::path::Path;
use std::process::Command;

fn run(args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hammer"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn ok(args: &[&str], out: &Path) {
    let o = run(args, out);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn report(dir: &Path) -> serde_json::Value {
    let mut r = cli::json(&dir.join("report.json"));
    strip_wall(&mut r);
    r
}

fn strip_wall(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(o) => {
            o.remove("wall_s");
            o.values_mut().for_each(strip_wall);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_wall),
        _ => {}
    }
}

fn snapshot_of(w: &mut serde_json::Value) -> &mut serde_json::Value {
    if w.get("snapshot").is_some() {
        return &mut w["snapshot"];
    }
    w
}

/// Every damaged version of `state` (a JSON object), with a name.
fn damaged(state: &[u8], offsets: usize, extra: Vec<(String, Vec<u8>)>) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = Vec::new();
    let n = state.len();
    for k in 0..offsets {
        let at = k * n / offsets;
        out.push((
            format!("truncated at byte {at} of {n}"),
            state[..at].to_vec(),
        ));
    }
    // The last byte (a newline, or the closing brace).
    out.push((
        format!("truncated at byte {} of {n}", n - 1),
        state[..n - 1].to_vec(),
    ));
    for (what, bytes) in [
        ("empty", b"".to_vec()),
        ("whitespace", b" \n\t".to_vec()),
        ("null", b"null".to_vec()),
        ("an array", b"[1, 2, 3]".to_vec()),
        ("a string", b"\"state\"".to_vec()),
        ("an empty object", b"{}".to_vec()),
        ("not UTF-8", vec![0xff, 0xfe, 0x00, 0x7b, 0x80]),
        (
            "binary garbage",
            (0..512u32).map(|i| (i * 131 % 251) as u8).collect(),
        ),
        ("doubled", [state, state].concat()),
        ("a huge number", b"{\"version\": 1e400}".to_vec()),
    ] {
        out.push((what.into(), bytes));
    }
    let v: serde_json::Value = serde_json::from_slice(state).unwrap();
    let edit = |what: &str, f: &dyn Fn(&mut serde_json::Value)| {
        let mut w = v.clone();
        f(&mut w);
        (what.to_string(), serde_json::to_vec(&w).unwrap())
    };
    // The snapshot's fields sit at the top (tune) or under "snapshot" (calibrate).
    let on = |f: fn(&mut serde_json::Value)| move |w: &mut serde_json::Value| f(snapshot_of(w));
    out.push(edit(
        "another format version",
        &on(|s| s["version"] = 999.into()),
    ));
    out.push(edit(
        "version removed",
        &on(|s| {
            s.as_object_mut().unwrap().remove("version");
        }),
    ));
    out.push(edit(
        "run removed",
        &on(|s| {
            s.as_object_mut().unwrap().remove("run");
        }),
    ));
    out.push(edit(
        "sigma a string",
        &on(|s| s["run"]["sigma"] = "big".into()),
    ));
    out.push(edit("sigma zero", &on(|s| s["run"]["sigma"] = 0.0.into())));
    out.push(edit(
        "sigma negative",
        &on(|s| s["run"]["sigma"] = (-0.5).into()),
    ));
    out.push(edit(
        "mean shorter",
        &on(|s| {
            s["run"]["mean"].as_array_mut().unwrap().pop();
        }),
    ));
    out.push(edit(
        "mean longer",
        &on(|s| {
            s["run"]["mean"].as_array_mut().unwrap().push(0.5.into());
        }),
    ));
    out.push(edit(
        "mean null",
        &on(|s| s["run"]["mean"][0] = serde_json::Value::Null),
    ));
    out.push(edit("x0 emptied", &on(|s| s["x0"] = serde_json::json!([]))));
    out.push(edit(
        "rng seed short",
        &on(|s| s["rng_seed"] = serde_json::json!([1, 2, 3])),
    ));
    out.push(edit(
        "word position not a number",
        &on(|s| s["rng_word_pos"] = "x".into()),
    ));
    out.push(edit(
        "negative evaluations",
        &on(|s| s["evaluations"] = (-3).into()),
    ));
    out.push(edit(
        "an unknown field in run",
        &on(|s| s["run"]["extra"] = 1.into()),
    ));
    out.extend(extra);
    out
}

/// Resumes from each damaged state in a copy of `finished`; checks the property.
fn fuzz(
    tag: &str,
    args: &[&str],
    finished: &Path,
    extra: Vec<(String, Vec<u8>)>,
) -> (usize, usize) {
    let offsets: usize = std::env::var("RESUME_FUZZ_OFFSETS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(16);
    let state = std::fs::read(finished.join("cmaes_state.json")).unwrap();
    let want = report(finished);
    let mut resume = args.to_vec();
    resume.push("--resume");
    let (mut refused, mut resumed) = (0, 0);
    let dir = finished.with_file_name(format!("{tag}-case"));
    for (what, bytes) in damaged(&state, offsets, extra) {
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for e in std::fs::read_dir(finished).unwrap().flatten() {
            if e.path().is_file() {
                std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
            }
        }
        std::fs::write(dir.join("cmaes_state.json"), &bytes).unwrap();
        let before = std::fs::read(dir.join("report.json")).unwrap();
        let o = run(&resume, &dir);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{tag}, {what}: a panic: {err}");
        if o.status.success() {
            assert_eq!(
                report(&dir),
                want,
                "{tag}, {what}: resumed to another result"
            );
            resumed += 1;
        } else {
            assert_eq!(o.status.code(), Some(1), "{tag}, {what}: {err}");
            assert!(
                err.contains("cmaes_state.json") && err.contains("error:"),
                "{tag}, {what}: the error does not name the file: {err}"
            );
            // No silent restart: nothing was rewritten.
            assert_eq!(
                std::fs::read(dir.join("cmaes_state.json")).unwrap(),
                bytes,
                "{tag}, {what}: the state was rewritten"
            );
            assert_eq!(
                std::fs::read(dir.join("report.json")).unwrap(),
                before,
                "{tag}, {what}: the report was rewritten"
            );
            refused += 1;
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "{tag}: {refused} damaged states refused naming the file, {resumed} resumed to the same report"
    );
    (refused, resumed)
}

const TUNE: [&str; 9] = [
    "tune",
    "--target-force",
    "1150",
    "--budget",
    "18",
    "--seed",
    "3",
    "--refine-iterations",
    "0",
];

#[test]
fn damaged_resume_files_are_refused_naming_the_file_or_resume_exactly() {
    let base = cli::scratch("resume-fuzz");
    let spec = base.join("small.toml");
    std::fs::write(&spec, cli::small_calibration(12)).unwrap();
    let cal_args = ["calibrate", spec.to_str().unwrap()];
    // Finished runs, and the states of other searches.
    let (tune_dir, cal_dir) = (base.join("tune"), base.join("calibrate"));
    ok(&TUNE, &tune_dir);
    ok(&cal_args, &cal_dir);
    let other_seed = base.join("tune-seed4");
    let mut seed4 = TUNE;
    seed4[6] = "4";
    ok(&seed4, &other_seed);
    let other_target = base.join("tune-1300");
    let mut t1300 = TUNE;
    t1300[2] = "1300";
    ok(&t1300, &other_target);
    let other_spec = base.join("other.toml");
    std::fs::write(
        &other_spec,
        cli::small_calibration(12).replace("value = 11.0", "value = 12.0"),
    )
    .unwrap();
    let other_cal = base.join("calibrate-other");
    ok(&["calibrate", other_spec.to_str().unwrap()], &other_cal);
    let state = |d: &Path| std::fs::read(d.join("cmaes_state.json")).unwrap();
    let tune_extra = vec![
        ("another seed's state".to_string(), state(&other_seed)),
        ("another target's state".to_string(), state(&other_target)),
        ("a calibration's state".to_string(), state(&cal_dir)),
    ];
    let cal_extra = vec![
        (
            "another calibration file's state".to_string(),
            state(&other_cal),
        ),
        ("a tuning's state".to_string(), state(&tune_dir)),
    ];
    let (a, _) = fuzz("tune", &TUNE, &tune_dir, tune_extra);
    let (b, _) = fuzz("calibrate", &cal_args, &cal_dir, cal_extra);
    assert!(a > 30 && b > 30, "{a} {b}");
    let _ = std::fs::remove_dir_all(&base);
}
