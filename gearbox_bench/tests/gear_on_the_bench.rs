//! The gear model of `hammer_env::gearbox` on the fully implicit 1-DOF bench: sticking inside
//! the friction band, self-locking, energy conservation without friction and no energy gained
//! with it, no chattering at the band edge (moved from `env/tests/gearbox.rs` with the bench).

use hammer_env::gearbox::{GearParams, GearState};
use hammer_gearbox_bench::{BenchState, energy, step_implicit};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const J_H: f64 = 0.5 * 0.25 * 0.25;

fn nominal() -> GearParams {
    GearParams::default()
}

/// Hammer + gear from a static preload `tau_J = load` with motor torque `tau_m` and a constant
/// external torque `-load` on the hammer (pushing back against the motor). Returns the final
/// state and the number of steps that ended stuck.
fn hold_against_load(g: &GearParams, tau_m: f64, load: f64, steps: usize) -> (BenchState, usize) {
    let dt = 1e-4;
    let mut s = BenchState {
        gear: g.initial_state(0.0, load),
        ..BenchState::default()
    };
    let mut stuck = 0;
    for _ in 0..steps {
        step_implicit(g, J_H, &mut s, tau_m, -load, 0.0, dt);
        stuck += s.gear.stuck as usize;
    }
    (s, stuck)
}

#[test]
fn sticks_inside_the_friction_band_and_slides_outside() {
    let g = nominal();
    let tau_m = 10.0;
    let lo = g.efficiency_forward() * tau_m; // below: the motor drives the load forward
    let hi = tau_m / g.efficiency_backward(); // above: the load back-drives the motor
    assert!(lo < tau_m && tau_m < hi);
    for load in [lo * 1.001, 0.5 * (lo + hi), hi * 0.999] {
        let (s, stuck) = hold_against_load(&g, tau_m, load, 2000);
        assert_eq!(stuck, 2000, "load {load}: must stick in every step");
        assert_eq!(s.gear.theta, load / g.stiffness, "theta bit-identical");
        assert!(s.p.abs() < 1e-15, "hammer still (round-off only): {}", s.p);
    }
    let (s, _) = hold_against_load(&g, tau_m, hi * 1.01, 2000);
    assert!(s.gear.dtheta < 0.0 && s.gear.theta < hi * 1.01 / g.stiffness - 1e-3);
    let (s, _) = hold_against_load(&g, tau_m, lo * 0.99, 2000);
    assert!(s.gear.dtheta > 0.0 && s.gear.theta > lo * 0.99 / g.stiffness + 1e-3);
}

#[test]
fn self_locking_gear_holds_and_releases_at_the_predicted_command() {
    // The 1-DOF study's check: alpha_o = 1.2 holds a 5 N m back-load with no command and
    // releases exactly when the assisting command passes (alpha_o - 1)/(1 + alpha_i) f_s.
    let g = nominal().with_alphas(0.124, 1.2);
    assert!((g.alpha_o() - 1.2).abs() < 1e-12 && (g.alpha_i() - 0.124).abs() < 1e-12);
    g.validate().unwrap();
    let load = 5.0;
    let u_star = (g.alpha_o() - 1.0) / (1.0 + g.alpha_i()) * load;
    for u in [0.0, 0.999 * u_star] {
        let (_, stuck) = hold_against_load(&g, -u, load, 3000);
        assert_eq!(stuck, 3000, "u = {u}");
    }
    let (s, _) = hold_against_load(&g, -1.001 * u_star, load, 3000);
    assert!(s.gear.dtheta < 0.0, "released: back-driven");
}

#[test]
fn frictionless_energy_is_conserved_to_first_order_in_dt() {
    let g = GearParams {
        mu: 0.0,
        damping: 0.0,
        ..nominal()
    };
    let loss = |dt: f64| {
        let mut s = BenchState {
            p: 0.0,
            w: 3.0,
            gear: GearState {
                theta: 0.01,
                dtheta: -1.0,
                ..GearState::default()
            },
        };
        let e0 = energy(&g, J_H, &s);
        let mut e_prev = e0;
        let n = (0.05 / dt).round() as usize;
        for _ in 0..n {
            step_implicit(&g, J_H, &mut s, 0.0, 0.0, 0.0, dt);
            let e = energy(&g, J_H, &s);
            assert!(e <= e_prev * (1.0 + 1e-13), "energy gained");
            e_prev = e;
        }
        (e0 - e_prev) / e0
    };
    let (l1, l2, l3) = (loss(4e-6), loss(2e-6), loss(1e-6));
    assert!(l1 < 0.1, "relative loss {l1}");
    assert!(
        (l2 / l1 - 0.5).abs() < 0.05 && (l3 / l2 - 0.5).abs() < 0.05,
        "{l1} {l2} {l3}"
    );
}

#[test]
fn with_friction_energy_is_never_gained_beyond_the_input_work() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..200 {
        let g = nominal().with_alphas(rng.random_range(0.0..0.6), rng.random_range(0.0..1.5));
        let g = GearParams {
            damping: rng.random_range(0.0..5.0),
            ..g
        };
        let dt = 10f64.powf(rng.random_range(-6.0..-3.5));
        let mut s = BenchState {
            p: rng.random_range(-0.01..0.01),
            w: rng.random_range(-3.0..3.0),
            gear: GearState {
                theta: rng.random_range(-0.01..0.01),
                dtheta: rng.random_range(-3.0..3.0),
                ..GearState::default()
            },
        };
        for _ in 0..200 {
            let tau_m = rng.random_range(-12.0..12.0);
            let fe = rng.random_range(-50.0..50.0);
            let e0 = energy(&g, J_H, &s);
            step_implicit(&g, J_H, &mut s, tau_m, fe, 0.0, dt);
            let work = dt * (tau_m * s.gear.dtheta + fe * s.w);
            let e1 = energy(&g, J_H, &s);
            assert!(
                e1 - e0 <= work + 1e-12 * (1.0 + e0),
                "case {case}: gain {} > work {work}",
                e1 - e0
            );
            assert!(
                s.gear.tau_f * s.gear.dtheta >= -1e-9,
                "friction must dissipate"
            );
        }
    }
}

#[test]
fn no_chattering_and_release_at_the_band_edge_under_a_ramping_load() {
    // Motor holds 10 N m against a load preloaded at the band's middle; the load ramps slowly
    // out of the stick band [eta_f 10, 10/eta_b] (up, then in a second run down). The gear
    // must stay stuck (dtheta == 0.0 in every step) until the load crosses the predicted edge,
    // then slide in the load's direction, with few stick/slip transitions (none while inside).
    let g = GearParams {
        damping: 20.0,
        ..nominal()
    };
    let dt = 1e-4;
    let n = 40_000;
    let (lo, hi) = (
        10.0 * g.efficiency_forward(),
        10.0 / g.efficiency_backward(),
    );
    let mid = 0.5 * (lo + hi);
    for (target, edge) in [(hi + 3.0, hi), (lo - 3.0, lo)] {
        let mut s = BenchState {
            gear: g.initial_state(0.0, mid),
            ..BenchState::default()
        };
        let (mut toggles, mut prev, mut release) = (0, true, f64::NAN);
        for i in 0..n {
            let load = mid + (target - mid) * i as f64 / n as f64;
            step_implicit(&g, J_H, &mut s, 10.0, -load, 0.0, dt);
            if s.gear.stuck != prev {
                toggles += 1;
                if release.is_nan() {
                    release = load;
                }
            }
            prev = s.gear.stuck;
        }
        assert!(toggles <= 3, "{toggles} stick/slip transitions");
        let ramp_per_step = (target - mid).abs() / n as f64;
        // The hammer lags the load by its inertia: allow a few steps of ramp beyond the edge.
        assert!(
            (release - edge).abs() <= 50.0 * ramp_per_step,
            "released at {release}, predicted {edge}"
        );
        assert!(
            (s.gear.dtheta < 0.0) == (target > mid),
            "slides with the load"
        );
    }
}
