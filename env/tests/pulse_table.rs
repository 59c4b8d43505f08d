//! The free-form joint-7 pulse (`pulse = { kind = "table", ... }` in a preset): it parses, is
//! refused with file and key when malformed, round-trips through `preset_file`, acts only in its
//! window, adds to Eq. (14)'s pulse, and the command the robot receives keeps the rate and
//! torque limits even when the table itself does not. A preset's own strike speed replans the experiment.

use std::path::Path;

use hammer_env::config::ConfigSource;
use hammer_env::controller::{Controller, ControllerParams, PulseTable, parse_presets};
use hammer_env::experiment::{Experiment, Variant};

fn exp2() -> Experiment {
    let mut e = Experiment::load(&ConfigSource::embedded(), "exp2").unwrap();
    e.spec.variation.q_noise_rad = 0.0;
    e.spec.variation.qd_noise_rad_s = 0.0;
    e.spec.variation.target_error_m = 0.0;
    e
}

fn b_with(table: PulseTable) -> ControllerParams {
    let mut p = exp2().presets[0].clone(); // B: no exponential pulse
    assert_eq!(p.name, "B");
    p.name = "table".into();
    p.pulse_table = Some(table);
    p
}

#[test]
fn table_presets_parse_round_trip_and_bad_ones_are_refused() {
    let f = Path::new("my/controllers.toml");
    let text = "[T]\nalpha = 0.0\nbeta = 60.0\ngamma = 0.0\nzeta = 100.0\nspeed = 0.6\n\
                pulse = { kind = \"table\", t0 = 0.84, values = [0.5, 1.5, 1.0] }\n";
    let p = parse_presets(f, text).unwrap().remove("T").unwrap();
    let t = p.pulse_table.as_ref().unwrap();
    assert_eq!(
        (t.t0, t.dt, t.values.clone()),
        (0.84, 0.001, vec![0.5, 1.5, 1.0])
    );
    assert_eq!(p.speed, Some(0.6));
    let again = parse_presets(f, &p.preset_file("T", "a comment\nline two")).unwrap();
    assert_eq!(again["T"], p);
    let err = |text: &str| parse_presets(f, text).unwrap_err().to_string();
    let head = "[T]\nbeta = 0.0\ngamma = 0.0\nzeta = 0.0\n";
    let e = err(&format!(
        "{head}alpha = 0.0\npulse = {{ kind = \"table\", t0 = 0.8, values = [] }}\n"
    ));
    assert!(e.contains("T.pulse") && e.contains("values"), "{e}");
    let e = err(&format!(
        "{head}alpha = 0.0\npulse = {{ kind = \"spline\", t0 = 0.8, values = [1.0] }}\n"
    ));
    assert!(e.contains("kind"), "{e}");
    let e = err(&format!(
        "{head}alpha = 0.0\npulse = {{ kind = \"table\", t0 = 0.8, dt = 0.0, values = [1.0] }}\n"
    ));
    assert!(e.contains("T.pulse") && e.contains("dt"), "{e}");
    let e = err(&format!("{head}alpha = 0.0\nspeed = -1.0\n"));
    assert!(e.contains("T.speed"), "{e}");
}

#[test]
fn the_table_acts_in_its_window_and_the_command_keeps_the_limits() {
    let e = exp2();
    // A table far beyond the limits: +-20 N m alternating every tick, 1 ms before contact on.
    let t0 = 0.845;
    let values: Vec<f64> = (0..12)
        .map(|i| if i % 2 == 0 { 20.0 } else { -20.0 })
        .collect();
    let p = b_with(PulseTable::new(t0, 0.001, values).unwrap());
    let c = Controller::new(
        p.clone(),
        e.plan.clone(),
        &e.sim.gains,
        &e.sim.robot,
        &e.sim.hammer,
    );
    assert_eq!(c.pulse(t0), c.lift_sign_7 * 20.0);
    assert_eq!(c.pulse(t0 + 0.001), -c.lift_sign_7 * 20.0);
    assert_eq!(c.pulse(t0 - 0.001), 0.0);
    assert_eq!(c.pulse(t0 + 0.012), 0.0);
    let with = e.run_trial(&p, 0, 0, &Variant::nominal(), true).unwrap();
    let without = e
        .run_trial(&e.presets[0], 0, 0, &Variant::nominal(), true)
        .unwrap();
    let tau_max = e.sim.robot.tau_max()[6];
    let mut prev = 0.0;
    for (a, b) in with.rows.iter().zip(&without.rows) {
        let tau = a.out.tau_cmd[6];
        assert!(tau.abs() <= tau_max + 1e-12, "t = {}: {tau}", a.t);
        assert!(
            (tau - prev).abs() <= 1.0 + 1e-9,
            "t = {}: step {}",
            a.t,
            tau - prev
        );
        prev = tau;
        if a.t < t0 - 1e-9 {
            // Before the window the strikes are identical.
            assert_eq!(a.out.tau_cmd, b.out.tau_cmd, "t = {}", a.t);
        }
    }
    let changed = with
        .rows
        .iter()
        .zip(&without.rows)
        .find(|(a, b)| a.out.tau_cmd[6] != b.out.tau_cmd[6])
        .map(|(a, _)| a.t)
        .unwrap();
    assert!(
        (changed - t0).abs() < 1e-9,
        "the pulse starts at t0: {changed}"
    );
}

#[test]
fn a_preset_speed_replans_the_strike() {
    let e = exp2();
    let mut p = e.presets[0].clone();
    let base = e.run_trial(&p, 0, 0, &Variant::nominal(), false).unwrap();
    p.speed = Some(0.55);
    let slow = e.for_preset(&p).unwrap();
    let v = slow.spec.plan.v_t;
    assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 0.55).abs() < 1e-12);
    let r = slow
        .run_trial(&p, 0, 0, &Variant::nominal(), false)
        .unwrap();
    assert!(
        r.metrics.peak_force_n < 0.95 * base.metrics.peak_force_n,
        "{} vs {}",
        r.metrics.peak_force_n,
        base.metrics.peak_force_n
    );
    p.speed = Some(-1.0);
    assert!(e.for_preset(&p).is_err());
}

#[test]
fn a_table_adds_to_the_exponential_pulse() {
    let e = exp2();
    let p1 = e.presets.iter().find(|p| p.name == "P1").unwrap().clone();
    assert!(p1.alpha > 0.0);
    let t0 = 0.84;
    let mut both = p1.clone();
    both.pulse_table = Some(PulseTable::new(t0, 0.001, vec![0.5, -0.25]).unwrap());
    let c1 = Controller::new(
        p1,
        e.plan.clone(),
        &e.sim.gains,
        &e.sim.robot,
        &e.sim.hammer,
    );
    let c2 = Controller::new(
        both,
        e.plan.clone(),
        &e.sim.gains,
        &e.sim.robot,
        &e.sim.hammer,
    );
    let s = c1.lift_sign_7;
    assert_eq!(c2.pulse(t0 - 0.001), c1.pulse(t0 - 0.001));
    assert_eq!(c2.pulse(t0), c1.pulse(t0) + s * 0.5);
    assert_eq!(c2.pulse(t0 + 0.001), c1.pulse(t0 + 0.001) - s * 0.25);
    assert_eq!(c2.pulse(t0 + 0.002), c1.pulse(t0 + 0.002));
}
