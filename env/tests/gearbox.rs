//! Analytic checks of the gear transmission and torque-sensor model (env/src/gearbox):
//! efficiencies, the closed-form step against brute force, signs, config (sticking and energy
//! on the 1-DOF bench: `gearbox_bench/tests/gear_on_the_bench.rs`).

use hammer_env::gearbox::{
    ExtTorqueEstimator, GearParams, GearState, GearboxConfig, GearboxSet, Transmission, solve_mesh,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `configs/stiff/gearbox.toml`: the nominal gear without the fitted mesh friction.
const STIFF_TOML: &str = include_str!("../../configs/stiff/gearbox.toml");

fn nominal() -> GearParams {
    GearParams::default()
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

/// The torque loop's apparent inertia, measured: the motor side on the sensor spring against a
/// held link (frictionless, undamped) rings at `sqrt(k / J)`; its period over 20 cycles gives
/// `J`, which is `inertia_total / (1 + K_T)` for each gain (the open loop's `J` for `K_T = 0`),
/// within 0.5 %. A negative gain is refused with its key.
#[test]
fn torque_loop_gives_the_apparent_inertia() {
    for kt in [0.0, 1.845, 9.0] {
        let g = GearParams {
            mu: 0.0,
            damping: 0.0,
            torque_gain: kt,
            ..nominal()
        };
        let dt = 1e-6;
        let mut s = g.initial_state(0.0, 0.0);
        // A torque step: the motor side rings about tau / k.
        let tau = 1.0;
        let mut crossings = Vec::new();
        let mut prev = -tau / g.stiffness;
        let mut t = 0.0;
        while crossings.len() < 41 && t < 2.0 {
            g.step(&mut s, tau, 0.0, 0.0, dt);
            t += dt;
            let x = s.theta - tau / g.stiffness;
            if (x > 0.0) != (prev > 0.0) {
                crossings.push(t);
            }
            prev = x;
        }
        assert_eq!(crossings.len(), 41, "K_T {kt}: rings");
        let period = (crossings[40] - crossings[0]) / 20.0;
        let omega = 2.0 * std::f64::consts::PI / period;
        let j = g.stiffness / (omega * omega);
        let want = g.inertia_total() / (1.0 + kt);
        assert_eq!(g.apparent_inertia(), want);
        assert!((j - want).abs() < 5e-3 * want, "K_T {kt}: J {j} vs {want}");
    }
    let bad = GearParams {
        torque_gain: -1.0,
        ..nominal()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("torque_gain"), "{e}");
}
