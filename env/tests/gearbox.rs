//! Analytic checks of the gear transmission and torque-sensor model (env/src/gearbox):
//! sticking, efficiencies, energy, the closed-form step against brute force, signs, config.

use hammer_env::gearbox::bench1dof::{BenchState, energy, step_implicit};
use hammer_env::gearbox::{
    ExtTorqueEstimator, GearParams, GearState, GearboxConfig, GearboxSet, Transmission, solve_mesh,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `configs/stiff/gearbox.toml`: the nominal gear without the fitted mesh friction.
const STIFF_TOML: &str = include_str!("../../configs/stiff/gearbox.toml");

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

fn steady_link_ratio(g: &GearParams, tau_m: f64, qd_link: f64) -> (f64, GearState) {
    let dt = 1e-4;
    let mut s = g.initial_state(0.0, 0.0);
    let mut q = 0.0;
    let mut tau_j = 0.0;
    for _ in 0..40_000 {
        tau_j = g.step(&mut s, tau_m, q, qd_link, dt);
        q += dt * qd_link;
    }
    (tau_j / tau_m, s)
}

#[test]
fn steady_efficiencies_match_the_closed_forms() {
    for (ai, ao) in [(0.124, 0.124), (0.05, 0.3), (0.3, 0.05), (0.2, 0.6)] {
        let g = GearParams {
            damping: 40.0,
            ..nominal()
        }
        .with_alphas(ai, ao);
        // Forward: the link moves with the motor's torque, power flows motor -> link.
        let (r, s) = steady_link_ratio(&g, 6.0, 0.5);
        assert!((s.dtheta - 0.5).abs() < 1e-9);
        let eta_f = (1.0 - ai) / (1.0 + ao);
        assert!((r - eta_f).abs() < 1e-8, "forward {r} vs {eta_f}");
        // Backward: the link drives the motor backwards against its (positive) torque.
        let (r, s) = steady_link_ratio(&g, 6.0, -0.5);
        assert!((s.dtheta + 0.5).abs() < 1e-9);
        let eta_b = (1.0 - ao) / (1.0 + ai);
        assert!(
            (1.0 / r - eta_b).abs() < 1e-8,
            "backward {} vs {eta_b}",
            1.0 / r
        );
        assert!((g.efficiency_forward() - eta_f).abs() < 1e-12);
        assert!((g.efficiency_backward() - eta_b).abs() < 1e-12);
        let (ai2, ao2) = GearParams::alphas_for_efficiencies(eta_f, eta_b);
        assert!((ai2 - ai).abs() < 1e-12 && (ao2 - ao).abs() < 1e-12);
    }
}

#[test]
fn motor_torque_sign_loads_the_sensor_positively() {
    // Link held fixed: a positive motor torque must give a positive tau_J that settles inside
    // the stick band [eta_f tau_m, tau_m / eta_b] (frictionless: tau_m).
    for g in [
        GearParams {
            mu: 0.0,
            damping: 30.0,
            ..nominal()
        },
        nominal(),
    ] {
        let mut s = g.initial_state(0.0, 0.0);
        let mut tau_j = 0.0;
        for k in 0..20_000 {
            tau_j = g.step(&mut s, 5.0, 0.0, 0.0, 1e-4);
            if k == 5 {
                assert!(tau_j > 0.0 && s.dtheta > 0.0);
            }
        }
        let (lo, hi) = (5.0 * g.efficiency_forward(), 5.0 / g.efficiency_backward());
        assert!(
            tau_j >= lo - 1e-9 && tau_j <= hi + 1e-9,
            "{tau_j} in [{lo}, {hi}]"
        );
        if g.mu == 0.0 {
            assert!((tau_j - 5.0).abs() < 1e-6);
        }
    }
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

/// Independent brute-force solve of one gear step from the physics (not from A, B, L0, L1):
/// residual of `M_eq (v - v0)/dt = tau_m - tau_J(v) - F_f(v)` with the friction law.
fn brute_force_step(g: &GearParams, s: &GearState, tau_m: f64, q: f64, qd: f64, dt: f64) -> f64 {
    let (mr, m, k, d) = (g.inertia_motor, g.inertia_output, g.stiffness, g.damping);
    let tau_j = |v: f64| k * (s.theta + dt * v - q - dt * qd) + d * (v - qd);
    let acc = |v: f64| (v - s.dtheta) / dt;
    let bound = |v: f64| {
        let tau_in = tau_m - mr * acc(v);
        let tau_out = tau_j(v) + m * acc(v);
        (g.alpha_i() * tau_in + g.alpha_o() * tau_out).abs()
    };
    let needed = |v: f64| tau_m - tau_j(v) - (mr + m) * acc(v); // = F_f required
    if needed(0.0).abs() <= bound(0.0) {
        return 0.0;
    }
    // r(v) = F_f required - bound sgn(v): decreasing in v; find its root on the right side.
    let r = |v: f64| needed(v) - bound(v) * v.signum();
    let side = if r(f64::MIN_POSITIVE) > 0.0 {
        1.0
    } else {
        -1.0
    };
    let (mut lo, mut hi) = (0.0_f64, side * 1e-6);
    while r(hi) * side > 0.0 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if r(mid) * side > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn closed_form_step_agrees_with_brute_force_on_random_cases() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut n_stick = 0;
    for case in 0..20_000 {
        let g = GearParams {
            inertia_motor: rng.random_range(0.05..1.0),
            inertia_output: rng.random_range(0.0..0.05),
            stiffness: 10f64.powf(rng.random_range(3.0..5.0)),
            damping: rng.random_range(0.0..10.0),
            mu: 0.1,
            ..nominal()
        }
        .with_alphas(rng.random_range(0.0..0.9), rng.random_range(0.0..2.0));
        if g.validate().is_err() {
            continue;
        }
        let s0 = GearState {
            theta: rng.random_range(-0.01..0.01),
            dtheta: if rng.random_bool(0.3) {
                0.0
            } else {
                rng.random_range(-2.0..2.0)
            },
            ..GearState::default()
        };
        let (tau_m, q, qd) = (
            rng.random_range(-20.0..20.0),
            rng.random_range(-0.01..0.01),
            rng.random_range(-2.0..2.0),
        );
        let dt = 10f64.powf(rng.random_range(-6.0..-3.0));
        let mut s = s0;
        let tau_j = g.step(&mut s, tau_m, q, qd, dt);
        let v_bf = brute_force_step(&g, &s0, tau_m, q, qd, dt);
        let scale = 1.0 + v_bf.abs();
        assert!(
            (s.dtheta - v_bf).abs() <= 1e-9 * scale,
            "case {case}: closed form {} vs brute force {v_bf}",
            s.dtheta
        );
        if v_bf == 0.0 {
            assert_eq!(s.dtheta, 0.0, "case {case}: stick must be exact");
            n_stick += 1;
        }
        let expect = g.stiffness * (s.theta - q - dt * qd) + g.damping * (s.dtheta - qd);
        assert!((tau_j - expect).abs() <= 1e-9 * (1.0 + expect.abs()));
    }
    assert!(n_stick > 1000, "both branches exercised: {n_stick} sticks");
}

#[test]
fn solve_mesh_always_returns_a_solution_of_the_inclusion() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20_000 {
        let (a, b, l0, l1) = (
            rng.random_range(0.1..10.0),
            rng.random_range(-10.0..10.0),
            rng.random_range(-10.0..10.0),
            rng.random_range(-20.0..20.0), // includes |L1| > A: non-unique cases
        );
        let v = solve_mesh(a, b, l0, l1);
        let bound = (l0 + l1 * v).abs();
        if v == 0.0 {
            assert!(b.abs() <= l0.abs());
        } else {
            let res = a * v - b + bound * v.signum();
            assert!(
                res.abs() <= 1e-9 * (1.0 + b.abs() + bound),
                "residual {res}"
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

#[test]
fn initial_state_is_an_exact_equilibrium_for_every_gear() {
    for g in [
        GearParams {
            mu: 0.0,
            ..nominal()
        },
        nominal(),
        nominal().with_alphas(0.1, 1.2),
    ] {
        let mut s = g.initial_state(0.3, 4.0);
        for _ in 0..1000 {
            assert!((g.step(&mut s, 4.0, 0.3, 0.0, 1e-4) - 4.0).abs() < 1e-12);
            // With friction the round-off imbalance (1e-13 N m) is inside the stick bound.
            assert_eq!(s.stuck, g.mu > 0.0);
        }
        assert!((s.theta - (0.3 + 4.0 / g.stiffness)).abs() < 1e-14);
        assert!(s.dtheta.abs() < 1e-9);
    }
}

#[test]
fn locked_gear_keeps_theta_and_is_only_a_spring() {
    let g = GearParams {
        locked: true,
        ..nominal()
    };
    let mut s = g.initial_state(0.0, 0.0);
    let tau = g.step(&mut s, 12.0, 0.001, 0.5, 1e-4);
    assert_eq!(s.theta, 0.0);
    let expect = g.stiffness * (0.0 - 0.001 - 1e-4 * 0.5) + g.damping * (0.0 - 0.5);
    assert!((tau - expect).abs() < 1e-12);
}

#[test]
fn estimator_is_an_exact_first_order_low_pass() {
    let mut e = ExtTorqueEstimator::new(100.0);
    let tf = 1.0 / (2.0 * std::f64::consts::PI * 100.0);
    let n = 1000;
    for _ in 0..n {
        e.update(3.0, 1.0, tf / n as f64);
    }
    assert!((e.value() - 2.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    // Substep invariance for a held input.
    let (mut a, mut b) = (ExtTorqueEstimator::new(30.0), ExtTorqueEstimator::new(30.0));
    a.update(5.0, 0.0, 2e-3);
    b.update(5.0, 0.0, 1e-3);
    b.update(5.0, 0.0, 1e-3);
    assert!((a.value() - b.value()).abs() < 1e-14);
    // No external torque: stays zero.
    let mut c = ExtTorqueEstimator::default();
    for _ in 0..100 {
        assert_eq!(c.update(7.5, 7.5, 1e-3), 0.0);
    }
    assert!((c.cutoff_hz() - 100.0).abs() < 1e-9);
}

#[test]
fn default_config_parses_with_fr3_rotor_inertias() {
    // configs/stiff's file: the nominal gear (mu 0.124, 78 % both ways); the embedded one has
    // the fitted mu (docs/calibration.md).
    let cfg = GearboxConfig::from_toml_str(STIFF_TOML).unwrap();
    cfg.validate().unwrap();
    let tr = cfg.per_joint().unwrap();
    let expect = [0.6057, 0.6057, 0.4625, 0.4625, 0.2055, 0.2055, 0.2055];
    for (t, e) in tr.iter().zip(expect) {
        match t {
            Transmission::Geared(p) => {
                assert_eq!(p.inertia_motor, e);
                assert!((p.efficiency_forward() - 0.78).abs() < 0.005);
                assert!(p.efficiency_backward() > 0.0, "nominal is back-drivable");
            }
            Transmission::Rigid => panic!("nominal joints are geared"),
        }
    }
    assert_eq!(cfg.defaults, GearParams::default());
}

#[test]
fn config_errors_name_the_key() {
    let base = STIFF_TOML;
    let bad = base.replace(
        "[[joint]]\nindex = 7\n",
        "[[joint]]\nindex = 7\nstiffness = -1.0\n",
    );
    assert_ne!(bad, base);
    let err = GearboxSet::from_toml_str(&bad).unwrap_err();
    assert!(err.to_string().contains("joint7.stiffness"), "{err}");
    assert!(matches!(err, hammer_env::Error::Config { .. }));
    let unknown = base.replace("damping = 9.1", "damping = 9.1\nstifness = 3.0");
    assert_ne!(unknown, base);
    assert!(matches!(
        GearboxSet::from_toml_str(&unknown),
        Err(hammer_env::Error::Config { .. })
    ));
    let missing = base.replace("[[joint]]\nindex = 6\n", "");
    let err = GearboxSet::from_toml_str(&missing).unwrap_err();
    assert!(err.to_string().contains("joint 6 is missing"), "{err}");
    let dup = base.replace("index = 6", "index = 5");
    assert!(
        GearboxSet::from_toml_str(&dup)
            .unwrap_err()
            .to_string()
            .contains("twice")
    );
    let forward_locked = base.replace("mu = 0.124", "mu = 1.5");
    let err = GearboxSet::from_toml_str(&forward_locked).unwrap_err();
    assert!(err.to_string().contains("defaults.mu"), "{err}");
}

#[test]
fn step_all_matches_per_joint_steps_and_rigid_is_exact() {
    let text =
        hammer_env::gearbox::DEFAULT_TOML.replace("index = 3\n", "index = 3\nrigid = true\n");
    let set = GearboxSet::from_toml_str(&text).unwrap();
    assert_eq!(*set.transmission(2), Transmission::Rigid);
    let q = [0.1, -0.2, 0.3, -1.5, 0.0, 1.6, 0.7];
    let tau_static = [0.0, -20.0, 1.0, 10.0, 0.5, 2.0, 0.1];
    let mut states = set.initial_states(&q, &tau_static);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut manual = states;
    for _ in 0..500 {
        let tau_m: [f64; 7] = std::array::from_fn(|_| rng.random_range(-12.0..12.0));
        let qd: [f64; 7] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let tau = set.step_all(&mut states, &tau_m, &q, &qd, 1e-4);
        for i in 0..7 {
            let ti = match set.transmission(i) {
                Transmission::Rigid => tau_m[i],
                Transmission::Geared(p) => p.step(&mut manual[i], tau_m[i], q[i], qd[i], 1e-4),
            };
            assert_eq!(tau[i].to_bits(), ti.to_bits());
        }
        assert_eq!(tau[2], tau_m[2]);
    }
}
