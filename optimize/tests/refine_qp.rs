//! The pulse refinement's QPs on toy linear responses with known constrained optima, and the
//! refinement on the real strike: the table it returns holds the torque and rate limits.

use hammer_optimize::refine::qp::{
    Group, LinearModel, PulseLimits, Row, StepSettings, clip_to_limits, project, step,
};

const LIM: PulseLimits = PulseLimits {
    u_max: 12.0,
    rate_max: 1.0,
    zero_ends: true,
};

fn settings(target: f64, band: f64, rho: f64) -> StepSettings {
    StepSettings {
        target,
        band,
        trust_radius: rho,
        slack_weight: 1e3,
        proximal: 1e-9,
    }
}

/// One group, one row `10 + sum d`: minimizing its magnitude pushes every value down as far as
/// the limits allow.
fn sum_model(figure_gradient: Vec<f64>) -> LinearModel {
    LinearModel {
        groups: vec![Group {
            weight: 1.0,
            rows: vec![Row {
                value: 10.0,
                gradient: vec![1.0; 4],
            }],
        }],
        figure: Row {
            value: 0.0,
            gradient: figure_gradient,
        },
    }
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < tol, "{a:?} vs {b:?}");
    }
}

#[test]
fn the_rate_limit_from_and_back_to_zero_gives_the_tent() {
    // Free figure (zero gradient, target 0): the optimum is the largest tent under the rate
    // limit of 1 N m per tick from and back to zero: [-1, -2, -2, -1], sum -6.
    let d = step(
        &[0.0; 4],
        &sum_model(vec![0.0; 4]),
        &LIM,
        &settings(0.0, 0.1, 10.0),
    )
    .unwrap();
    assert_close(&d, &[-1.0, -2.0, -2.0, -1.0], 1e-6);
}

#[test]
fn the_trust_region_and_the_figure_band_bind() {
    // Trust region 1.5 cuts the tent to [-1, -1.5, -1.5, -1]; the figure d_0 must lie in
    // -0.5 +- 0.1, so d_0 = -0.6 (the objective wants it as negative as allowed).
    let m = sum_model(vec![1.0, 0.0, 0.0, 0.0]);
    let d = step(&[0.0; 4], &m, &LIM, &settings(-0.5, 0.1, 1.5)).unwrap();
    assert_close(&d, &[-0.6, -1.5, -1.5, -1.0], 1e-6);
}

#[test]
fn an_unreachable_band_is_approached_through_the_slack() {
    // d_0 = -5 is beyond the limits (|d_0| <= 1): the slack lets the QP stay feasible and it
    // goes as far as it can.
    let m = sum_model(vec![1.0, 0.0, 0.0, 0.0]);
    let d = step(&[0.0; 4], &m, &LIM, &settings(-5.0, 0.0, 10.0)).unwrap();
    assert!((d[0] + 1.0).abs() < 1e-6, "{d:?}");
}

#[test]
fn a_minimax_over_two_rows_balances_them() {
    // Rows 4 + d_0 and -2 + d_0 (n = 1, no rate limit): min max(|4 + d|, |-2 + d|) is at d = -1
    // where both are 3.
    let lim = PulseLimits {
        u_max: 12.0,
        rate_max: 100.0,
        zero_ends: false,
    };
    let m = LinearModel {
        groups: vec![Group {
            weight: 2.0,
            rows: vec![
                Row {
                    value: 4.0,
                    gradient: vec![1.0],
                },
                Row {
                    value: -2.0,
                    gradient: vec![1.0],
                },
            ],
        }],
        figure: Row {
            value: 0.0,
            gradient: vec![0.0],
        },
    };
    let d = step(&[0.0], &m, &lim, &settings(0.0, 1.0, 10.0)).unwrap();
    assert_close(&d, &[-1.0], 1e-6);
}

#[test]
fn the_torque_limit_holds_from_a_start_near_it() {
    let u = [0.5, 1.5, 2.5, 1.5, 0.5];
    let m = LinearModel {
        groups: vec![Group {
            weight: 1.0,
            rows: vec![Row {
                value: -100.0,
                gradient: vec![1.0; 5],
            }],
        }],
        figure: Row {
            value: 0.0,
            gradient: vec![0.0; 5],
        },
    };
    let lim = PulseLimits { u_max: 2.0, ..LIM };
    let d = step(&u, &m, &lim, &settings(0.0, 1.0, 10.0)).unwrap();
    let v: Vec<f64> = u.iter().zip(&d).map(|(a, b)| a + b).collect();
    assert_close(&v, &[1.0, 2.0, 2.0, 2.0, 1.0], 1e-6);
}

#[test]
fn projection_onto_the_limits() {
    assert_close(
        &project(&[5.0, 5.0, 5.0], &LIM).unwrap(),
        &[1.0, 2.0, 1.0],
        1e-6,
    );
    let v = project(&[0.0, 20.0, 20.0, 20.0, 20.0, 20.0, 0.0], &LIM).unwrap();
    let mut w = v.clone();
    clip_to_limits(&mut w, &LIM);
    assert_eq!(v, w, "the projection holds the limits exactly");
    assert!(v.iter().all(|x| x.abs() <= 12.0));
}
