//! The default PD strike's figures and their comparison, shared by the strike and world tests.

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_env::metrics::StrikeMetrics;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::strike::{self, StrikeParams, StrikePlan};

/// The figures of the default strike on `cfg`.
pub fn figures(cfg: SimConfig) -> StrikeMetrics {
    let p = StrikeParams::load(&ConfigSource::embedded()).unwrap();
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
    let mut sim = Sim::new(cfg).unwrap();
    strike::run_pd_strike(&mut sim, &plan, p.t_end, None).unwrap()
}

/// Peak force, first-pulse impulse and every joint's peak torque agree within 1 %.
pub fn assert_same_figures(a: &StrikeMetrics, b: &StrikeMetrics) {
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-9);
    assert!(
        a.peak_force_n > 500.0,
        "a real impact: {} N",
        a.peak_force_n
    );
    assert!(
        rel(a.peak_force_n, b.peak_force_n) < 0.01,
        "peak force {} vs {} N",
        a.peak_force_n,
        b.peak_force_n
    );
    assert!(
        rel(a.impulse_ns, b.impulse_ns) < 0.01,
        "impulse {} vs {} N s",
        a.impulse_ns,
        b.impulse_ns
    );
    for i in 0..7 {
        assert!(
            rel(a.peak_tau_nm[i], b.peak_tau_nm[i]) < 0.01,
            "joint {}: {} vs {} N m",
            i + 1,
            a.peak_tau_nm[i],
            b.peak_tau_nm[i]
        );
    }
}
