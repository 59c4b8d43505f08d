//! Reproducibility: same seed -> bit-identical outcome, independent of the
//! number of rayon threads, and a resumed snapshot continues bit-identically.

use std::f64::consts::PI;
use std::ops::ControlFlow;

use hammer_optimize::cmaes::{Bounds, CmaEs, Options, Outcome, Snapshot, Termination, minimize};

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (2.0 * PI * v).cos())
            .sum::<f64>()
}

fn rosen(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[0] * w[0] - w[1]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

/// Options exercising bounds and IPOP restarts.
fn options(seed: u64) -> Options {
    Options {
        seed,
        bounds: Some(Bounds::uniform(5, -5.12, 5.12)),
        restarts: 3,
        max_fevals: Some(20_000),
        ..Options::default()
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_bit_identical(a: &Outcome, b: &Outcome) {
    assert_eq!(bits(&a.x), bits(&b.x));
    assert_eq!(a.f.to_bits(), b.f.to_bits());
    assert_eq!(bits(&a.mean), bits(&b.mean));
    assert_eq!(a.sigma.to_bits(), b.sigma.to_bits());
    assert_eq!(
        (a.evaluations, a.generations, a.restarts, a.termination),
        (b.evaluations, b.generations, b.restarts, b.termination)
    );
    assert_eq!(a.runs, b.runs);
}

fn in_pool<T: Send>(threads: usize, job: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(job)
}

#[test]
fn same_seed_gives_bit_identical_outcomes() {
    let x0 = [3.0; 5];
    let a = minimize(rastrigin, &x0, 2.0, &options(42)).unwrap();
    let b = minimize(rastrigin, &x0, 2.0, &options(42)).unwrap();
    assert_bit_identical(&a, &b);
    assert_eq!(a.restarts, 3, "the run went through all restarts");
    let c = minimize(rastrigin, &x0, 2.0, &options(43)).unwrap();
    assert_ne!(bits(&a.x), bits(&c.x), "another seed, another run");
}

#[test]
fn thread_count_does_not_change_the_outcome() {
    let x0 = [3.0; 5];
    let one = in_pool(1, || minimize(rastrigin, &x0, 2.0, &options(7)).unwrap());
    let two = in_pool(2, || minimize(rastrigin, &x0, 2.0, &options(7)).unwrap());
    assert_bit_identical(&one, &two);
    let one = in_pool(1, || {
        minimize(rosen, &[0.0; 10], 0.5, &Options::default()).unwrap()
    });
    let two = in_pool(2, || {
        minimize(rosen, &[0.0; 10], 0.5, &Options::default()).unwrap()
    });
    assert_bit_identical(&one, &two);
}

/// Runs `generations` generations with ask/tell; if `pending`, also asks once more.
fn advance(es: &mut CmaEs, f: fn(&[f64]) -> f64, generations: usize, pending: bool) {
    for _ in 0..generations {
        let xs = es.ask().unwrap();
        let fs: Vec<f64> = xs.iter().map(|x| f(x)).collect();
        es.tell(&fs).unwrap();
    }
    if pending {
        es.ask().unwrap();
    }
}

fn json_roundtrip(s: &Snapshot) -> Snapshot {
    let text = serde_json::to_string_pretty(s).unwrap();
    let back: Snapshot = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, s);
    back
}

#[test]
fn resumed_snapshot_continues_bit_identically() {
    let x0 = [3.0; 5];
    let reference = minimize(rastrigin, &x0, 2.0, &options(9)).unwrap();
    assert!(reference.restarts >= 2);
    // Interrupt after the first restart (mid-run), and once between ask and tell.
    let first_run = reference.runs[0].generations;
    for (stop_at, pending) in [(5, false), (first_run + 17, false), (first_run + 30, true)] {
        let mut es = CmaEs::new(&x0, 2.0, &options(9)).unwrap();
        advance(&mut es, rastrigin, stop_at, pending);
        let snapshot = json_roundtrip(&es.snapshot());
        assert_eq!(snapshot.generations(), stop_at);
        drop(es);
        let mut resumed = CmaEs::from_snapshot(snapshot, None).unwrap();
        let out = resumed
            .run(rastrigin, |_| ControlFlow::Continue(()))
            .unwrap();
        assert_bit_identical(&out, &reference);
    }
}

#[test]
fn resume_after_a_stop_with_a_larger_budget() {
    // The CLI pattern: a budget-limited run, resumed with more evaluations,
    // equals a run with the larger budget.
    let opts = Options {
        seed: 4,
        max_fevals: Some(2000),
        ..Options::default()
    };
    let more = Options {
        max_fevals: Some(4000),
        ..opts.clone()
    };
    let full = minimize(rosen, &[0.0; 10], 0.5, &more).unwrap();
    let mut es = CmaEs::new(&[0.0; 10], 0.5, &opts).unwrap();
    let part = es.run(rosen, |_| ControlFlow::Continue(())).unwrap();
    assert_eq!(part.termination, Termination::MaxFevals);
    let snapshot = json_roundtrip(&es.snapshot());
    let mut same = CmaEs::from_snapshot(snapshot.clone(), None).unwrap();
    assert_eq!(
        same.termination(),
        Some(Termination::MaxFevals),
        "same budget: still done"
    );
    assert_eq!(
        same.run(rosen, |_| ControlFlow::Continue(())).unwrap(),
        part
    );
    let mut resumed = CmaEs::from_snapshot(snapshot, Some(&more)).unwrap();
    assert_eq!(resumed.termination(), None);
    let out = resumed.run(rosen, |_| ControlFlow::Continue(())).unwrap();
    assert_bit_identical(&out, &full);
}

#[test]
fn resume_after_a_callback_stop_and_from_a_callback_snapshot() {
    let x0 = [3.0; 5];
    let reference = minimize(rastrigin, &x0, 2.0, &options(21)).unwrap();
    let mut written = None;
    let mut es = CmaEs::new(&x0, 2.0, &options(21)).unwrap();
    let stopped = es
        .run(rastrigin, |p| {
            // What the CLI does: best so far and a resume file every generation.
            written = Some(serde_json::to_string(&p.optimizer.snapshot()).unwrap());
            if p.generation == 60 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(
        (stopped.termination, stopped.generations),
        (Termination::Callback, 60)
    );
    let from_callback: Snapshot = serde_json::from_str(&written.unwrap()).unwrap();
    let after_stop = json_roundtrip(&es.snapshot());
    for snapshot in [from_callback, after_stop] {
        assert_eq!(snapshot.generations(), 60);
        let mut resumed = CmaEs::from_snapshot(snapshot, None).unwrap();
        let out = resumed
            .run(rastrigin, |_| ControlFlow::Continue(()))
            .unwrap();
        assert_bit_identical(&out, &reference);
    }
}

#[test]
fn resume_with_more_restarts_restarts() {
    let x0 = [3.0; 5];
    let o = Options {
        restarts: 0,
        ..options(5)
    };
    let mut es = CmaEs::new(&x0, 2.0, &o).unwrap();
    let single = es.run(rastrigin, |_| ControlFlow::Continue(())).unwrap();
    assert!(single.termination.is_local());
    let more = Options { restarts: 2, ..o };
    let mut resumed = CmaEs::from_snapshot(es.snapshot(), Some(&more)).unwrap();
    assert_eq!((resumed.restarts(), resumed.population_size()), (1, 16));
    let out = resumed
        .run(rastrigin, |_| ControlFlow::Continue(()))
        .unwrap();
    let direct = minimize(rastrigin, &x0, 2.0, &more).unwrap();
    assert_bit_identical(&out, &direct);
}
