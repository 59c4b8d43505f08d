//! The compliant mount (a gripped handle) starts at its static deflection: left alone under the
//! robot's gravity compensation, nothing rings and the external-torque estimate stays below the
//! M3 trigger. (Before, the mount started undeflected and the handle's weight set it ringing.)

use hammer_env::hammer::MountKind;
use hammer_env::model::JointVec;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::sim_params::{Integrator, TransmissionModel};

#[test]
fn a_compliant_mount_starts_at_rest_at_its_static_deflection() {
    let mut cfg = SimConfig::embedded();
    cfg.hammer.mount.kind = MountKind::Compliant;
    cfg.sim.joints.transmission = TransmissionModel::Rigid;
    cfg.sim.stepping.integrator = Integrator::Rapier;
    let q = JointVec::from_column_slice(&[0.0, 0.5914, 0.0, -1.8954, 0.0, 4.1868, 0.0]);
    let mut sim = Sim::new(cfg).unwrap();
    assert_eq!(
        sim.integrator(),
        Integrator::Rapier,
        "a compliant mount runs on rapier"
    );
    sim.reset(&q, &JointVec::zeros()).unwrap();
    let (theta0, _) = sim.mount_state();
    assert!(
        theta0.abs() > 1e-4,
        "the handle's weight deflects the mount: {theta0} rad"
    );
    let (mut drift, mut ext7) = (0.0f64, 0.0f64);
    for _ in 0..300 {
        let out = sim.tick(&JointVec::zeros()).unwrap();
        drift = drift.max((sim.mount_state().0 - theta0).abs());
        ext7 = ext7.max(out.tau_ext[6].abs());
    }
    eprintln!(
        "static deflection {theta0:.5} rad; drift {drift:.2e} rad; |tau_ext_7| <= {ext7:.4} N m"
    );
    assert!(
        drift < 0.02 * theta0.abs(),
        "the mount rings: drift {drift} of {theta0} rad"
    );
    assert!(ext7 < 0.1, "the M3 trigger would fire at rest: {ext7} N m");
}
