use hammer_env::model::JointVec;
use hammer_env::sim::{Sim, SimConfig};
use hammer_env::strike::{self, StrikeParams, StrikePlan};
fn main() {
    let cfg = SimConfig::embedded();
    let p = StrikeParams::load(&Default::default()).unwrap();
    let plan = StrikePlan::new(&cfg.robot, &cfg.hammer, &p).unwrap();
    println!("qd_strike {:?}", plan.qd_strike.as_slice());
    println!(
        "face at q_impact {:?}",
        strike::face_position(&cfg.robot, &cfg.hammer, &plan.q_impact).as_slice()
    );
    let mut sim = Sim::new(cfg).unwrap();
    sim.reset(&plan.q_impact, &JointVec::zeros()).unwrap();
    println!("ndofs {}", sim.world().arm_ndofs());
    println!(
        "crown {:?} probe {:?}",
        sim.world().crown_position().unwrap().as_slice(),
        sim.world().contact_probe()
    );
    let (kp, kd) = strike::table1_gains();
    for k in 0..1150 {
        let t = k as f64 * 1e-3;
        let (qd_, qdd) = plan.eval(t);
        let tau = kp.component_mul(&(qd_ - sim.q())) + kd.component_mul(&(qdd - sim.qd()));
        let o = sim.tick(&tau).unwrap();
        if k % 50 == 0 || (840..860).contains(&k) {
            println!(
                "t {t:.3} probe {:?} F {:.2} fine {}",
                sim.world().contact_probe().unwrap(),
                o.force_peak,
                o.fine
            );
        }
    }
}
