//! The gearbox step allocates nothing (counted by a wrapping global allocator, on the test's
//! own thread only: the test harness may allocate on its threads meanwhile).

use hammer_env::gearbox::GearboxSet;
use hammer_env::gearbox::bench1dof::{BenchState, step_implicit};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_all_and_the_bench_step_do_not_allocate() {
    let set = GearboxSet::nominal();
    let q = [0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8];
    let mut states = set.initial_states(&q, &[1.0; 7]);
    let g = *match set.transmission(6) {
        hammer_env::gearbox::Transmission::Geared(p) => p,
        hammer_env::gearbox::Transmission::Rigid => unreachable!(),
    };
    let mut s = BenchState::default();
    COUNTING.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut acc = 0.0;
    for k in 0..10_000 {
        let tau_m = [(k % 13) as f64 - 6.0; 7];
        acc += set.step_all(&mut states, &tau_m, &q, &[0.1; 7], 1e-4)[6];
        acc += step_implicit(&g, 0.03, &mut s, tau_m[0], 1.0, 0.0, 1e-5);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(false));
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "allocations in the step");
}
