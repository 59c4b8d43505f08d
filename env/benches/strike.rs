//! Throughput of the simulator: one physics step of each world (rapier: coarse in free flight, fine
//! in contact; reduced: RK4 flight, impulse step in contact), one control tick, and one whole
//! strike (1.15 s simulated, converged peak force) on each world, and one episode of the tick task
//! on each model.
//!
//! `cargo bench -p hammer-env --bench strike`; `scripts/bench.sh` runs it beside the MuJoCo
//! reference strike (`scripts/mujoco_strike.py`, run by `scripts/bench.sh`) for a ratio in one run.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hammer_env::config::ConfigFile;
use hammer_env::config::ConfigSource;
use hammer_env::model::JointVec;
use hammer_env::reduced::{ContactGeometry, ContactTerms, ReducedWorld};
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::sim_params::Integrator;
use hammer_env::strike::{self, StrikeParams, StrikePlan};
use hammer_env::world::World;

/// The rigid hammer on the stiff sensor (`configs/stiff`, embedded): the world the step benches
/// measure.
fn stiff() -> ConfigSource {
    ConfigSource::embedded().with_model("stiff").unwrap()
}

fn setup() -> (SimConfig, StrikePlan, f64) {
    setup_on(&stiff())
}

fn setup_on(source: &ConfigSource) -> (SimConfig, StrikePlan, f64) {
    let cfg = SimConfig::load(source).unwrap();
    let p = StrikeParams::load(source).unwrap();
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
    (cfg, plan, p.t_end)
}

fn physics_step(c: &mut Criterion) {
    let (cfg, plan, _) = setup();
    let mut w = World::new(&cfg.robot, Some(&cfg.hammer), Some(&cfg.loadcell)).unwrap();
    // Free flight, 10 cm above the plate.
    let mut q = plan.q_impact;
    q[1] -= 0.3;
    w.set_arm_state(&q, &JointVec::zeros());
    let tau = JointVec::from_column_slice(&[0.0, 5.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
    c.bench_function("physics_step_coarse_1ms_free_flight", |b| {
        b.iter(|| w.step(black_box(&tau), 1e-3))
    });
    // Resting on the plate: the contact and the explicit load-cell spring are active.
    let mut w = World::new(&cfg.robot, Some(&cfg.hammer), Some(&cfg.loadcell)).unwrap();
    w.set_arm_state(&plan.q_impact, &JointVec::zeros());
    let press = JointVec::from_column_slice(&[0.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    c.bench_function("physics_step_fine_25us_in_contact", |b| {
        b.iter(|| {
            w.step(black_box(&press), 2.5e-5);
        })
    });
}

fn reduced_step(c: &mut Criterion) {
    let (cfg, plan, _) = setup();
    let loaded = cfg.robot.with_payload(&cfg.hammer.inertial());
    let g = ContactGeometry::new(&cfg.hammer, &cfg.loadcell, &loaded.gravity);
    let mut q = plan.q_impact;
    q[1] -= 0.3;
    let tau = JointVec::from_column_slice(&[0.0, 5.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
    let flow = g.flow(1e-3);
    let mut w = ReducedWorld::new(&g, &q, &JointVec::zeros());
    c.bench_function("reduced_step_rk4_1ms_free_flight", |b| {
        b.iter(|| w.step_flight(&loaded, &g, &flow, black_box(&tau), 1e-3))
    });
    let fine = g.flow(2.5e-5);
    let mut w = ReducedWorld::new(&g, &plan.q_impact, &JointVec::zeros());
    let press = JointVec::from_column_slice(&[0.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    c.bench_function("reduced_step_impulse_25us_in_contact", |b| {
        b.iter(|| w.step_impulse(&loaded, &g, &fine, black_box(&press), 2.5e-5))
    });
    // The same step with the dynamics held (4 of every 5 fine steps by default).
    let mut w = ReducedWorld::new(&g, &plan.q_impact, &JointVec::zeros());
    let terms = ContactTerms::new(&loaded, &g, &w).unwrap();
    c.bench_function("reduced_step_impulse_held_25us_in_contact", |b| {
        b.iter(|| w.step_impulse_held(&terms, &g, &fine, black_box(&press), 2.5e-5))
    });
}

fn control_tick(c: &mut Criterion) {
    let (cfg, plan, _) = setup();
    let mut sim = Sim::new(cfg).unwrap();
    let mut q = plan.q_impact;
    q[1] -= 0.3;
    sim.reset(&q, &JointVec::zeros()).unwrap();
    let (kp, kd) = (sim.config().gains.kp(), sim.config().gains.kd());
    c.bench_function("control_tick_coarse_pd", |b| {
        b.iter(|| {
            let tau = kp.component_mul(&(q - sim.q())) - kd.component_mul(&sim.qd());
            black_box(sim.tick(&tau).unwrap())
        })
    });
}

fn whole_strike(c: &mut Criterion) {
    let mut g = c.benchmark_group("strike");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    // The rapier world on the gripped default: at the default steps (1 ms rapier steps in
    // flight, as `integrator = "rapier"` in sim.toml runs it), and at the reference's 0.1 ms
    // flight step (env/tests/grip_rapier.rs: no analytic free-flight path with a grip).
    for (name, source, integrator, coarse_dt) in [
        (
            "whole_strike_1p15s_reduced_grip_default",
            ConfigSource::embedded(),
            Integrator::Reduced,
            None,
        ),
        (
            "whole_strike_1p15s_rapier_grip_default",
            ConfigSource::embedded(),
            Integrator::Rapier,
            None,
        ),
        (
            "whole_strike_1p15s_rapier_grip_coarse_0p1ms",
            ConfigSource::embedded(),
            Integrator::Rapier,
            Some(1.0e-4),
        ),
        (
            "whole_strike_1p15s_reduced_stiff",
            stiff(),
            Integrator::Reduced,
            None,
        ),
        (
            "whole_strike_1p15s_rapier_stiff",
            stiff(),
            Integrator::Rapier,
            None,
        ),
    ] {
        let (mut cfg, plan, t_end) = setup_on(&source);
        cfg.sim.stepping.integrator = integrator;
        if let Some(dt) = coarse_dt {
            cfg.sim.stepping.coarse_dt = dt;
        }
        let mut sim = Sim::new(cfg).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| black_box(strike::run_pd_strike(&mut sim, &plan, t_end, None).unwrap()))
        });
    }
    g.finish();
}

/// One episode of the tick task (`FR3Hammer`'s core, without Python) with zero actions, from its
/// cached window start, on the fitted default (`-v3`) and on `configs/stiff` (`-v0`).
fn tick_episode(c: &mut Criterion) {
    use hammer_env::task::{TickOptions, TickTask};
    let mut g = c.benchmark_group("tick_env");
    for (name, source) in [
        ("tick_episode_fitted", ConfigSource::embedded()),
        ("tick_episode_stiff_v0", stiff()),
    ] {
        let task = TickTask::with_source(&source, TickOptions::default()).unwrap();
        let mut obs = vec![0f32; task.obs_dim()];
        let mut seed = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                let mut e = task.reset(seed).unwrap();
                while !task.step(&mut e, 0.0, &mut obs).unwrap().terminated {}
                black_box(e.steps())
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    physics_step,
    reduced_step,
    control_tick,
    whole_strike,
    tick_episode
);
criterion_main!(benches);
