//! The per-tick task's own layer allocates nothing per step: a step of `TickTask` (and of the
//! batch) allocates exactly what the simulator's tick below it allocates (counted by a wrapping
//! global allocator on the test's own thread).

use hammer_env::task::{TickOptions, TickTask};
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn tick_task_step_adds_no_allocation_to_the_simulator_tick() {
    let t = TickTask::new(TickOptions::default()).unwrap();
    let mut obs = vec![0.0f32; t.obs_dim()];
    // The episode through the task's step.
    let mut e = t.reset(0).unwrap();
    let (steps, in_task) = counting_alloc::count(|| {
        let mut n = 0;
        while !e.is_done() {
            t.step(&mut e, (n as f64 * 0.3).sin(), &mut obs).unwrap();
            n += 1;
        }
        n
    });
    // The same ticks through the trial stepper alone (controller + simulator).
    let e2 = t.reset(0).unwrap();
    let mut trial = e2.trial().clone();
    let (_, in_sim) = counting_alloc::count(|| {
        for n in 0..steps {
            trial
                .step(t.action_to_torque((n as f64 * 0.3).sin()))
                .unwrap();
        }
    });
    assert!(steps > 40);
    assert_eq!(
        in_task, in_sim,
        "allocations: task {in_task}, simulator alone {in_sim}"
    );
}
