//! The simple PD strike of `hammer simulate`: a joint-space plan through the impact posture,
//! tracked by PD (the gains of `configs/gains.toml`) at 1 kHz through the torque interface; its
//! figures are [`crate::metrics`]'.
//!
//! The plan (as the MuJoCo reference strike, `scripts/mujoco_strike.py`): rest at
//! `q_impact`; a cubic backswing `[0, t1]`, `t1 = t_impact - t_const`, to
//! `(q_impact - t_const qd_s, qd_s)`; constant joint velocity `qd_s` through `q_impact` at
//! `t_impact`; then hold `q_impact`. `qd_s` is the least-squares joint velocity of the moving
//! joints that gives the face velocity (Jacobian of the face center).

use std::path::Path;

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{Check, ConfigFile};
use crate::error::{Error, Result};
use crate::hammer::HammerParams;
use crate::metrics::{MetricsAccumulator, StrikeMetrics};
use crate::model::{DOF, JointVec, Kinematics, RobotModel};
use crate::sim::{Sim, TickOutput};

/// `configs/strike.toml`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StrikeParams {
    /// Impact posture (rad).
    pub q_impact: [f64; DOF],
    /// 1-based joints that move.
    pub joints: Vec<usize>,
    /// Face velocity at the impact (m/s, world).
    pub face_velocity: [f64; 3],
    /// Planned impact time (s).
    pub t_impact: f64,
    /// Duration of the constant-velocity phase (s).
    pub t_const: f64,
    /// End of the episode (s).
    pub t_end: f64,
    /// After the impact: `"hold"` the impact posture (pressing on the cell) or `"retract"`
    /// smoothly (cubic, from rest) to the start of the constant-velocity phase by `t_end`.
    pub after_impact: AfterImpact,
}

/// What the simple strike does after the planned impact.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum AfterImpact {
    /// Hold the impact posture.
    Hold,
    /// Return to the start of the constant-velocity phase by `t_end` (cubic, from rest).
    Retract,
    /// Reverse the strike velocity at the impact, back up to the start of the
    /// constant-velocity phase, then hold there (a hammer lifted straight after the blow).
    Rebound,
}

impl ConfigFile for StrikeParams {
    const FILE: &'static str = "strike.toml";

    /// Validity of times and joint indices.
    fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        c.finite("q_impact", &self.q_impact)?;
        c.finite("face_velocity", &self.face_velocity)?;
        c.positive("t_const", self.t_const, "s")?;
        if !(self.t_impact > self.t_const && self.t_end > self.t_impact) {
            return Err(c.fail(
                "t_impact",
                format!(
                    "expected t_const < t_impact < t_end, found {} / {} / {}",
                    self.t_const, self.t_impact, self.t_end
                ),
            ));
        }
        // A strike of at most a minute: `t_end = 1e300` once ran (for ever) instead of failing.
        c.within("t_end", self.t_end, (0.0, MAX_EPISODE_S), true, "s")?;
        if self.joints.is_empty() || self.joints.iter().any(|&j| j == 0 || j > DOF) {
            return Err(c.fail(
                "joints",
                format!("expected joint numbers in 1..=7, found {:?}", self.joints),
            ));
        }
        Ok(())
    }
}

impl StrikeParams {}

/// The longest strike or trial a config may ask for (s): 60,000 control ticks.
pub const MAX_EPISODE_S: f64 = 60.0;

/// The joint-space strike plan.
#[derive(Clone, Debug)]
pub struct StrikePlan {
    /// Start and impact posture (rad).
    pub q_impact: JointVec,
    /// Strike joint velocity (rad/s).
    pub qd_strike: JointVec,
    t1: f64,
    t_impact: f64,
    /// The planned face velocity through the impact (m/s, world).
    v_face: nalgebra::Vector3<f64>,
    a2: JointVec,
    a3: JointVec,
    after: AfterImpact,
    t_end: f64,
}

impl StrikePlan {
    /// Plans the strike for `robot` holding `hammer`.
    pub fn new(robot: &RobotModel, hammer: &HammerParams, p: &StrikeParams) -> Result<Self> {
        let q = JointVec::from_column_slice(&p.q_impact);
        robot.check_position_limits(&q)?;
        let k = Kinematics::new(robot, &q);
        let face = k
            .flange
            .transform_point(&hammer.face_center().into())
            .coords;
        let jac = k.point_jacobian(&face);
        let cols: Vec<usize> = p.joints.iter().map(|j| j - 1).collect();
        let a = DMatrix::from_fn(3, cols.len(), |r, c| jac[(r, cols[c])]);
        let v = DVector::from_column_slice(&p.face_velocity);
        let svd = a.clone().svd(true, true);
        if svd
            .singular_values
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
            < 1e-6
        {
            return Err(Error::Infeasible(format!(
                "the face Jacobian of joints {:?} is singular at q_impact",
                p.joints
            )));
        }
        let x = svd
            .solve(&v, 1e-12)
            .map_err(|e| Error::Infeasible(e.to_string()))?;
        let residual = (&a * &x - &v).norm();
        if residual > 1e-6 * v.norm().max(1e-9) {
            return Err(Error::Infeasible(format!(
                "joints {:?} cannot give the face velocity {:?} m/s (residual {residual:.3e} m/s)",
                p.joints, p.face_velocity
            )));
        }
        let mut qd = JointVec::zeros();
        for (c, &j) in cols.iter().enumerate() {
            qd[j] = x[c];
            if qd[j].abs() > robot.joints[j].qd_max {
                return Err(Error::Infeasible(format!(
                    "joint {} would need {:.3} rad/s, beyond its limit {}",
                    j + 1,
                    qd[j],
                    robot.joints[j].qd_max
                )));
            }
        }
        let t1 = p.t_impact - p.t_const;
        let dq = -qd * p.t_const;
        let a3 = (qd * t1 - dq * 2.0) / t1.powi(3);
        let a2 = (dq * 3.0 - qd * t1) / t1.powi(2);
        Ok(Self {
            q_impact: q,
            qd_strike: qd,
            v_face: nalgebra::Vector3::from(p.face_velocity),
            t1,
            t_impact: p.t_impact,
            a2,
            a3,
            after: p.after_impact,
            t_end: p.t_end,
        })
    }

    /// Desired position and velocity at time `t` (s).
    pub fn eval(&self, t: f64) -> (JointVec, JointVec) {
        if t <= self.t1 {
            (
                self.q_impact + self.a2 * (t * t) + self.a3 * (t * t * t),
                self.a2 * (2.0 * t) + self.a3 * (3.0 * t * t),
            )
        } else if t <= self.t_impact + 1e-12 {
            (
                self.q_impact + self.qd_strike * (t - self.t_impact),
                self.qd_strike,
            )
        } else if self.after == AfterImpact::Hold {
            (self.q_impact, JointVec::zeros())
        } else if self.after == AfterImpact::Rebound {
            let back = (t - self.t_impact).min(self.t_impact - self.t1);
            let moving = t - self.t_impact < self.t_impact - self.t1;
            (
                self.q_impact - self.qd_strike * back,
                if moving {
                    -self.qd_strike
                } else {
                    JointVec::zeros()
                },
            )
        } else {
            // Cubic from (q_impact, 0) to (q_impact + dq, 0) over [t_impact, t_end].
            let dq = -self.qd_strike * (self.t_impact - self.t1);
            let duration = self.t_end - self.t_impact;
            let s = ((t - self.t_impact) / duration).min(1.0);
            let shape = 3.0 * s * s - 2.0 * s * s * s;
            let rate = if s < 1.0 {
                (6.0 * s - 6.0 * s * s) / duration
            } else {
                0.0
            };
            (self.q_impact + dq * shape, dq * rate)
        }
    }

    /// Start of the constant-velocity phase (s).
    pub fn strike_start(&self) -> f64 {
        self.t1
    }
}

/// One row of the per-tick trace.
#[derive(Clone, Copy, Debug)]
pub struct TraceRow {
    /// Time at the tick's start (s).
    pub t: f64,
    /// Joint positions at the tick's start (rad).
    pub q: JointVec,
    /// Joint velocities at the tick's start (rad/s).
    pub qd: JointVec,
    /// The PD command before the torque interface (N m, without gravity).
    pub tau_d: JointVec,
    /// What the tick produced.
    pub out: TickOutput,
}

/// Runs the PD strike of `plan` on `sim` from rest under the gains of its config
/// ([`crate::controller::Gains`]); returns the figures and the per-tick trace.
pub fn run_pd_strike(
    sim: &mut Sim,
    plan: &StrikePlan,
    t_end: f64,
    trace: Option<&mut Vec<TraceRow>>,
) -> Result<StrikeMetrics> {
    let c = sim.config();
    crate::approach::check_approach(
        &c.robot,
        &c.hammer,
        &c.loadcell,
        &plan.v_face,
        plan.t1,
        |t| plan.eval(t).0,
    )?;
    let gains = &sim.config().gains;
    let (kp, kd) = (gains.kp(), gains.kd());
    sim.reset(&plan.q_impact, &JointVec::zeros())?;
    let period = sim.config().sim.control.period;
    let n = (t_end / period).round() as usize;
    let mut acc = MetricsAccumulator::with_capacity(16);
    let mut trace = trace;
    if let Some(tr) = trace.as_deref_mut() {
        tr.clear();
        tr.reserve(n);
    }
    for k in 0..n {
        let t = k as f64 * period;
        let (q, qd) = (sim.q(), sim.qd());
        let (q_des, qd_des) = plan.eval(t);
        let tau_d = kp.component_mul(&(q_des - q)) + kd.component_mul(&(qd_des - qd));
        let out = sim.tick(&tau_d)?;
        acc.add(t, period, &out, t >= plan.strike_start());
        if let Some(tr) = trace.as_deref_mut() {
            tr.push(TraceRow {
                t,
                q,
                qd,
                tau_d,
                out,
            });
        }
    }
    Ok(acc.finish(sim.counts()))
}

/// World position of the hammer face center at `q` (nominal, undeflected mount).
pub fn face_position(robot: &RobotModel, hammer: &HammerParams, q: &JointVec) -> Vector3<f64> {
    Kinematics::new(robot, q)
        .flange
        .transform_point(&hammer.face_center().into())
        .coords
}
