//! The arm coasting onto a struck surface: the crown at a posture, the contact's normal row and
//! the arm's effective mass along it, and the joint velocity of least kinetic energy that moves
//! the crown at a given speed along the normal (the analytic impacts of `reduced.rs`,
//! `target.rs`, `nail_arm.rs`).

#![allow(dead_code)]

use hammer_env::hammer::HammerParams;
use hammer_env::model::{self, JointVec, Kinematics, RobotModel};
use nalgebra::Vector3;

/// The posture of the analytic impacts (rad).
pub const Q_COAST: [f64; 7] = [0.0, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785];

/// The arm at a posture against a surface of normal `n`.
pub struct Coast {
    /// The crown center (m, world).
    pub crown: Vector3<f64>,
    /// `M^-1 J_n^T` (rad/(N s)).
    pub minv_jn: JointVec,
    /// The arm's effective mass at the crown along `n`, `1 / (J_n M^-1 J_n^T)` (kg).
    pub m_e: f64,
}

impl Coast {
    /// `loaded` (the arm with the hammer as payload) at `q`, against normal `n`.
    pub fn new(loaded: &RobotModel, hammer: &HammerParams, q: &JointVec, n: &Vector3<f64>) -> Self {
        let kin = Kinematics::new(loaded, q);
        let crown = kin
            .flange
            .transform_point(&hammer.crown_center().into())
            .coords;
        let jn = kin.point_jacobian(&crown).fixed_rows::<3>(0).tr_mul(n);
        let m = model::mass_matrix(loaded, q);
        let minv_jn = m.cholesky().unwrap().solve(&jn);
        let m_e = 1.0 / jn.dot(&minv_jn);
        Self {
            crown,
            minv_jn,
            m_e,
        }
    }

    /// The joint velocity of least kinetic energy that moves the crown at `-v0` along `n` (rad/s).
    pub fn qd(&self, v0: f64) -> JointVec {
        self.minv_jn * (-v0 * self.m_e)
    }
}
