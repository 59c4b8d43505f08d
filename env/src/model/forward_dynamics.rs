//! Forward dynamics `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))` from CRBA and RNEA (Featherstone
//! 2008, sec. 6.1: "the CRBA method"), with a Cholesky solve.

use super::{DOF, JointVec, Kinematics, RobotModel, SpdFactor, mass_matrix_at, rnea_at};

/// What forward dynamics needs at one state, computed once: the kinematics, the Cholesky factor
/// of `M(q)` and the bias `C(q, qd) qd + g(q)` (N m).
pub struct DynamicsTerms {
    /// Forward kinematics at `q`.
    pub kinematics: Kinematics,
    /// `M(q) = L L^T`.
    pub mass: SpdFactor<DOF>,
    /// `C(q, qd) qd + g(q)` (N m).
    pub bias: JointVec,
}

impl DynamicsTerms {
    /// The terms at (`q`, `qd`); `None` if the mass matrix is not positive definite.
    pub fn new(model: &RobotModel, q: &JointVec, qd: &JointVec) -> Option<Self> {
        let kinematics = Kinematics::new(model, q);
        let mass = SpdFactor::new(mass_matrix_at(model, &kinematics))?;
        let bias = rnea_at(model, &kinematics, qd, &JointVec::zeros());
        Some(Self {
            kinematics,
            mass,
            bias,
        })
    }

    /// Joint accelerations (rad/s^2) under joint torques `tau` (N m).
    pub fn accelerations(&self, tau: &JointVec) -> JointVec {
        self.mass.solve(&(tau - self.bias))
    }
}

/// Joint accelerations (rad/s^2) under joint torques `tau` (N m), gravity not compensated.
/// Returns `None` if the mass matrix is not positive definite (never for a valid model).
pub fn forward_dynamics(
    model: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    tau: &JointVec,
) -> Option<JointVec> {
    Some(DynamicsTerms::new(model, q, qd)?.accelerations(tau))
}
