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

/// The same with the agent acting on joints 2, 4 and 7 (`FR3HammerClosedLoop-v0`'s action):
/// the post-contact extras add no allocation either.
#[test]
fn closed_loop_step_adds_no_allocation_to_the_simulator_tick() {
    use hammer_env::task::ActionJoints;
    let t = TickTask::new(TickOptions {
        action_joints: ActionJoints::new(vec![2, 4, 7]).unwrap(),
        ..Default::default()
    })
    .unwrap();
    let mut obs = vec![0.0f32; t.obs_dim()];
    let action = |n: usize| {
        let x = n as f64 * 0.3;
        [x.cos(), x.sin(), (2.0 * x).sin()]
    };
    let mut e = t.reset(0).unwrap();
    let (steps, in_task) = counting_alloc::count(|| {
        let mut n = 0;
        while !e.is_done() {
            t.step_actions(&mut e, &action(n), &mut obs).unwrap();
            n += 1;
        }
        n
    });
    // The same ticks through the trial stepper alone, with the same torques.
    let e2 = t.reset(0).unwrap();
    let mut trial = e2.trial().clone();
    let (_, in_sim) = counting_alloc::count(|| {
        for n in 0..steps {
            let a = action(n);
            let mut always = [0.0; 7];
            let mut after = [0.0; 7];
            after[1] = t.joint_action_to_torque(2, a[0]);
            after[3] = t.joint_action_to_torque(4, a[1]);
            always[6] = t.joint_action_to_torque(7, a[2]);
            trial.step_with(&always, &after).unwrap();
        }
    });
    assert!(steps > 40);
    assert_eq!(
        in_task, in_sim,
        "allocations: task {in_task}, simulator alone {in_sim}"
    );
}
