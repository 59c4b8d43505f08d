//! Throughput of the simulator: one physics step (coarse, free flight; fine, in contact), one
//! control tick, and one whole strike (1.15 s simulated, converged peak force).
//!
//! `cargo bench -p hammer-env --bench strike`; `scripts/bench.sh` runs it beside the MuJoCo
//! reference strike (`shared/tools/mujoco_ref/strike_bench.py --quick`) for a ratio in one run.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hammer_env::config::ConfigFile;
use hammer_env::config::ConfigSource;
use hammer_env::model::JointVec;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::strike::{self, StrikeParams, StrikePlan};
use hammer_env::world::World;

fn setup() -> (SimConfig, StrikePlan, f64) {
    let cfg = SimConfig::embedded();
    let p = StrikeParams::load(&ConfigSource::embedded()).unwrap();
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
    c.bench_function("physics_step_fine_50us_in_contact", |b| {
        b.iter(|| {
            w.step(black_box(&press), 5e-5);
        })
    });
}

fn control_tick(c: &mut Criterion) {
    let (cfg, plan, _) = setup();
    let mut sim = Sim::new(cfg).unwrap();
    let mut q = plan.q_impact;
    q[1] -= 0.3;
    sim.reset(&q, &JointVec::zeros()).unwrap();
    let (kp, kd) = strike::table1_gains();
    c.bench_function("control_tick_coarse_pd", |b| {
        b.iter(|| {
            let tau = kp.component_mul(&(q - sim.q())) - kd.component_mul(&sim.qd());
            black_box(sim.tick(&tau).unwrap())
        })
    });
}

fn whole_strike(c: &mut Criterion) {
    let (cfg, plan, t_end) = setup();
    let mut sim = Sim::new(cfg).unwrap();
    let mut g = c.benchmark_group("strike");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.bench_function("whole_strike_1p15s", |b| {
        b.iter(|| black_box(strike::run_pd_strike(&mut sim, &plan, t_end, None).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, physics_step, control_tick, whole_strike);
criterion_main!(benches);
