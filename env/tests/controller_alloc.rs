//! The controller's per-tick command allocates nothing in any mode (counted by a wrapping global
//! allocator on the test's own thread).

use hammer_env::config::ConfigSource;
use hammer_env::controller::{Controller, ControllerState, Mode};
use hammer_env::experiment::Experiment;
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn command_does_not_allocate() {
    let e = Experiment::load(&ConfigSource::embedded(), "exp2").unwrap();
    let p1 = e.presets.iter().find(|p| p.name == "P1").unwrap().clone();
    let c = Controller::new(
        p1,
        e.plan.clone(),
        &e.sim.gains,
        &e.sim.robot,
        &e.sim.hammer,
    );
    let mut st = ControllerState::default();
    let q = e.plan.q_ini;
    let qd = e.plan.qd_t;
    let (acc, allocations) = counting_alloc::count(|| {
        let mut acc = 0.0;
        for k in 0..1150 {
            let t = k as f64 * 1e-3;
            // The contact signal appears at 0.86 s: M3 from then on.
            let ext = if t > 0.86 { 5.0 } else { 0.0 };
            acc += c.command(&mut st, t, &q, &qd, ext)[6];
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(st.mode, Mode::M3);
    assert_eq!(allocations, 0, "allocations in Controller::command");
}
