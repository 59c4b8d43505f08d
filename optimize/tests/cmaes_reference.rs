//! Evaluations to f < 1e-8 on the 10-D sphere, ellipsoid and Rosenbrock
//! functions, against pycma 4.6.0 (`tools/pycma_reference.json`, written by
//! `tools/pycma_reference.py`): our median over the seeds, counting only
//! successful runs, must be at most twice pycma's.

use hammer_optimize::cmaes::{Options, Termination, minimize};
use serde_json::Value;

const REFERENCE: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tools/pycma_reference.json"
));

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// pycma's `elli`: sum_i 1e6^(i/(n-1)) x_i^2.
fn elli(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, v)| 1e6f64.powf(i as f64 / (n - 1.0)) * v * v)
        .sum()
}

/// pycma's `rosen`.
fn rosen(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[0] * w[0] - w[1]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn median(mut v: Vec<usize>) -> f64 {
    v.sort_unstable();
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m] as f64
    } else {
        0.5 * (v[m - 1] + v[m]) as f64
    }
}

/// Runs all seeds; returns (evaluations of the successful runs, number of runs).
fn our_evaluations(name: &str, f: fn(&[f64]) -> f64, reference: &Value) -> (Vec<usize>, usize) {
    let dim = reference["dimension"].as_u64().unwrap() as usize;
    let target = reference["ftarget"].as_f64().unwrap();
    let problem = &reference["functions"][name];
    let x0 = vec![problem["x0"].as_f64().unwrap(); dim];
    let sigma0 = problem["sigma0"].as_f64().unwrap();
    let seeds: Vec<u64> = reference["seeds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_u64().unwrap())
        .collect();
    let mut successes = Vec::new();
    for &seed in &seeds {
        // Strictly below the target, as pycma's `ftarget` check.
        let options = Options {
            seed,
            target_f: Some(target * (1.0 - 1e-12)),
            ..Options::default()
        };
        let out = minimize(f, &x0, sigma0, &options).unwrap();
        if out.termination == Termination::TargetF {
            assert!(out.f < target);
            successes.push(out.evaluations);
        }
    }
    (successes, seeds.len())
}

fn compare(name: &str, f: fn(&[f64]) -> f64, min_success_rate: f64) {
    let reference: Value = serde_json::from_str(REFERENCE).unwrap();
    let pycma = reference["functions"][name]["median_evaluations"]
        .as_f64()
        .unwrap();
    let (ours, runs) = our_evaluations(name, f, &reference);
    let rate = ours.len() as f64 / runs as f64;
    assert!(
        rate >= min_success_rate,
        "{name}: {} of {runs} runs reached the target",
        ours.len()
    );
    let med = median(ours.clone());
    println!(
        "{name}: ours median {med} ({}/{runs} successful), pycma median {pycma}",
        ours.len()
    );
    assert!(
        med <= 2.0 * pycma,
        "{name}: median {med} > 2 x pycma's {pycma}; runs {ours:?}"
    );
}

#[test]
fn sphere_within_twice_pycma() {
    compare("sphere", sphere, 1.0);
}

#[test]
fn ellipsoid_within_twice_pycma() {
    compare("elli", elli, 1.0);
}

#[test]
fn rosenbrock_within_twice_pycma() {
    // From x0 = 0 some runs end in the local minimum near (-1, 1, ..., 1).
    compare("rosen", rosen, 0.6);
}

#[test]
fn reference_functions_match_pycma_values() {
    // Values of cma.ff at x = (0.1, 0.2, ..., 1.0), computed with pycma 4.6.0.
    let x: Vec<f64> = (1..=10).map(|i| i as f64 / 10.0).collect();
    assert!((sphere(&x) - 3.85).abs() < 1e-12);
    assert!((rosen(&[0.0; 10]) - 9.0).abs() < 1e-12);
    assert_eq!(
        elli(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
        1e6
    );
}
