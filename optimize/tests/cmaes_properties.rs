//! Behaviour of the CMA-ES: bounds, IPOP restarts, infeasible values, stopping
//! rules, argument errors and the progress callback.

use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::sync::Mutex;

use hammer_optimize::Error;
use hammer_optimize::cmaes::{
    Bounds, CmaEs, Options, Termination, minimize, minimize_with_callback,
};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (2.0 * PI * v).cos())
            .sum::<f64>()
}

#[test]
fn every_evaluated_candidate_is_in_the_box() {
    let bounds = Bounds::new(
        vec![-1.0, 0.0, 0.5, f64::NEG_INFINITY],
        vec![1.0, 0.1, 3.0, 0.0],
    );
    let seen = Mutex::new(Vec::new());
    let f = |x: &[f64]| {
        seen.lock().unwrap().push(x.to_vec());
        x.iter().map(|v| (v - 5.0).powi(2)).sum::<f64>()
    };
    let options = Options {
        seed: 3,
        bounds: Some(bounds.clone()),
        max_fevals: Some(3000),
        ..Options::default()
    };
    // A large sigma0 makes most raw samples infeasible.
    let out = minimize(f, &[0.0, 0.05, 1.0, -1.0], 5.0, &options).unwrap();
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen.len(), out.evaluations);
    assert!(seen.iter().all(|x| bounds.contains(x)));
    assert!(bounds.contains(&out.x) && bounds.contains(&out.mean));
}

#[test]
fn optimum_on_the_bound_is_found() {
    // Sphere centred at 2 (outside the box [-1, 1]^10): the optimum is x = 1, f = 10.
    let n = 10;
    let f = |x: &[f64]| x.iter().map(|v| (v - 2.0).powi(2)).sum::<f64>();
    let options = Options {
        seed: 11,
        bounds: Some(Bounds::uniform(n, -1.0, 1.0)),
        target_f: Some(n as f64 + 1e-10),
        max_fevals: Some(20_000),
        ..Options::default()
    };
    let out = minimize(f, &vec![0.0; n], 0.5, &options).unwrap();
    assert_eq!(out.termination, Termination::TargetF, "{out:?}");
    assert!(
        out.x.iter().all(|&v| (1.0 - v) < 1e-10 && v <= 1.0),
        "{:?}",
        out.x
    );
    // A mixed case: the lower bound is active in the first half only.
    let g = |x: &[f64]| {
        x.iter()
            .enumerate()
            .map(|(i, v)| (v - [-3.0, 0.3][i % 2]).powi(2))
            .sum()
    };
    let options = Options {
        seed: 12,
        bounds: Some(Bounds::uniform(4, -1.0, 1.0)),
        ..Options::default()
    };
    let out = minimize(g, &[0.5; 4], 0.3, &options).unwrap();
    let expected = [-1.0, 0.3, -1.0, 0.3];
    assert!(
        out.x
            .iter()
            .zip(expected)
            .all(|(v, e)| (v - e).abs() < 1e-5),
        "{:?}",
        out.x
    );
}

#[test]
fn ipop_restarts_improve_on_a_single_run() {
    // Rastrigin 5-D: the default population mostly ends in a local minimum;
    // larger populations (IPOP) find the global one (f = 0).
    let n = 5;
    let mut single_solved = 0;
    let mut ipop_solved = 0;
    let mut strictly_better = 0;
    for seed in 1..=6 {
        let base = Options {
            seed,
            target_f: Some(1e-8),
            ..Options::default()
        };
        let single = minimize(rastrigin, &vec![3.0; n], 2.0, &base).unwrap();
        let ipop = minimize(
            rastrigin,
            &vec![3.0; n],
            2.0,
            &Options {
                restarts: 6,
                ..base
            },
        )
        .unwrap();
        // Same seed: the first IPOP run is the single run.
        assert_eq!(ipop.runs[0], single.runs[0]);
        assert!(ipop.f <= single.f);
        for (k, run) in ipop.runs.iter().enumerate() {
            assert_eq!(run.population_size, 8 << k, "population doubles");
        }
        assert_eq!(ipop.restarts + 1, ipop.runs.len());
        assert_eq!(
            ipop.runs.iter().map(|r| r.evaluations).sum::<usize>(),
            ipop.evaluations
        );
        single_solved += usize::from(single.f <= 1e-8);
        ipop_solved += usize::from(ipop.f <= 1e-8);
        strictly_better += usize::from(ipop.f < single.f);
    }
    println!("rastrigin 5-D solved: single {single_solved}/6, ipop {ipop_solved}/6");
    assert!(ipop_solved >= 5 && ipop_solved > single_solved);
    assert!(strictly_better >= 3);
}

#[test]
fn nan_and_inf_are_infeasible_not_fatal() {
    // f is NaN on half of the space and -inf on a slice of it: never the best.
    let f = |x: &[f64]| {
        if x[0] < -0.5 {
            f64::NAN
        } else if x[1] > 5.0 {
            f64::NEG_INFINITY
        } else {
            sphere(x)
        }
    };
    let options = Options {
        seed: 5,
        target_f: Some(1e-10),
        ..Options::default()
    };
    let out = minimize(f, &[2.0, 2.0, 2.0], 1.0, &options).unwrap();
    assert_eq!(out.termination, Termination::TargetF);
    assert!(out.f.is_finite() && out.f <= 1e-10);

    // Nothing finite at all: a clean termination with f = +inf and x = x0.
    let options = Options {
        seed: 5,
        max_iterations: Some(30),
        ..Options::default()
    };
    let out = minimize(|_| f64::NAN, &[1.0, 2.0], 1.0, &options).unwrap();
    assert_eq!(out.termination, Termination::MaxIter);
    assert_eq!((out.f, out.x), (f64::INFINITY, vec![1.0, 2.0]));
}

#[test]
fn stopping_rules_are_reported() {
    let x0 = [1.0; 4];
    let run = |o: Options| minimize(sphere, &x0, 0.5, &o).unwrap();
    let o = Options {
        seed: 1,
        ..Options::default()
    };
    let out = run(Options {
        max_fevals: Some(100),
        ..o.clone()
    });
    assert_eq!(out.termination, Termination::MaxFevals);
    assert!(out.evaluations >= 100 && out.evaluations < 100 + 8);
    let out = run(Options {
        max_iterations: Some(7),
        ..o.clone()
    });
    assert_eq!(
        (out.termination, out.generations),
        (Termination::MaxIter, 7)
    );
    let out = run(Options {
        target_f: Some(1e-3),
        ..o.clone()
    });
    assert_eq!(out.termination, Termination::TargetF);
    // Without a target, the sphere converges until a tolerance fires.
    let out = run(o.clone());
    assert!(
        matches!(out.termination, Termination::TolFun | Termination::TolX),
        "{out:?}"
    );
    assert!(out.f < 1e-10, "{out:?}");
    let out = run(Options {
        tol_x: 1e-3,
        ..o.clone()
    });
    assert_eq!(out.termination, Termination::TolX, "{out:?}");
    let out = run(Options {
        tol_fun_hist: 1e-2,
        tol_fun: 0.0,
        ..o.clone()
    });
    assert_eq!(out.termination, Termination::TolFunHist, "{out:?}");
    let out = run(Options {
        tol_condition: 10.0,
        ..o.clone()
    });
    let elli = |x: &[f64]| {
        x.iter()
            .enumerate()
            .map(|(i, v)| 1e3f64.powi(i as i32) * v * v)
            .sum()
    };
    let out_elli = minimize(
        elli,
        &x0,
        0.5,
        &Options {
            tol_condition: 1e4,
            ..o.clone()
        },
    )
    .unwrap();
    assert_eq!(out_elli.termination, Termination::ConditionCov);
    assert_ne!(
        out.termination,
        Termination::ConditionCov,
        "the sphere keeps C round"
    );
    // A constant function: f values are flat from the start.
    let out = minimize(|_| 1.0, &x0, 0.5, &o).unwrap();
    assert_eq!(out.termination, Termination::TolFun, "{out:?}");
    // A linear function diverges: sigma grows until TolUpSigma.
    let out = minimize(
        |x| x[0],
        &x0,
        0.5,
        &Options {
            tol_up_sigma: 1e6,
            ..o.clone()
        },
    )
    .unwrap();
    assert_eq!(out.termination, Termination::TolUpSigma, "{out:?}");
    // Stagnation: a noisy plateau whose best and median values do not improve.
    let noisy = |x: &[f64]| {
        let h = x.iter().fold(0u64, |h, v| h.rotate_left(7) ^ v.to_bits());
        1.0 + (h % 1000) as f64 * 1e-3
    };
    let out = minimize(
        noisy,
        &x0,
        0.5,
        &Options {
            max_iterations: Some(5000),
            ..o
        },
    )
    .unwrap();
    assert_eq!(out.termination, Termination::Stagnation, "{out:?}");
}

#[test]
fn progress_callback_sees_every_generation_and_can_stop() {
    let mut calls = Vec::new();
    let options = Options {
        seed: 2,
        ..Options::default()
    };
    let out = minimize_with_callback(sphere, &[1.0; 3], 0.5, &options, |p| {
        assert_eq!(p.best_f, sphere(p.best_x));
        assert_eq!(p.optimizer.evaluations(), p.evaluations);
        calls.push((p.generation, p.evaluations, p.best_f));
        if p.generation == 20 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert_eq!(out.termination, Termination::Callback);
    assert_eq!(calls.len(), 20);
    assert!(
        calls
            .iter()
            .enumerate()
            .all(|(i, c)| c.0 == i + 1 && c.1 == 7 * (i + 1))
    );
    assert!(
        calls.windows(2).all(|w| w[1].2 <= w[0].2),
        "best so far never worsens"
    );
    assert_eq!(out.f, calls[19].2);
}

#[test]
fn argument_errors_carry_context() {
    let o = Options::default();
    let e = minimize(sphere, &[], 1.0, &o).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { name: "x0", .. }));
    let e = minimize(sphere, &[1.0], 0.0, &o).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { name: "sigma0", .. }));
    let bounded = Options {
        bounds: Some(Bounds::uniform(2, 0.0, 1.0)),
        ..Options::default()
    };
    let e = minimize(sphere, &[0.5, 2.0], 0.1, &bounded).unwrap_err();
    assert!(
        matches!(
            e,
            Error::OutOfBounds {
                index: 1,
                value,
                lower,
                upper
            } if value == 2.0 && lower == 0.0 && upper == 1.0
        ),
        "{e}"
    );
    let e = minimize(sphere, &[0.5, 0.5, 0.5], 0.1, &bounded).unwrap_err();
    assert_eq!(
        e.to_string(),
        "dimension mismatch in bounds.lower: expected 3, found 2"
    );
    let e = minimize(
        sphere,
        &[0.5],
        0.1,
        &Options {
            population_size: Some(1),
            ..o.clone()
        },
    );
    assert!(matches!(
        e,
        Err(Error::InvalidParameter {
            name: "population_size",
            ..
        })
    ));

    let mut es = CmaEs::new(&[1.0, 1.0], 0.5, &o).unwrap();
    assert!(matches!(
        es.tell(&[1.0]),
        Err(Error::TellWithoutAsk { generation: 0 })
    ));
    let xs = es.ask().unwrap();
    assert_eq!(
        es.ask().unwrap(),
        xs,
        "a second ask returns the same candidates"
    );
    let e = es.tell(&[1.0]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "dimension mismatch in fitness values: expected 6, found 1"
    );
    es.tell(&vec![1.0; xs.len()]).unwrap(); // still pending after the mismatch
    assert_eq!(es.generations(), 1);
}

#[test]
fn a_strict_budget_is_never_exceeded() {
    // Issue 14: `hammer tune --budget 20` ran 27 strikes (the last generation completed).
    // lambda = 4 + floor(3 ln 6) = 9 in 6-D; with restarts the population doubles.
    let x0 = [1.0; 6];
    for (budget, expect) in [(20, 18), (9, 9), (5, 0), (100, 99)] {
        let o = Options {
            seed: 2,
            max_fevals: Some(budget),
            strict_budget: true,
            ..Options::default()
        };
        let out = minimize(sphere, &x0, 0.5, &o).unwrap();
        assert_eq!(out.termination, Termination::MaxFevals, "budget {budget}");
        assert_eq!(out.evaluations, expect, "budget {budget}");
    }
    // Restarts with a larger population stop before a generation that would not fit.
    let o = Options {
        seed: 3,
        restarts: 4,
        max_fevals: Some(1000),
        strict_budget: true,
        max_iterations: Some(5),
        ..Options::default()
    };
    // Runs of 5 generations: 45 + 90 + 180 + 360, then 144 per generation up to 963.
    let out = minimize(rastrigin, &x0, 2.0, &o).unwrap();
    assert!(
        out.evaluations <= 1000 && out.evaluations > 1000 - 144,
        "{}",
        out.evaluations
    );
    // Without `strict_budget`, pycma's rule: the last generation is completed.
    let o = Options {
        seed: 2,
        max_fevals: Some(20),
        ..Options::default()
    };
    assert_eq!(minimize(sphere, &x0, 0.5, &o).unwrap().evaluations, 27);
}
