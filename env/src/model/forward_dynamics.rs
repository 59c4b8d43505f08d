//! Forward dynamics `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))` from CRBA and RNEA (Featherstone
//! 2008, sec. 6.1: "the CRBA method"), with a Cholesky solve.

use super::{JointVec, RobotModel, mass_matrix, rnea};

/// Joint accelerations (rad/s^2) under joint torques `tau` (N m), gravity not compensated.
/// Returns `None` if the mass matrix is not positive definite (never for a valid model).
pub fn forward_dynamics(
    model: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    tau: &JointVec,
) -> Option<JointVec> {
    let bias = rnea(model, q, qd, &JointVec::zeros());
    let chol = mass_matrix(model, q).cholesky()?;
    Some(chol.solve(&(tau - bias)))
}
