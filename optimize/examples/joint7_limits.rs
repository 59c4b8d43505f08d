//! What limits the joint-7 reduction at a fixed delivered force: a study on `hammer tune`'s
//! problem (Experiment 2, trial variation off).
//!
//! `cargo run --release -p hammer-optimize --example joint7_limits [-- CONFIG_DIR]`
//!
//! 1. P1 at strike speeds 0.55-0.75 m/s: peak `|tau_J,7 - g|` against the peak force (a line).
//! 2. At P1's own force (the speed found by secant steps for each candidate):
//!    - the exponential pulse at margins -8..+4 ms (negative: after `T_h`; contact is ~6 ms after),
//!    - sinusoidal table pulses (60-120 Hz, 8 phases, 5 N m, 30 ticks before contact, limited to
//!      12 N m and 1 N m per tick), the resonant "pre-ringing" of the sensor spring,
//!    - other strike joints and task rows of Eq. (7), presets B and P1.
//!
//! Prints one line per case and the range of joint 7 at matched force.

use hammer_env::config::ConfigSource;
use hammer_env::controller::{PulseTable, TaskRow};
use hammer_env::experiment::{Experiment, Variant};
use hammer_optimize::objective::{Candidate, Params, Problem, Target};
use hammer_optimize::refine::qp::{PulseLimits, project};
use hammer_optimize::settings::TuneConfig;

/// The speed at which `run` delivers `target` (secant steps from `s0`), and that strike.
fn match_force(target: f64, s0: f64, run: impl Fn(f64) -> (f64, f64)) -> (f64, f64, f64) {
    let (mut a, mut fa) = (s0, run(s0).0);
    let mut b = s0 * target / fa.max(1.0);
    let mut out = (b, 0.0, 0.0);
    for _ in 0..6 {
        let (fb, tb) = run(b);
        out = (b, fb, tb);
        if (fb / target - 1.0).abs() < 0.002 || (fb - fa).abs() < 1e-9 {
            break;
        }
        let c = b + (target - fb) * (b - a) / (fb - fa);
        (a, fa, b) = (b, fb, c.clamp(0.3, 1.0));
    }
    out
}

fn main() {
    let source = std::env::args()
        .nth(1)
        .map(ConfigSource::dir)
        .unwrap_or_default();
    let (_, cfg) = source.load::<TuneConfig>("tune.toml").unwrap();
    let mut w = [0.0; 7];
    w[6] = 1.0;
    let probe = Problem::new(&source, cfg.clone(), Target::ForceN(1000.0), w).unwrap();
    let p1 = probe.evaluate_params(&probe.base_params());
    let target = p1.peak_force_N;
    let p = Problem::new(&source, cfg, Target::ForceN(target), w).unwrap();
    let base = p.base_params();
    println!(
        "P1: speed {:.4} m/s, peak force {:.1} N, joint 7 {:.2} N m",
        base.speed_m_s, target, p1.peak_tau_Nm[6]
    );

    println!("\n1. P1 against the strike speed");
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..=8 {
        let s = 0.55 + 0.025 * i as f64;
        let c = p.evaluate_params(&Params {
            speed_m_s: s,
            ..base
        });
        println!(
            "  speed {s:.3}: force {:7.1} N, joint 7 {:6.2} N m, ratio {:.2} N m/kN",
            c.peak_force_N,
            c.peak_tau_Nm[6],
            1e3 * c.peak_tau_Nm[6] / c.peak_force_N
        );
        let (x, y) = (c.peak_force_N, c.peak_tau_Nm[6]);
        (sx, sy, sxx, sxy, n) = (sx + x, sy + y, sxx + x * x, sxy + x * y, n + 1.0);
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    println!(
        "  least squares: joint 7 = {:.2} N m + {:.4} N m/N x force",
        (sy - slope * sx) / n,
        slope
    );

    let mut matched: Vec<(String, f64, f64)> = Vec::new();
    let mut report = |name: String, (s, f, t): (f64, f64, f64)| {
        println!(
            "  {name:<40} speed {s:.4} m/s  force {f:7.1} N  joint 7 {t:6.2} N m ({:+.1} % vs P1)",
            100.0 * (t / p1.peak_tau_Nm[6] - 1.0)
        );
        if (f / target - 1.0).abs() <= 0.01 {
            matched.push((name, f, t));
        }
    };
    let figures = |c: &Candidate| (c.peak_force_N, c.peak_tau_Nm[6]);

    println!("\n2a. exponential pulse (alpha 10 N m, gamma 420 1/s) at P1's force");
    for m in [4.0, 2.0, 0.0, -2.0, -4.0, -6.0, -8.0] {
        let r = match_force(target, base.speed_m_s, |s| {
            figures(&p.evaluate_params(&Params {
                speed_m_s: s,
                t_margin_s: m * 1e-3,
                ..base
            }))
        });
        report(format!("margin {m:+.0} ms"), r);
    }

    println!("\n2b. sinusoidal table pulses (5 N m, 30 ticks before contact) at P1's force");
    let lim = PulseLimits {
        u_max: 12.0,
        rate_max: 1.0,
        zero_ends: true,
    };
    let t_c = p
        .strike(&p.controller(&base, None), false)
        .and_then(|r| r.metrics.contact_time_s)
        .unwrap();
    let (dt, nb) = (p.period(), 30usize);
    let t0 = t_c - nb as f64 * dt;
    for f in [60.0, 90.0, 120.0] {
        for ph in 0..8 {
            let phi = ph as f64 * std::f64::consts::FRAC_PI_4;
            let u: Vec<f64> = (0..nb + 4)
                .map(|i| {
                    let t = t0 + i as f64 * dt;
                    let ramp = (i as f64 / nb as f64).min(1.0);
                    5.0 * ramp * (std::f64::consts::TAU * f * (t - t_c) + phi).sin()
                })
                .collect();
            let table = PulseTable::new(t0, dt, project(&u, &lim).unwrap()).unwrap();
            let r = match_force(target, base.speed_m_s, |s| {
                let q = Params {
                    speed_m_s: s,
                    ..base
                };
                let ctrl = p.controller(&q, Some(&table));
                figures(&p.score(&q, Some(&table), p.strike(&ctrl, false).as_ref()))
            });
            report(format!("sine {f:.0} Hz, phase {ph}/8 turn"), r);
        }
    }

    println!("\n2c. strike joints and task rows of Eq. (7) at P1's force");
    let exp0 = Experiment::load(&source, "exp2").unwrap();
    let presets = hammer_env::controller::load_presets(&source).unwrap();
    let rows_all = vec![
        TaskRow::Vx,
        TaskRow::Vy,
        TaskRow::Vz,
        TaskRow::Wx,
        TaskRow::Wz,
    ];
    for (rows, rname) in [(rows_all, "vx vy vz wx wz"), (vec![TaskRow::Vz], "vz")] {
        for joints in [
            vec![2, 4],
            vec![2, 4, 6],
            vec![2, 6],
            vec![4, 6],
            vec![4],
            vec![2],
        ] {
            for name in ["B", "P1"] {
                let mut spec = exp0.spec.clone();
                spec.variation.q_noise_rad = 0.0;
                spec.variation.qd_noise_rad_s = 0.0;
                spec.variation.target_error_m = 0.0;
                spec.plan.strike_joints = joints.clone();
                spec.plan.task_rows = rows.clone();
                let Ok(e) = Experiment::build(
                    "exp2".into(),
                    exp0.file.clone(),
                    spec,
                    exp0.sim.clone(),
                    &presets,
                ) else {
                    println!("  joints {joints:?}, rows {rname}: infeasible plan");
                    break;
                };
                let r = match_force(target, base.speed_m_s, |s| {
                    let mut c = presets[name].clone();
                    c.speed = Some(s);
                    e.for_preset(&c)
                        .and_then(|e| e.run_trial(&c, 0, 0, &Variant::nominal(), false))
                        .map_or((0.0, f64::NAN), |r| {
                            (r.metrics.peak_force_n, r.metrics.peak_tau_nm[6])
                        })
                });
                report(format!("{name}, joints {joints:?}, rows {rname}"), r);
            }
        }
    }
    let (lo, hi) = matched.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), m| {
        (lo.min(m.2), hi.max(m.2))
    });
    let best = matched
        .iter()
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map(|m| m.0.clone())
        .unwrap_or_default();
    println!(
        "\nwithin 1 % of P1's force: joint 7 from {lo:.2} to {hi:.2} N m ({:+.1} % to {:+.1} % vs P1); lowest: {best}",
        100.0 * (lo / p1.peak_tau_Nm[6] - 1.0),
        100.0 * (hi / p1.peak_tau_Nm[6] - 1.0)
    );
}
