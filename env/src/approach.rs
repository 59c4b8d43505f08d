//! Whether a planned strike reaches the plate as asked: the face must approach the plate
//! (along its inward normal) at a speed that is a strike, and stay clear of it until the strike
//! phase. Checked where the paper's controller plans ([`crate::experiment::Experiment::build`],
//! so experiment files, presets with their own `speed`, and the environments' strike-speed and
//! held-force options all get it) and where the PD strike of `hammer simulate` starts
//! ([`crate::strike::run_pd_strike`]).
//!
//! Without it a strike planned at 1e-6 m/s started with the head on the plate (the initial
//! posture is the impact posture less the travel of the constant-velocity phase) and reported
//! the static load, kilonewtons at t = 0, as an impact; an upward face velocity swung the head
//! through the plate in the backswing.

use nalgebra::Vector3;

use crate::controller::face_pose;
use crate::error::{Error, Result};
use crate::hammer::HammerParams;
use crate::loadcell::LoadCellParams;
use crate::model::{JointVec, RobotModel};

/// The slowest approach of the face toward the plate a plan may ask (m/s, the face velocity's
/// component along the plate's inward normal). The paper strikes at 0.65 m/s; 0.05 m/s still
/// backs the face off by 7.5 mm over the default's 0.15 s constant-velocity phase.
pub const MIN_APPROACH_SPEED_M_S: f64 = 0.05;

/// Samples of the planned trajectory checked for clearance before the strike phase.
const SAMPLES: usize = 200;

/// Checks the planned strike: `v_face` (m/s, world) approaches the plate of `loadcell` at
/// least at [`MIN_APPROACH_SPEED_M_S`], and the face center of `desired(t)` (the planned joint
/// angles, rad) lies above the plate's plane at every time of `[0, t_strike]` (s; the start of
/// the strike phase). Errors are [`Error::Infeasible`] saying what the plan would do.
pub fn check_approach(
    robot: &RobotModel,
    hammer: &HammerParams,
    loadcell: &LoadCellParams,
    v_face: &Vector3<f64>,
    t_strike: f64,
    desired: impl Fn(f64) -> JointVec,
) -> Result<()> {
    let normal = loadcell.normal();
    let approach = -v_face.dot(&normal);
    // (NaN fails both: a NaN velocity is refused too.)
    if approach.is_nan() || approach < MIN_APPROACH_SPEED_M_S {
        return Err(Error::Infeasible(format!(
            "the face velocity [{}, {}, {}] m/s approaches the plate at {approach:.3e} m/s along \
             its normal; expected at least {MIN_APPROACH_SPEED_M_S} m/s toward the plate (a strike \
             about that slow, or moving away, starts on the plate or swings through it)",
            v_face[0], v_face[1], v_face[2]
        )));
    }
    let plane = loadcell.surface_pose().translation.vector;
    for k in 0..=SAMPLES {
        let t = t_strike * k as f64 / SAMPLES as f64;
        let (p, _) = face_pose(robot, hammer, &desired(t));
        let gap = (p - plane).dot(&normal);
        if gap.is_nan() || gap <= 0.0 {
            return Err(Error::Infeasible(format!(
                "the planned face reaches the plate at t = {t:.3} s (gap {gap:.3e} m), before the \
                 strike phase begins at {t_strike} s; expected the face clear of the plate until \
                 then (a faster strike, a longer constant-velocity phase or a positive standoff)"
            )));
        }
    }
    Ok(())
}
