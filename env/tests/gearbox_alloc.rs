//! The gearbox step allocates nothing (counted by a wrapping global allocator, on the test's
//! own thread only: the test harness may allocate on its threads meanwhile). The 1-DOF bench's
//! step: `gearbox_bench/tests/alloc.rs`.

use hammer_env::gearbox::GearboxSet;
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn step_all_does_not_allocate() {
    let set = GearboxSet::nominal();
    let q = [0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8];
    let mut states = set.initial_states(&q, &[1.0; 7]);
    let (acc, allocations) = counting_alloc::count(|| {
        let mut acc = 0.0;
        for k in 0..10_000 {
            let tau_m = [(k % 13) as f64 - 6.0; 7];
            acc += set.step_all(&mut states, &tau_m, &q, &[0.1; 7], 1e-4)[6];
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(allocations, 0, "allocations in the step");
}
