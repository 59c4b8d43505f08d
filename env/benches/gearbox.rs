//! Cost of one physics substep of the seven joints' gearboxes (`GearboxSet::step_all`),
//! nominal configuration, with some joints sliding and some stuck.

use criterion::{Criterion, criterion_group, criterion_main};
use hammer_env::gearbox::GearboxSet;
use std::hint::black_box;

fn bench_step_all(c: &mut Criterion) {
    let set = GearboxSet::nominal();
    let q = [0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8];
    let tau_static = [0.0, -15.0, 0.5, 12.0, 0.3, 1.5, 0.05];
    let mut states = set.initial_states(&q, &tau_static);
    let tau_m = [0.1, -14.0, 0.5, 13.0, 0.3, 2.5, 4.0];
    let qd = [0.0, 0.3, 0.0, -0.5, 0.0, 0.1, 0.0];
    c.bench_function("gearbox_step_all_7_joints", |b| {
        b.iter(|| {
            black_box(set.step_all(
                black_box(&mut states),
                black_box(&tau_m),
                black_box(&q),
                black_box(&qd),
                black_box(1e-4),
            ))
        })
    });
}

criterion_group!(benches, bench_step_all);
criterion_main!(benches);
