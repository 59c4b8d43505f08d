//! The load cell as a [`Target`] steps the arm bit for bit as the reduced world's own plate
//! contact does: the target abstraction changes no figure.

use std::sync::Arc;

use hammer_env::model::{self, JointVec};
use hammer_env::reduced::{ContactGeometry, ContactTerms, ReducedWorld};
use hammer_env::sim::SimConfig;
use hammer_env::target::{LoadCellTarget, Target, impulse_step};

#[path = "common/coast.rs"]
mod coast;
use coast::{Coast, Q_COAST};

/// The arm coasting onto the default plate at 0.65 m/s, with gravity and a constant torque, over
/// 400 fine steps (the hit, the ringing, the release): every joint, the plate's state and every
/// impulse identical to the bit.
#[test]
fn load_cell_target_matches_the_reduced_world_bit_for_bit() {
    let mut cfg = SimConfig::embedded();
    let loaded = Arc::new(cfg.robot.with_payload(&cfg.hammer.inertial()));
    let q = JointVec::from_column_slice(&Q_COAST);
    let n = cfg.loadcell.normal();
    let coast = Coast::new(&loaded, &cfg.hammer, &q, &n);
    let r = cfg.hammer.head.face_crown_radius;
    cfg.loadcell.pose.surface_center = (coast.crown - n * (r + 2.0e-4)).into();
    let g = ContactGeometry::new(&cfg.hammer, &cfg.loadcell, &loaded.gravity);
    let qd = coast.qd(0.65);
    let tau = model::gravity(&loaded, &q) + JointVec::repeat(0.3);
    let dt = 2.5e-5;
    let flow = g.flow(dt);
    let mut a = ReducedWorld::new(&g, &q, &qd);
    let mut b = a;
    let mut target = LoadCellTarget::new(g, &[dt]);
    let mut hits = 0;
    for i in 0..400 {
        let ta = ContactTerms::new(&loaded, &g, &a).unwrap();
        let tb = ContactTerms::new(&loaded, &g, &b).unwrap();
        let ia = a.step_impulse_held(&ta, &g, &flow, &tau, dt);
        let ib = impulse_step(&mut b, &tb, &mut target, &tau, dt);
        hits += usize::from(ia > 0.0);
        assert_eq!(ia.to_bits(), ib.to_bits(), "step {i}: impulse {ia} vs {ib}");
        assert_eq!(a.x.to_bits(), target.x.to_bits(), "step {i}: plate x");
        assert_eq!(a.v.to_bits(), target.v.to_bits(), "step {i}: plate v");
        for j in 0..7 {
            assert_eq!(a.q[j].to_bits(), b.q[j].to_bits(), "step {i}: q{j}");
            assert_eq!(a.qd[j].to_bits(), b.qd[j].to_bits(), "step {i}: qd{j}");
        }
        assert_eq!(a.loadcell_force(&g).to_bits(), target.force().to_bits());
    }
    assert!(hits > 10, "the plate was struck ({hits} contact steps)");
    // The flight step, too.
    let mut c = a;
    c.step_flight(&loaded, &g, &flow, &tau, dt).unwrap();
    target.flight(dt);
    assert_eq!(c.x.to_bits(), target.x.to_bits());
    assert_eq!(c.v.to_bits(), target.v.to_bits());
}
