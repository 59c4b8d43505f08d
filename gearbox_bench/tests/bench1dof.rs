//! The paper's mechanism on the 1-DOF bench (gearbox_bench/src/lib.rs), and the 1-DOF
//! study's command-path checks (docs/research/gear_mechanism_1dof.md).

use hammer_gearbox_bench::{Bench1Dof, FrictionSetting, Impact, PulseMode};

fn load_cell() -> Bench1Dof {
    Bench1Dof {
        impact: Impact::LoadCell {
            stiffness: 3.0e6,
            lever: 0.25,
            approach_speed: 0.65,
            wrist_mass: 4.0,
        },
        ..Bench1Dof::default()
    }
}

fn attenuation(b: &Bench1Dof, set: FrictionSetting, mode: PulseMode, alpha: f64) -> f64 {
    let g = set.apply(&b.gear);
    let base = b.run(&g, mode, 0.0, 0.0).peak_tau_j;
    100.0 * (1.0 - b.run(&g, mode, alpha, 2e-3).peak_tau_j / base)
}

#[test]
fn rate_limiter_passes_the_pulse_exactly_as_libfranka_would() {
    // No PD: the sent command is the pulse through the limiter alone. Pulse peak at tick
    // T_h - 2 ms: the limiter climbs 1 N m per tick from 2.84 (T_h - 5 ms) and meets the falling
    // pulse at T_h - 1 ms (10 e^{-0.42} = 6.57), then falls 1 N m per tick: 5.57 at contact.
    let b = Bench1Dof {
        kp: 0.0,
        kd: 0.0,
        ..Bench1Dof::default()
    };
    let g = b.gear;
    let on = b.run(&g, PulseMode::LimiterOn, 10.0, 2e-3);
    let peak = 10.0 * (-0.42f64).exp();
    assert!((on.peak_cmd - peak).abs() < 1e-12, "{}", on.peak_cmd);
    assert!((on.cmd_at_contact - (peak - 1.0)).abs() < 1e-12);
    let (_, trace) = b.run_traced(&g, PulseMode::LimiterOn, 10.0, 2e-3, 1);
    let per_tick = (b.control_dt / b.dt).round() as usize;
    let hit = (b.t_hit / b.dt).round() as usize;
    for k in 0..=6 {
        let cmd = trace[hit + k * per_tick].tau_cmd;
        let expect = if k < 6 {
            peak - 1.0 - k as f64 // the limiter's after-impact tail
        } else {
            10.0 * (-420.0 * 0.008f64).exp() // caught up with the pulse
        };
        assert!(
            (cmd - expect).abs() < 1e-9,
            "tick {k} after contact: {cmd} vs {expect}"
        );
    }
    let off = b.run(&g, PulseMode::LimiterOff, 10.0, 2e-3);
    assert!((off.peak_cmd - 10.0).abs() < 1e-12);
    assert!((off.cmd_at_contact - 10.0 * (-0.84f64).exp()).abs() < 1e-12);
}

#[test]
fn study_command_figures_with_the_pd_in_the_loop() {
    // docs/research/gear_mechanism_1dof.md: limiter on, 2 ms margin: 5.9 N m peak, 4.9 N m at
    // contact, positive for about 5 ms; limiter off: 9.5 N m peak, 3.2 N m at contact.
    let b = load_cell();
    let g = b.gear;
    let on = b.run(&g, PulseMode::LimiterOn, 10.0, 2e-3);
    assert!((on.peak_cmd - 5.9).abs() < 0.1, "{}", on.peak_cmd);
    assert!(
        (on.cmd_at_contact - 4.9).abs() < 0.1,
        "{}",
        on.cmd_at_contact
    );
    assert!(on.tail > 4e-3 && on.tail < 7e-3, "{}", on.tail);
    let off = b.run(&g, PulseMode::LimiterOff, 10.0, 2e-3);
    assert!((off.peak_cmd - 9.5).abs() < 0.1, "{}", off.peak_cmd);
    assert!(
        (off.cmd_at_contact - 3.2).abs() < 0.1,
        "{}",
        off.cmd_at_contact
    );
}

#[test]
fn lifting_pulse_attenuates_and_an_opposite_pulse_amplifies() {
    for b in [Bench1Dof::default(), load_cell()] {
        let up = attenuation(&b, FrictionSetting::Nominal, PulseMode::LimiterOn, 10.0);
        assert!(up > 0.3, "{:?}: {up} %", b.impact);
        let down = attenuation(&b, FrictionSetting::Nominal, PulseMode::LimiterOn, -10.0);
        assert!(down < up - 0.3, "{:?}: {down} % vs {up} %", b.impact);
    }
    let down = attenuation(
        &load_cell(),
        FrictionSetting::Nominal,
        PulseMode::LimiterOn,
        -10.0,
    );
    assert!(down < -0.3, "a pulse toward the hit must amplify: {down} %");
}

#[test]
fn decomposition_friction_and_tail() {
    let b = load_cell();
    let nominal = attenuation(&b, FrictionSetting::Nominal, PulseMode::LimiterOn, 10.0);
    let frictionless = attenuation(
        &b,
        FrictionSetting::Frictionless,
        PulseMode::LimiterOn,
        10.0,
    );
    let self_locking = attenuation(&b, FrictionSetting::SelfLocking, PulseMode::LimiterOn, 10.0);
    let tail_cut = attenuation(&b, FrictionSetting::Nominal, PulseMode::TailCut, 10.0);
    // The study: about 7 % nominal and frictionless (friction is not what carries it), near 0
    // self-locking; cutting the tail leaves about half to two thirds.
    assert!(
        nominal > 4.0 && frictionless > 4.0,
        "{nominal} {frictionless}"
    );
    assert!((nominal - frictionless).abs() < 0.5 * frictionless);
    assert!(self_locking < 0.5 * nominal, "{self_locking}");
    assert!(
        tail_cut > 0.0 && tail_cut < nominal,
        "{tail_cut} vs {nominal}"
    );
    // A locked gear: the motor cannot move, the pulse cannot change anything.
    for bench in [Bench1Dof::default(), b] {
        let g = FrictionSetting::Locked.apply(&bench.gear);
        let base = bench.run(&g, PulseMode::LimiterOn, 0.0, 0.0);
        let with = bench.run(&g, PulseMode::LimiterOn, 10.0, 2e-3);
        assert_eq!(base.peak_tau_j, with.peak_tau_j);
    }
}

#[test]
fn peak_sensor_torque_is_converged_in_dt() {
    for bench in [Bench1Dof::default(), load_cell()] {
        let fine = Bench1Dof {
            dt: 0.5 * bench.dt,
            ..bench
        };
        let g = bench.gear;
        let a = bench.run(&g, PulseMode::LimiterOn, 10.0, 2e-3).peak_tau_j;
        let b = fine.run(&g, PulseMode::LimiterOn, 10.0, 2e-3).peak_tau_j;
        assert!((a / b - 1.0).abs() < 0.01, "{:?}: {a} vs {b}", bench.impact);
    }
}
