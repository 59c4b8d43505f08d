//! Fuzz of every embedded config file (issue 14): every key of every file of both embedded models
//! (`configs/*.toml`, `configs/experiments/*.toml` and `configs/stiff`'s) mutated in turn, a
//! deterministic enumeration of keys x mutations (wrong type, NaN, inf, -inf, sign flip, 1e300,
//! zero, empty string or array, key removed, an unknown key added to each table).
//!
//! The property, for every mutated file: loading it either succeeds, or fails with an error whose
//! message names the file, the key (the mutated key, or the table holding it for a check across
//! keys) and what was expected; never a panic. If it loads, a short simulation on it (the PD
//! strike of `hammer simulate` for the model and strike files, one trial per affected preset for
//! the presets and experiments) ends with finite figures or a clear error (a divergence named as
//! such), never a NaN and never a panic. `tune.toml` is loaded and validated as `hammer tune` does.
//!
//! `CONFIG_FUZZ_SIMS=N` caps the simulations (default: every distinct loaded setup);
//! `CONFIG_FUZZ_REPORT=1` prints every case. `scripts/fuzz.sh` runs it with the counts printed.

use std::collections::{BTreeMap, HashSet};
use std::hash::{Hash, Hasher};
use std::panic::{AssertUnwindSafe, catch_unwind};

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_env::experiment::{Experiment, Variant};
use hammer_env::metrics::StrikeMetrics;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::strike::{self, StrikeParams, StrikePlan};
use hammer_optimize::settings::TuneConfig;
use toml::Value;

/// One step of a key path.
#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Mutation {
    WrongType,
    Nan,
    Inf,
    NegInf,
    SignFlip,
    Huge,
    Zero,
    Empty,
    Removed,
    UnknownKey,
}

const UNKNOWN_KEY: &str = "fuzz_unknown_key";

/// Every (path, mutation) of `table`: numbers (also each element of a numeric array) get every
/// numeric mutation, strings the empty string, arrays the empty array, every key a wrong type
/// and its removal, every table an unknown key.
fn cases(table: &toml::Table) -> Vec<(Vec<Seg>, Mutation)> {
    fn walk(v: &Value, path: &mut Vec<Seg>, out: &mut Vec<(Vec<Seg>, Mutation)>, is_key: bool) {
        use Mutation::*;
        let numeric = [Nan, Inf, NegInf, SignFlip, Huge, Zero];
        if is_key {
            out.push((path.clone(), WrongType));
            out.push((path.clone(), Removed));
        }
        match v {
            Value::Table(t) => {
                out.push((path.clone(), UnknownKey));
                for (k, x) in t {
                    path.push(Seg::Key(k.clone()));
                    walk(x, path, out, true);
                    path.pop();
                }
            }
            Value::Array(a) => {
                out.push((path.clone(), Empty));
                for (i, x) in a.iter().enumerate() {
                    path.push(Seg::Index(i));
                    match x {
                        Value::Table(_) => walk(x, path, out, false),
                        Value::Integer(_) | Value::Float(_) => {
                            out.extend(numeric.iter().map(|m| (path.clone(), *m)));
                            out.push((path.clone(), WrongType));
                        }
                        _ => out.push((path.clone(), WrongType)),
                    }
                    path.pop();
                }
            }
            Value::Integer(_) | Value::Float(_) => {
                out.extend(numeric.iter().map(|m| (path.clone(), *m)))
            }
            Value::String(_) => out.push((path.clone(), Empty)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(
        &Value::Table(table.clone()),
        &mut Vec::new(),
        &mut out,
        false,
    );
    out
}

/// `table` with `m` applied at `path` (`None`: the mutation does not apply there).
fn mutate(table: &toml::Table, path: &[Seg], m: Mutation) -> Option<toml::Table> {
    let mut root = Value::Table(table.clone());
    let (last, parents) = match path.split_last() {
        Some(x) => x,
        None => {
            // The root table: only an unknown key applies.
            let Value::Table(t) = &mut root else {
                unreachable!()
            };
            t.insert(UNKNOWN_KEY.into(), Value::Float(1.0));
            return Some(t.clone());
        }
    };
    let mut parent = &mut root;
    for seg in parents {
        parent = match (seg, parent) {
            (Seg::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Seg::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    let slot: &mut Value = match (last, &mut *parent) {
        (Seg::Key(k), Value::Table(t)) => {
            if m == Mutation::Removed {
                t.remove(k)?;
                let Value::Table(r) = root else {
                    unreachable!()
                };
                return Some(r);
            }
            t.get_mut(k)?
        }
        (Seg::Index(i), Value::Array(a)) => a.get_mut(*i)?,
        _ => return None,
    };
    let number = match slot {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let new = match m {
        Mutation::WrongType => match slot {
            Value::String(_) => Value::Float(1.5),
            Value::Table(_) => Value::Integer(7),
            _ => Value::String("fuzz".into()),
        },
        Mutation::Nan => Value::Float(f64::NAN),
        Mutation::Inf => Value::Float(f64::INFINITY),
        Mutation::NegInf => Value::Float(f64::NEG_INFINITY),
        Mutation::Huge => Value::Float(1e300),
        Mutation::SignFlip => match slot {
            Value::Integer(i) => Value::Integer(if *i == 0 { -1 } else { -*i }),
            // -0.0 is 0.0 for every check: flip a zero to a small negative value instead.
            _ => Value::Float(if number? == 0.0 { -1e-3 } else { -number? }),
        },
        Mutation::Zero => match slot {
            Value::Integer(_) => Value::Integer(0),
            _ => Value::Float(0.0),
        },
        Mutation::Empty => match slot {
            Value::String(_) => Value::String(String::new()),
            Value::Array(_) => Value::Array(Vec::new()),
            _ => return None,
        },
        Mutation::UnknownKey => match slot {
            Value::Table(t) => {
                t.insert(UNKNOWN_KEY.into(), Value::Float(1.0));
                slot.clone()
            }
            _ => return None,
        },
        Mutation::Removed => return None,
    };
    *slot = new;
    let Value::Table(r) = root else {
        unreachable!()
    };
    Some(r)
}

/// What the simulation of a loaded setup gave.
#[derive(Debug)]
enum SimOutcome {
    /// Finite figures; `false`: the hammer never touched the load cell (the CLI's warning).
    Finite(bool),
    Error(String),
}

fn finite_metrics(m: &StrikeMetrics) -> bool {
    m.peak_force_n.is_finite()
        && m.impulse_ns.is_finite()
        && m.impulse_total_ns.is_finite()
        && m.peak_tau_nm.iter().all(|v| v.is_finite())
        && m.contact_time_s.is_none_or(f64::is_finite)
}

/// The setups a mutated file affects, loaded: each a fingerprint and a simulation to run.
type Job = (u64, SimJob);
/// A simulation of a loaded setup.
type SimJob = Box<dyn FnOnce() -> Result<SimOutcome, String>>;

fn fingerprint(s: &str) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    s.hash(&mut h);
    h.finish()
}

/// Loads what `name` feeds (as the CLI does) from `source`; on success, the simulations to run.
fn load(source: &ConfigSource, name: &str) -> hammer_env::Result<Vec<Job>> {
    let mut jobs: Vec<Job> = Vec::new();
    match name {
        "tune.toml" => {
            TuneConfig::load(source)?;
        }
        "nail.toml" => {
            // Every nail in every wood of the mutated file: ten free-head blows each.
            use hammer_env::config::ConfigFile;
            let cfg = hammer_env::nail::NailConfig::load(source)?;
            for nail in cfg.nails.keys() {
                for wood in cfg.woods.keys() {
                    let p = cfg.params_of(nail, wood)?;
                    let (nail, wood) = (nail.clone(), wood.clone());
                    jobs.push((
                        fingerprint(&format!("{p:?}")),
                        Box::new(move || {
                            let mut state = hammer_env::nail::NailState::new(&p);
                            for _ in 0..10 {
                                let b = hammer_env::nail::free_head_blow(
                                    &p, &mut state, 0.5, 0.65, 2.5e-5,
                                );
                                if !(b.set.is_finite() && b.peak_force.is_finite()) {
                                    return Err(format!("{nail} in {wood}: non-finite blow {b:?}"));
                                }
                            }
                            Ok(SimOutcome::Finite(true))
                        }),
                    ));
                }
            }
        }
        "controllers.toml"
        | "experiments/exp1.toml"
        | "experiments/exp2.toml"
        | "experiments/exp3.toml" => {
            let (exp_name, only): (&str, Option<Vec<String>>) = match name {
                // Each preset of the mutated file, in exp2's setting.
                "controllers.toml" => {
                    let presets = hammer_env::controller::load_presets(source)?;
                    ("exp2", Some(presets.keys().cloned().collect()))
                }
                n => (
                    n.trim_start_matches("experiments/")
                        .trim_end_matches(".toml"),
                    None,
                ),
            };
            let exp = Experiment::load(source, exp_name)?;
            let exp = match &only {
                Some(names) => exp.with_presets(source, names, &[])?,
                None => exp,
            };
            let exp = std::sync::Arc::new(exp);
            for p in exp.presets.clone() {
                let key = format!("{:?}{:?}{:?}", exp.spec, exp.sim, p);
                let exp = exp.clone();
                jobs.push((
                    fingerprint(&key),
                    Box::new(move || {
                        let e = exp.for_preset(&p).map_err(|e| e.to_string())?;
                        match e.run_trial(&p, 0, exp.spec.seed, &Variant::nominal(), false) {
                            Ok(r) => {
                                let ok = finite_metrics(&r.metrics)
                                    && r.peak_tau_reaction_nm.iter().all(|v| v.is_finite())
                                    && r.peak_tau_ext_nm.iter().all(|v| v.is_finite())
                                    && r.impulse_ns.is_finite();
                                if ok {
                                    Ok(SimOutcome::Finite(r.metrics.contact_time_s.is_some()))
                                } else {
                                    Err(format!("{}: non-finite figures {:?}", p.name, r.metrics))
                                }
                            }
                            Err(e) => Ok(SimOutcome::Error(e.to_string())),
                        }
                    }),
                ));
            }
        }
        _ => {
            // The model and strike files: the PD strike of `hammer simulate`.
            let cfg = SimConfig::load(source)?;
            let params = StrikeParams::load(source)?;
            let key = format!("{cfg:?}{params:?}");
            jobs.push((
                fingerprint(&key),
                Box::new(move || {
                    let plan = match StrikePlan::new(&cfg.robot, &cfg.hammer, &params) {
                        Ok(p) => p,
                        Err(e) => return Ok(SimOutcome::Error(e.to_string())),
                    };
                    let mut sim = match Sim::new(cfg) {
                        Ok(s) => s,
                        Err(e) => return Ok(SimOutcome::Error(e.to_string())),
                    };
                    match strike::run_pd_strike(&mut sim, &plan, params.t_end, None) {
                        Ok(m) if finite_metrics(&m) => {
                            Ok(SimOutcome::Finite(m.contact_time_s.is_some()))
                        }
                        Ok(m) => Err(format!("non-finite figures {m:?}")),
                        Err(e) => Ok(SimOutcome::Error(e.to_string())),
                    }
                }),
            ));
        }
    }
    Ok(jobs)
}

/// Whether `msg` names the file, the key (or a table on its path) and an expectation.
fn clear_error(msg: &str, name: &str, path: &[Seg], m: Mutation) -> Result<(), String> {
    let file = name.rsplit('/').next().unwrap();
    if !msg.contains(file) {
        return Err(format!("does not name the file {file}"));
    }
    let mut keys: Vec<String> = path
        .iter()
        .filter_map(|s| match s {
            Seg::Key(k) => Some(k.clone()),
            Seg::Index(_) => None,
        })
        .collect();
    if m == Mutation::UnknownKey {
        keys = vec![UNKNOWN_KEY.into()];
    }
    // A key of an array of tables: `link[2].mass` or a check over `link[2]`.
    if !keys.is_empty() && !keys.iter().any(|k| msg.contains(k.as_str())) {
        return Err(format!("names none of the keys {keys:?}"));
    }
    let explains = [
        "expected",
        "missing field",
        "unknown field",
        "wanted",
        "no preset",
        "violate",
    ]
    .iter()
    .any(|w| msg.contains(w));
    if !explains {
        return Err("says nothing of what was expected".into());
    }
    Ok(())
}

#[derive(Default)]
struct Tally {
    cases: usize,
    refused: usize,
    loaded: usize,
    distinct: usize,
    sims: usize,
    sims_finite: usize,
    no_contact: usize,
    sims_error: usize,
    by_mutation: BTreeMap<String, (usize, usize)>,
    failures: Vec<String>,
}

fn fuzz_model(
    model: &str,
    names: &[&str],
    tally: &mut Tally,
    seen: &mut HashSet<u64>,
    pending: &mut Vec<(String, Job)>,
) {
    let base = ConfigSource::embedded().with_model(model).unwrap();
    let report = std::env::var_os("CONFIG_FUZZ_REPORT").is_some();
    for &name in names {
        let (_, text) = base.read(name).unwrap();
        let table: toml::Table = text.parse().unwrap();
        // The file as the fuzz writes it back (no comments) must load as the original does.
        let round = toml::to_string(&table).unwrap();
        let jobs = load(&base.with_text(name, round), name)
            .unwrap_or_else(|e| panic!("{model} {name}: the unmutated file is refused: {e}"));
        for (fp, _) in jobs {
            seen.insert(fp);
        }
        for (path, m) in cases(&table) {
            let Some(mutated) = mutate(&table, &path, m) else {
                continue;
            };
            let text = toml::to_string(&mutated).unwrap();
            let key = path_string(&path);
            let case = format!("{model} {name}: {key} {m:?}");
            tally.cases += 1;
            let entry = tally.by_mutation.entry(format!("{m:?}")).or_default();
            let source = base.with_text(name, text);
            let loaded = catch_unwind(AssertUnwindSafe(|| load(&source, name)));
            let jobs = match loaded {
                Err(_) => {
                    tally
                        .failures
                        .push(format!("{case}: panicked while loading"));
                    continue;
                }
                Ok(Err(e)) => {
                    tally.refused += 1;
                    entry.0 += 1;
                    let msg = e.to_string();
                    if let Err(why) = clear_error(&msg, name, &path, m) {
                        tally.failures.push(format!("{case}: {msg:?} {why}"));
                    }
                    if report {
                        println!("{case}: refused: {msg}");
                    }
                    continue;
                }
                Ok(Ok(jobs)) => jobs,
            };
            tally.loaded += 1;
            entry.1 += 1;
            if report {
                println!("{case}: loaded");
            }
            for (fp, job) in jobs {
                if seen.insert(fp) {
                    pending.push((case.clone(), (fp, job)));
                }
            }
        }
    }
}

/// Runs the simulations of `pending`: all of them, or `cap` spread evenly over the list (every
/// file and mutation is represented: the list is in file and key order).
fn simulate(pending: Vec<(String, Job)>, cap: usize, tally: &mut Tally) {
    let report = std::env::var_os("CONFIG_FUZZ_REPORT").is_some();
    let n = pending.len();
    tally.distinct = n;
    let mut next = 0.0;
    let stride = if cap >= n { 1.0 } else { n as f64 / cap as f64 };
    for (i, (case, (_, job))) in pending.into_iter().enumerate() {
        if (i as f64) < next {
            continue;
        }
        next += stride;
        tally.sims += 1;
        let start = std::time::Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(job));
        if report {
            println!("{case}: simulated in {:?}: {outcome:?}", start.elapsed());
        }
        match outcome {
            Err(_) => tally
                .failures
                .push(format!("{case}: the simulation panicked")),
            Ok(Err(why)) => tally.failures.push(format!("{case}: {why}")),
            Ok(Ok(SimOutcome::Finite(contact))) => {
                tally.sims_finite += 1;
                if !contact {
                    tally.no_contact += 1;
                }
            }
            Ok(Ok(SimOutcome::Error(msg))) => {
                tally.sims_error += 1;
                if msg.trim().is_empty() || (msg.contains("NaN") && !msg.contains("diverged")) {
                    tally
                        .failures
                        .push(format!("{case}: unclear error {msg:?}"));
                }
            }
        }
    }
}

/// Simulations in CI (a strike or a trial each, ~20-60 ms): spread over every file and mutation.
/// `CONFIG_FUZZ_SIMS=1000000` (scripts/fuzz.sh) runs every distinct loaded setup.
const DEFAULT_SIMS: usize = 120;

#[test]
fn every_key_of_every_config_file_mutated_is_refused_clearly_or_simulates_finitely() {
    let cap: usize = std::env::var("CONFIG_FUZZ_SIMS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_SIMS);
    let fitted: Vec<&str> = hammer_env::config::file_names().collect();
    let stiff = [
        "hammer.toml",
        "gearbox.toml",
        "controllers.toml",
        "loadcell.toml",
        "experiments/exp1.toml",
        "experiments/exp2.toml",
        "experiments/exp3.toml",
    ];
    let mut tally = Tally::default();
    let mut seen = HashSet::new();
    let mut pending = Vec::new();
    fuzz_model("fitted", &fitted, &mut tally, &mut seen, &mut pending);
    fuzz_model("stiff", &stiff, &mut tally, &mut seen, &mut pending);
    simulate(pending, cap, &mut tally);
    println!(
        "config fuzz: {} mutated files, {} refused with a clear error, {} loaded ({} distinct setups); {} simulated: {} finite ({} with the no-contact warning), {} clear errors; {} failures",
        tally.cases,
        tally.refused,
        tally.loaded,
        tally.distinct,
        tally.sims,
        tally.sims_finite,
        tally.no_contact,
        tally.sims_error,
        tally.failures.len()
    );
    for (m, (refused, loaded)) in &tally.by_mutation {
        println!("  {m:<10} refused {refused:5}  loaded {loaded:5}");
    }
    assert!(tally.cases > 2000, "only {} cases", tally.cases);
    assert!(
        tally.failures.is_empty(),
        "{} failures:\n{}",
        tally.failures.len(),
        tally.failures.join("\n")
    );
}

/// The enumeration reaches every key: a sample of keys of each file is among the cases, and a
/// mutation the check must catch is caught (a test of the test).
#[test]
fn the_enumeration_covers_nested_keys_and_the_checks_bite() {
    let (_, text) = hammer_env::config::embedded("fr3.toml").unwrap();
    let table: toml::Table = text.parse().unwrap();
    let keys: HashSet<String> = cases(&table).iter().map(|(p, _)| path_string(p)).collect();
    for k in ["dof", "joint[6].origin_xyz[2]", "global_limits.limit_eps"] {
        assert!(keys.contains(k), "{k} not enumerated");
    }
    // A message naming neither the file nor the key fails the check.
    let path = vec![Seg::Key("head".into()), Seg::Key("mass".into())];
    assert!(clear_error("invalid value", "hammer.toml", &path, Mutation::Nan).is_err());
    assert!(
        clear_error(
            "<memory>/hammer.toml: head.mass: expected a positive value in kg, found NaN",
            "hammer.toml",
            &path,
            Mutation::Nan
        )
        .is_ok()
    );
    // A NaN head mass is written as TOML `nan` and refused naming the key.
    let (_, text) = hammer_env::config::embedded("hammer.toml").unwrap();
    let table: toml::Table = text.parse().unwrap();
    let bad = toml::to_string(&mutate(&table, &path, Mutation::Nan).unwrap()).unwrap();
    assert!(bad.contains("nan"), "{bad}");
    let e = SimConfig::load(&ConfigSource::embedded().with_text("hammer.toml", bad)).unwrap_err();
    clear_error(&e.to_string(), "hammer.toml", &path, Mutation::Nan).unwrap();
}
