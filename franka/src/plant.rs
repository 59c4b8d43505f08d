//! The robot behind the protocol: the simulator's [`Sim`] (the same world, gearboxes, torque
//! sensors, gripped hammer and load cell as the experiments) stepped once per 1 ms tick, and the
//! state fields the robot derives from it. Nothing here knows about sockets or clocks.

use hammer_env::config::ConfigSource;
use hammer_env::model::{self, DOF, Inertial, JointVec, Kinematics, RobotModel};
use hammer_env::sim::{Sim, SimConfig, TickOutput};

use crate::codec::RobotState;
use crate::error::Result;

/// The FR3's "ready" pose (rad), libfranka's `generate_joint_position_motion` start and franky's
/// usual home: where the served robot starts.
pub const READY: [f64; DOF] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// The simulated arm and what one tick measured.
pub struct Plant {
    sim: Sim,
    /// The end effector the state reports (`m_ee`, `F_x_Cee`, `I_ee`): the gripped hammer in the
    /// flange frame.
    ee: Inertial,
    /// The URDF served by GetRobotModel.
    urdf: String,
    last: TickOutput,
    prev_tau_j: JointVec,
    period: f64,
    /// Torque-sensor stiffness per joint (N m/rad; 0 for a rigid joint).
    sensor_k: JointVec,
}

impl Plant {
    /// The plant of the configs in `source`, at rest in `q0`. The torque interface of the
    /// simulator is set as the robot's, not libfranka's: no rate limiter and no low-pass (the
    /// client's libfranka applies those before sending), torque limits clipped, gravity added.
    pub fn new(source: &ConfigSource, q0: &[f64; DOF]) -> Result<Self> {
        let mut cfg = SimConfig::load(source)?;
        cfg.sim.torque_interface.rate_limiter = false;
        cfg.sim.torque_interface.lowpass_cutoff_hz = 0.0;
        cfg.sim.torque_interface.torque_limits = true;
        cfg.sim.torque_interface.gravity_compensation = true;
        let ee = cfg.hammer.inertial();
        let base = model::base_inertial(source)?;
        let urdf = crate::urdf::urdf(&cfg.robot, &base);
        let period = cfg.sim.control.period;
        let sensor_k = cfg.transmissions().sensor_springs().0;
        let mut sim = Sim::new(cfg)?;
        let q = JointVec::from(*q0);
        sim.reset(&q, &JointVec::zeros())?;
        let g = model::gravity(sim.loaded_model(), &q);
        Ok(Self {
            sim,
            ee,
            urdf,
            last: TickOutput {
                tau_j: g,
                gravity: g,
                ..Default::default()
            },
            prev_tau_j: g,
            period,
            sensor_k,
        })
    }

    /// Puts the arm at rest in `q` (after the simulator refused a step: the robot's
    /// `instability_detection`). The gear springs are preloaded with gravity, as at the start.
    pub fn reset(&mut self, q: &JointVec) -> Result<()> {
        self.sim.reset(q, &JointVec::zeros())?;
        let g = model::gravity(self.sim.loaded_model(), q);
        self.last = TickOutput {
            tau_j: g,
            gravity: g,
            ..Default::default()
        };
        self.prev_tau_j = g;
        Ok(())
    }

    /// The served URDF.
    pub fn urdf(&self) -> &str {
        &self.urdf
    }

    /// The bare arm.
    pub fn robot(&self) -> &RobotModel {
        &self.sim.config().robot
    }

    /// The arm with its hammer (what gravity compensation uses).
    pub fn loaded(&self) -> &RobotModel {
        self.sim.loaded_model()
    }

    /// Joint positions (rad).
    pub fn q(&self) -> JointVec {
        self.sim.q()
    }

    /// Joint velocities (rad/s).
    pub fn dq(&self) -> JointVec {
        self.sim.qd()
    }

    /// Motor-side positions `theta`, output-referred (rad): where the robot's joint impedance
    /// closes its loop (collocated with the motor torque).
    pub fn theta(&self) -> JointVec {
        JointVec::from_fn(|i, _| self.sim.gear_states()[i].theta)
    }

    /// Motor-side velocities `dtheta`, output-referred (rad/s).
    pub fn dtheta(&self) -> JointVec {
        JointVec::from_fn(|i, _| self.sim.gear_states()[i].dtheta)
    }

    /// The motor position that holds the link at `q_d` (rad): `q_d` plus the torque sensor's
    /// static deflection under the gravity load now, `g(q) / k_sensor` (zero for a rigid joint).
    pub fn theta_for(&self, q_d: &JointVec) -> JointVec {
        JointVec::from_fn(|i, _| {
            let k = self.sensor_k[i];
            q_d[i]
                + if k > 0.0 {
                    self.last.gravity[i] / k
                } else {
                    0.0
                }
        })
    }

    /// The last tick's output.
    pub fn last(&self) -> &TickOutput {
        &self.last
    }

    /// The load cell's reading now (N): the side channel the robot itself cannot report.
    pub fn loadcell_force(&self) -> f64 {
        self.sim.loadcell_force()
    }

    /// Physics work so far.
    pub fn counts(&self) -> hammer_env::sim::StepCounts {
        self.sim.counts()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Control period (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// One 1 ms tick with the torque `tau_d` (N m, without gravity; the robot adds gravity).
    pub fn step(&mut self, tau_d: &JointVec) -> Result<&TickOutput> {
        self.prev_tau_j = self.last.tau_j;
        self.last = self.sim.tick(tau_d)?;
        Ok(&self.last)
    }

    /// Writes the measured fields into `s`: q, dq, theta, dtheta, tau_J, dtau_J,
    /// tau_ext_hat_filtered, O_T_EE (flange pose times `F_T_EE`), the end effector's mass
    /// properties, the elbow, the external wrench at the flange and O_ddP_O = gravity.
    pub fn fill(&self, s: &mut RobotState) {
        let q = self.q();
        let dq = self.dq();
        let gears = self.sim.gear_states();
        for i in 0..DOF {
            s.q[i] = q[i];
            s.dq[i] = dq[i];
            s.theta[i] = gears[i].theta;
            s.dtheta[i] = gears[i].dtheta;
            s.tau_J[i] = self.last.tau_j[i];
            s.dtau_J[i] = (self.last.tau_j[i] - self.prev_tau_j[i]) / self.period;
            s.tau_ext_hat_filtered[i] = self.last.tau_ext[i];
        }
        let k = Kinematics::new(self.robot(), &q);
        let o_t_f = k.flange.to_homogeneous();
        let f_t_ee = nalgebra::Matrix4::from_column_slice(&s.F_T_EE);
        let o_t_ee = o_t_f * f_t_ee;
        s.O_T_EE.copy_from_slice(o_t_ee.as_slice());
        s.O_T_EE_d = s.O_T_EE;
        s.O_T_EE_c = s.O_T_EE;
        s.m_ee = self.ee.mass;
        s.F_x_Cee = self.ee.com.into();
        s.I_ee.copy_from_slice(self.ee.inertia.as_slice());
        s.elbow = [q[2], if q[3] < 0.0 { -1.0 } else { 1.0 }];
        s.elbow_d = s.elbow;
        s.elbow_c = s.elbow;
        let jac = k.point_jacobian(&k.flange.translation.vector);
        let v = jac * dq;
        s.O_dP_EE_d.copy_from_slice(v.as_slice());
        s.O_dP_EE_c = s.O_dP_EE_d;
        // External wrench at the flange: the least-squares solution of J^T F = tau_ext.
        let jjt = jac * jac.transpose();
        if let Some(inv) = jjt.try_inverse() {
            let f = inv * jac * self.last.tau_ext;
            s.O_F_ext_hat_K.copy_from_slice(f.as_slice());
            let r = k.flange.rotation.matrix().transpose();
            let fk = r * f.fixed_rows::<3>(0);
            let mk = r * f.fixed_rows::<3>(3);
            s.K_F_ext_hat_K = [fk.x, fk.y, fk.z, mk.x, mk.y, mk.z];
        }
        let g = self.loaded().gravity;
        s.O_ddP_O = [g.x, g.y, g.z];
    }
}
