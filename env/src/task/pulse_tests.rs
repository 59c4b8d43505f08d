use super::*;
use crate::experiment::Variant;
use crate::model::DOF;

fn task(options: PulseOptions) -> PulseTask {
    PulseTask::new(options).expect("task")
}

#[test]
fn action_bounds_map_to_the_parameter_bounds() {
    let t = task(PulseOptions::default());
    let lo = t.action_to_values(&[-1.0; 5]).unwrap();
    let hi = t.action_to_values(&[1.0; 5]).unwrap();
    assert_eq!(lo, [0.0, 100.0, 0.0, 0.0, 20.0]);
    assert_eq!(hi, [12.0, 1000.0, 0.008, 80.0, 300.0]);
    let mid = t.action_to_values(&[0.0; 5]).unwrap();
    assert_eq!(mid, [6.0, 550.0, 0.004, 40.0, 160.0]);
    // Out-of-range entries are clipped.
    assert_eq!(t.action_to_values(&[-7.0; 5]).unwrap(), lo);
    assert_eq!(t.action_to_values(&[3.0; 5]).unwrap(), hi);
    let p = t.params(&[1.0, -1.0, 1.0, -1.0, 1.0]).unwrap();
    assert_eq!(
        (p.alpha, p.gamma, p.t_margin, p.beta, p.zeta),
        (12.0, 100.0, 0.008, 0.0, 300.0)
    );
    // The rest of the base preset P1 is kept.
    assert!(p.pulse_after_switch);
    assert_eq!(
        p.trigger_nm, 1.0,
        "P1's trigger in configs/controllers.toml"
    );
}

#[test]
fn bad_actions_are_errors() {
    let t = task(PulseOptions::default());
    let e = t.action_to_values(&[0.0; 3]).unwrap_err();
    assert_eq!(e.to_string(), "action: expected shape (5,), found (3,)");
    let e = t
        .action_to_values(&[0.0, f64::NAN, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "action: expected finite values, found NaN at index 1"
    );
    let ep = t.new_episode(0);
    assert!(t.step(&ep, &[f64::INFINITY; 5]).is_err());
}

#[test]
fn bad_options_are_errors() {
    for o in [
        PulseOptions {
            task: TaskOptions {
                target: 0.0,
                ..Default::default()
            },
            ..Default::default()
        },
        PulseOptions {
            task: TaskOptions {
                reward: RewardWeights {
                    joints: vec![8],
                    ..Default::default()
                },
                ..Default::default()
            },
            ..Default::default()
        },
        PulseOptions {
            task: TaskOptions {
                preset: "nope".into(),
                ..Default::default()
            },
            ..Default::default()
        },
        PulseOptions {
            task: TaskOptions {
                experiment: "nope".into(),
                ..Default::default()
            },
            ..Default::default()
        },
        PulseOptions {
            task: TaskOptions {
                strike_speed_m_s: Some(-1.0),
                ..Default::default()
            },
            ..Default::default()
        },
    ] {
        assert!(PulseTask::new(o).is_err());
    }
}

#[test]
fn episodes_are_seeded() {
    let t = task(PulseOptions {
        task: TaskOptions {
            randomize: true,
            privileged_obs: true,
            ..Default::default()
        },
        ..Default::default()
    });
    assert_eq!(t.new_episode(3), t.new_episode(3));
    assert_ne!(t.new_episode(3), t.new_episode(4));
    let ep = t.new_episode(5);
    assert!(ep.height_offset_m.abs() <= 0.002);
    assert!((0.8..=1.25).contains(&ep.stiffness_scale));
    assert!(ep.inclination_offset_deg.abs() <= 2.0 && ep.inclination_offset_deg != 0.0);
    let (_, obs) = t.reset(5);
    assert_eq!(obs.len(), OBS_DIM + PRIVILEGED_DIM);
    assert_eq!(obs[OBS_DIM], ep.height_offset_m);
    // Without randomization the load cell is as planned.
    let t = task(PulseOptions::default());
    let ep = t.new_episode(5);
    assert_eq!(
        (
            ep.height_offset_m,
            ep.stiffness_scale,
            ep.inclination_offset_deg
        ),
        (0.0, 1.0, 0.0)
    );
    assert_eq!(t.reset(5).1.len(), OBS_DIM);
}

#[test]
fn reward_terms_sum_to_the_reward() {
    let w = RewardWeights {
        w_tau: 2.0,
        w_target: 0.5,
        joints: vec![4, 7],
    };
    let mut peak = [0.0; DOF];
    peak[3] = 8.7;
    peak[6] = 6.0;
    let r = w.terms(
        &peak,
        &[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0],
        900.0,
        1000.0,
        0.0,
    );
    assert!((r.tau - -2.0 * (0.1 + 0.5)).abs() < 1e-12);
    assert!((r.target - -0.05).abs() < 1e-12);
    assert_eq!(r.total(), r.tau + r.target);
    // With a free band of 4 % the 10 % error costs 6 %, and an error inside the band nothing.
    let banded = |achieved: f64| {
        w.terms(
            &peak,
            &[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0],
            achieved,
            1000.0,
            0.04,
        )
    };
    assert!((banded(900.0).target - -0.5 * 0.06).abs() < 1e-12);
    assert_eq!(banded(1030.0).target, 0.0);
    assert_eq!(banded(900.0).tau, r.tau);
}

/// The P1 action reproduces the experiment's P1 trial exactly (same code path, no noise).
#[test]
fn p1_action_is_the_experiment_trial() {
    let t = task(PulseOptions::default());
    let b = ParamBounds::default();
    let p1 = [10.0, 420.0, 0.002, 60.0, 100.0];
    let action: Vec<f64> = (0..ACTION_DIM)
        .map(|i| 2.0 * (p1[i] - b.lo[i]) / (b.hi[i] - b.lo[i]) - 1.0)
        .collect();
    let ep = t.new_episode(11);
    let s = t.step(&ep, &action).unwrap();
    let mut exp = t.experiment().clone();
    exp.spec.variation.q_noise_rad = 0.0;
    exp.spec.variation.qd_noise_rad_s = 0.0;
    exp.spec.variation.target_error_m = 0.0;
    let trial = exp
        .run_trial(&s.params, 0, 11, &Variant::nominal(), false)
        .unwrap();
    assert_eq!(s.metrics.peak_tau_nm, trial.metrics.peak_tau_nm);
    assert_eq!(s.metrics.peak_force_n, trial.metrics.peak_force_n);
    for (a, b) in [
        s.params.alpha,
        s.params.gamma,
        s.params.t_margin,
        s.params.beta,
        s.params.zeta,
    ]
    .iter()
    .zip(p1)
    {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    assert!(s.metrics.peak_force_n > 100.0);
    assert_eq!(s.reward.total(), s.reward.tau + s.reward.target);
    // Deterministic.
    assert_eq!(t.step(&ep, &action).unwrap(), s);
}

#[test]
fn target_force_range_is_drawn_per_episode() {
    let t = task(PulseOptions {
        task: TaskOptions {
            target_range: Some([800.0, 1600.0]),
            ..Default::default()
        },
        ..Default::default()
    });
    let (a, b) = (t.new_episode(1), t.new_episode(2));
    assert_ne!(a.target, b.target);
    for ep in [a, b] {
        assert!((800.0..=1600.0).contains(&ep.target));
        assert_eq!(t.observe(&ep)[2 * OBS_JOINTS.len()], ep.target);
    }
    assert_eq!(t.new_episode(1), a);
    assert!(
        PulseTask::new(PulseOptions {
            task: TaskOptions {
                target_range: Some([0.0, 10.0]),
                ..Default::default()
            },
            ..Default::default()
        })
        .is_err()
    );
}

/// A fixed task starts every strike from its cached trial at the start of M2, and that is
/// bit-identical to striking from rest, for every action (the pulse and the lift-up act only
/// from M2 on) and every seed; a randomized task does not cache.
#[test]
fn the_cached_m2_start_is_bit_identical_to_a_strike_from_rest() {
    let t = task(PulseOptions::default());
    assert!(t.caches_m2_start());
    for (seed, action) in [
        (0, [0.0; ACTION_DIM]),
        (7, [1.0, -1.0, 0.5, -0.3, 1.0]),
        (99, [-1.0, 1.0, -1.0, 1.0, -1.0]),
        (3, [0.4, 0.1, 1.0, 0.9, -0.8]),
    ] {
        let ep = t.new_episode(seed);
        let s = t.step(&ep, &action).unwrap();
        let exp = t.setup().episode_experiment(&ep);
        let from_rest = exp
            .run_trial(&s.params, 0, seed, &Variant::nominal(), false)
            .unwrap();
        assert_eq!(
            s.metrics.peak_tau_nm, from_rest.metrics.peak_tau_nm,
            "{action:?}"
        );
        assert_eq!(s.metrics.peak_force_n, from_rest.metrics.peak_force_n);
        assert_eq!(s.metrics.impulse_ns, from_rest.impulse_ns);
        assert_eq!(s.metrics.t_switch_s, from_rest.t_switch);
    }
    let randomized = task(PulseOptions {
        task: TaskOptions {
            randomize: true,
            ..TaskOptions::default()
        },
        ..PulseOptions::default()
    });
    assert!(!randomized.caches_m2_start());
}

/// A randomized task whose strikes follow the fix of 2026-12-18 (`replan_resets_plate` false)
/// or reproduce the environments registered before it (true).
fn randomized(replan_resets_plate: bool) -> PulseTask {
    task(PulseOptions {
        task: TaskOptions {
            randomize: true,
            randomization: crate::task::Randomization {
                height_offset_m: 0.01,
                ..Default::default()
            },
            replan_resets_plate,
            ..TaskOptions::default()
        },
        ..PulseOptions::default()
    })
}

/// The bug this catches: a strike at its own speed is replanned, and the replanning placed the
/// load cell back at the planned target, so a drawn height or tilt never reached a strike that
/// set its speed (every strike of the adapt and held-speed environments until 2026-12-18).
#[test]
fn a_strike_at_its_own_speed_meets_the_drawn_plate() {
    let t = randomized(false);
    let p1: [f64; ACTION_DIM] = [10.0, 420.0, 0.002, 60.0, 100.0];
    let speed = 0.5;
    let ep = |height_offset_m: f64, inclination_offset_deg: f64| Episode {
        seed: 1,
        height_offset_m,
        stiffness_scale: 1.0,
        inclination_offset_deg,
        target: 1200.0,
    };
    // The replanned experiment keeps the episode's plate, its plan aims at the target.
    let lowered = ep(-0.01, 5.0);
    let exp = t.setup().episode_experiment(&lowered);
    let params = t.preset(&p1, Some(speed)).unwrap();
    let replanned = exp.for_preset(&params).unwrap();
    assert!(matches!(replanned, std::borrow::Cow::Owned(_)));
    assert_eq!(replanned.sim.loadcell.pose, exp.sim.loadcell.pose);
    assert_ne!(replanned.plan.qd_t, exp.plan.qd_t, "replanned at 0.5 m/s");
    assert_eq!(
        replanned.plan.q_t, exp.plan.q_t,
        "the plan does not know the plate"
    );
    // A plate 1 cm low meets the face later, by about 1 cm / the speed (the face slows a
    // little as M2 ends); one 1 cm high, earlier. The planned plate in between.
    let contact = |e: &Episode| {
        t.strike(e, &p1, Some(speed))
            .unwrap()
            .metrics
            .contact_time_s
            .expect("contact")
    };
    let (low, mid, high) = (
        contact(&ep(-0.01, 0.0)),
        contact(&ep(0.0, 0.0)),
        contact(&ep(0.01, 0.0)),
    );
    let flight = 0.01 / speed;
    assert!(
        low - mid > 0.6 * flight && low - mid < 2.0 * flight,
        "{low} {mid}"
    );
    assert!(
        mid - high > 0.6 * flight && mid - high < 1.2 * flight,
        "{mid} {high}"
    );
    // So does the tilt: the plate's pose changes the peak force at the same speed.
    let force = |e: &Episode| t.strike(e, &p1, Some(speed)).unwrap().metrics.peak_force_n;
    assert_ne!(force(&ep(0.0, 10.0)), force(&ep(0.0, 0.0)));

    // The environments registered before the fix: every plate struck as the planned one.
    let old = randomized(true);
    let old_exp = old.setup().episode_experiment(&lowered);
    let old_replanned = old_exp.for_preset(&params).unwrap();
    assert_eq!(
        old_replanned.sim.loadcell.pose,
        old.experiment().sim.loadcell.pose
    );
    let old_contact = |e: &Episode| {
        old.strike(e, &p1, Some(speed))
            .unwrap()
            .metrics
            .contact_time_s
    };
    assert_eq!(old_contact(&ep(-0.01, 0.0)), old_contact(&ep(0.0, 0.0)));
    assert_eq!(old_contact(&ep(0.0, 10.0)), old_contact(&ep(0.0, 0.0)));
    // At the plan's own speed (no replanning) both strike the drawn plate alike.
    let own = |t: &PulseTask| t.strike(&lowered, &p1, None).unwrap().metrics;
    assert_eq!(own(&t), own(&old));
}

/// On an undrawn plate (no randomization) the fix changes nothing: strikes at their own speed
/// are bit for bit those of the environments registered before it.
#[test]
fn without_draws_the_plate_fix_changes_no_strike() {
    let [new, old] = [false, true].map(|flag| {
        task(PulseOptions {
            task: TaskOptions {
                replan_resets_plate: flag,
                ..TaskOptions::default()
            },
            ..PulseOptions::default()
        })
    });
    for (seed, speed) in [(0, 0.45), (3, 0.65), (5, 0.8)] {
        let values = [8.0, 300.0, 0.001, 40.0, 60.0];
        let a = new
            .strike(&new.new_episode(seed), &values, Some(speed))
            .unwrap();
        let b = old
            .strike(&old.new_episode(seed), &values, Some(speed))
            .unwrap();
        assert_eq!(a.metrics, b.metrics, "speed {speed}");
    }
}
