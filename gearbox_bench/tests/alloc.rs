//! The bench's implicit step allocates nothing (the counting allocator of `env/tests`).

use hammer_env::gearbox::{GearboxSet, Transmission};
use hammer_gearbox_bench::{BenchState, step_implicit};
#[path = "../../env/tests/common/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn the_bench_step_does_not_allocate() {
    let set = GearboxSet::nominal();
    let g = *match set.transmission(6) {
        Transmission::Geared(p) => p,
        Transmission::Rigid => unreachable!(),
    };
    let mut s = BenchState::default();
    let (acc, allocations) = counting_alloc::count(|| {
        let mut acc = 0.0;
        for k in 0..10_000 {
            acc += step_implicit(&g, 0.03, &mut s, (k % 13) as f64 - 6.0, 1.0, 0.0, 1e-5);
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(allocations, 0, "allocations in the step");
}
