//! An experiment's strike planned on its setup: the load cell placed at the target, the impact
//! posture `q_t` by IK (the face center on the plate, the handle along the plate's direction),
//! the strike velocity `qd_t` of Eq. (7), and the backward-planned [`Plan`].

use nalgebra::{Unit, UnitQuaternion, Vector3};

use super::ExperimentToml;
use crate::controller::{IkOptions, Plan, face_orientation, solve_ik, strike_velocity};
use crate::error::{Error, Result};
use crate::model::JointVec;
use crate::sim::SimConfig;

/// Plans `spec` on `sim`, whose load-cell pose it replaces by the planned target (world frame).
///
/// Errors ([`Error::Infeasible`]) also where the plan cannot reach the target as asked: a face
/// velocity that approaches the plate slower than
/// [`crate::approach::MIN_APPROACH_SPEED_M_S`] (about zero, or
/// upward), or a planned trajectory whose face center reaches the plate's plane before the
/// strike phase M2 begins at `T_b` (contact before the strike).
pub fn plan_strike(spec: &ExperimentToml, sim: &mut SimConfig) -> Result<Plan> {
    // The load cell of the simulation sits at the planned target.
    let t = &spec.target;
    sim.loadcell.pose.surface_center = t.surface_center;
    sim.loadcell.pose.inclination_deg = t.inclination_deg;
    sim.loadcell.pose.inclination_axis = t.inclination_axis;
    let surface = sim.loadcell.surface_pose();
    let normal = sim.loadcell.normal();
    let p_target = surface.translation.vector + normal * t.standoff;
    let rot = UnitQuaternion::from_axis_angle(
        &Unit::new_normalize(Vector3::from(t.inclination_axis)),
        t.inclination_deg.to_radians(),
    );
    let handle = rot * Vector3::from(spec.plan.handle);
    let r_target = face_orientation(&normal, &handle)?;
    let q_default = JointVec::from_column_slice(&spec.plan.q_default);
    let ik = IkOptions {
        joints: spec.plan.ik_joints.clone(),
        ..Default::default()
    };
    let q_t = solve_ik(
        &sim.robot,
        &sim.hammer,
        &q_default,
        &p_target,
        &r_target,
        &ik,
    )?;
    let qd_t = strike_velocity(
        &sim.robot,
        &sim.hammer,
        &q_t,
        &spec.plan.v_t,
        &spec.plan.task_rows,
        &spec.plan.strike_joints,
    )?;
    let plan = Plan::new(spec.timing, q_t, qd_t)?;
    let v = Vector3::new(spec.plan.v_t[0], spec.plan.v_t[1], spec.plan.v_t[2]);
    crate::approach::check_approach(
        &sim.robot,
        &sim.hammer,
        &sim.loadcell,
        &v,
        plan.timing.t_b,
        |t| plan.desired(t).0,
    )?;
    if let Some(m) = sim.robot.position_limit_violation(&plan.q_ini) {
        return Err(Error::Infeasible(format!(
            "the initial posture q_ini leaves the limits: {m}"
        )));
    }
    Ok(plan)
}
