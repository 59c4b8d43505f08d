//! The robot's side of one 1 kHz tick, as the FCI behaves (libfranka 0.21.2 `docs/overview.rst`,
//! `docs/system_requirements.rst`, `docs/control_parameters.rst`): which torque is applied, when a
//! motion ends, which error bits a tick raises. No socket, no clock.

use hammer_env::model::{self, DOF, JointVec, RobotModel};

/// Error indices of `research_interface::robot::Error` (libfranka-common `error.h`, 41 flags).
pub mod bit {
    /// `joint_position_limits_violation`.
    pub const JOINT_POSITION_LIMITS: usize = 0;
    /// `joint_velocity_violation`.
    pub const JOINT_VELOCITY: usize = 3;
    /// `joint_reflex`: a collision threshold of SetCollisionBehavior exceeded.
    pub const JOINT_REFLEX: usize = 6;
    /// `communication_constraints_violation`: 20 commands missed in a row.
    pub const COMMUNICATION_CONSTRAINTS: usize = 25;
    /// `controller_torque_discontinuity`.
    pub const TORQUE_DISCONTINUITY: usize = 32;
    /// `tau_J_range_violation`.
    pub const TAU_J_RANGE: usize = 34;
    /// `instability_detection`: the simulator refused a step (diverged); the arm is put back
    /// at rest where the robot last held it.
    pub const INSTABILITY: usize = 35;
}

/// The client's name of error flag `bit` (libfranka `src/errors.cpp`) for the flags this robot
/// raises; `error_N` for the others.
pub fn error_name(b: usize) -> &'static str {
    match b {
        bit::JOINT_POSITION_LIMITS => "joint_position_limits_violation",
        bit::JOINT_VELOCITY => "joint_velocity_violation",
        bit::JOINT_REFLEX => "joint_reflex",
        bit::COMMUNICATION_CONSTRAINTS => "communication_constraints_violation",
        bit::TORQUE_DISCONTINUITY => "controller_torque_discontinuity",
        bit::TAU_J_RANGE => "tau_J_range_violation",
        bit::INSTABILITY => "instability_detection",
        _ => "other_error",
    }
}

/// Commands missed in a row that end a motion (libfranka `docs/system_requirements.rst`: "if 20
/// or more packets are lost in a row, the robot stops with communication_constraints_violation").
pub const MAX_LOST_IN_ROW: u32 = 20;

/// Number of cycles `control_command_success_rate` averages over.
pub const SUCCESS_WINDOW: usize = 100;

/// The collision thresholds of SetCollisionBehavior (N m per joint). A joint whose external
/// torque estimate exceeds `lower` is in contact; one that exceeds `upper` collides: the motion
/// ends with `joint_reflex`. The nominal thresholds are used (the robot switches to the
/// acceleration ones while accelerating; not modelled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionThresholds {
    /// Contact threshold (N m).
    pub lower: [f64; DOF],
    /// Collision threshold (N m).
    pub upper: [f64; DOF],
}

impl Default for CollisionThresholds {
    /// libfranka's examples' `setDefaultBehavior` (`examples/examples_common.cpp`): 20, 20, 18,
    /// 18, 16, 14, 12 N m for both.
    fn default() -> Self {
        let t = [20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0];
        Self { lower: t, upper: t }
    }
}

/// The joint impedance controller of the robot (`SetJointImpedance`'s `K_theta`), holding the
/// arm between motions and after a reflex, and tracking the joint generators:
/// `tau = K (q_d - theta) + D (dq_d - dtheta)` on the motor side (the FCI's `K_theta`), with
/// `D_i = 2 sqrt(K_i M_ii)` (critically damped per joint on the loaded arm's mass matrix
/// diagonal). Gravity is added by the robot afterwards.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointImpedance {
    /// Stiffness (N m/rad).
    pub k: [f64; DOF],
}

impl Default for JointImpedance {
    /// libfranka's examples' `setJointImpedance`: 3000, 3000, 3000, 2500, 2500, 2000, 2000.
    fn default() -> Self {
        Self {
            k: [3000.0, 3000.0, 3000.0, 2500.0, 2500.0, 2000.0, 2000.0],
        }
    }
}

impl JointImpedance {
    /// The torque (N m, without gravity) toward (`q_d`, `dq_d`) from (`q`, `dq`).
    pub fn torque(
        &self,
        loaded: &RobotModel,
        q: &JointVec,
        dq: &JointVec,
        q_d: &JointVec,
        dq_d: &JointVec,
    ) -> JointVec {
        let m = model::mass_matrix(loaded, q);
        JointVec::from_fn(|i, _| {
            let d = 2.0 * (self.k[i] * m[(i, i)]).sqrt();
            self.k[i] * (q_d[i] - q[i]) + d * (dq_d[i] - dq[i])
        })
    }
}

/// The error bits a torque command raises against the last applied one: non-finite values and
/// jumps beyond the torque-rate limit (`tau_rate_max` times the period: 1 N m per tick) are
/// `controller_torque_discontinuity` (a NaN is an infinite jump).
pub fn torque_command_errors(
    robot: &RobotModel,
    period: f64,
    last: &JointVec,
    tau: &[f64; DOF],
) -> Option<usize> {
    (0..DOF)
        .any(|i| {
            let limit = robot.joints[i].tau_rate_max * period * (1.0 + 1e-9);
            !tau[i].is_finite() || (tau[i] - last[i]).abs() > limit
        })
        .then_some(bit::TORQUE_DISCONTINUITY)
}

/// Per-joint contact and collision flags (1.0 or 0.0), as the state reports them.
pub type ContactFlags = ([f64; DOF], [f64; DOF]);

/// The error bits of the plant after a tick: `tau_J` out of range, joint positions or velocities
/// beyond their limits, an external torque beyond the collision threshold. Sets `errors`; returns
/// whether any is set, and the per-joint contact (above `lower`) and collision (above `upper`)
/// flags.
pub fn state_errors(
    robot: &RobotModel,
    q: &JointVec,
    dq: &JointVec,
    tau_j: &JointVec,
    tau_ext: &JointVec,
    thresholds: &CollisionThresholds,
    errors: &mut [bool],
) -> (bool, ContactFlags) {
    let mut contact = [0.0; DOF];
    let mut collision = [0.0; DOF];
    let mut any = false;
    for (i, j) in robot.joints.iter().enumerate() {
        let mut set = |b: usize, on: bool| {
            if on {
                errors[b] = true;
                any = true;
            }
        };
        set(bit::TAU_J_RANGE, tau_j[i].abs() > j.tau_max);
        set(bit::JOINT_POSITION_LIMITS, q[i] < j.q_min || q[i] > j.q_max);
        set(bit::JOINT_VELOCITY, dq[i].abs() > j.qd_max);
        let e = tau_ext[i].abs();
        contact[i] = f64::from(u8::from(e > thresholds.lower[i]));
        collision[i] = f64::from(u8::from(e > thresholds.upper[i]));
        set(bit::JOINT_REFLEX, e > thresholds.upper[i]);
    }
    (any, (contact, collision))
}

/// The last `SUCCESS_WINDOW` cycles: answered in time or not.
#[derive(Clone, Debug)]
pub struct SuccessWindow {
    ring: [bool; SUCCESS_WINDOW],
    next: usize,
    len: usize,
    hits: usize,
}

impl Default for SuccessWindow {
    fn default() -> Self {
        Self {
            ring: [false; SUCCESS_WINDOW],
            next: 0,
            len: 0,
            hits: 0,
        }
    }
}

impl SuccessWindow {
    /// Records one cycle.
    pub fn push(&mut self, hit: bool) {
        if self.len == SUCCESS_WINDOW {
            self.hits -= usize::from(self.ring[self.next]);
        } else {
            self.len += 1;
        }
        self.ring[self.next] = hit;
        self.hits += usize::from(hit);
        self.next = (self.next + 1) % SUCCESS_WINDOW;
    }

    /// Fraction answered over the recorded cycles (0 with none).
    pub fn rate(&self) -> f64 {
        if self.len == 0 {
            0.0
        } else {
            self.hits as f64 / self.len as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn success_window_averages_the_last_hundred() {
        let mut w = SuccessWindow::default();
        assert_eq!(w.rate(), 0.0);
        for _ in 0..100 {
            w.push(false);
        }
        for _ in 0..50 {
            w.push(true);
        }
        assert_eq!(w.rate(), 0.5);
        for _ in 0..100 {
            w.push(true);
        }
        assert_eq!(w.rate(), 1.0);
    }

    #[test]
    fn discontinuity_is_a_jump_beyond_one_newton_metre_per_tick() {
        let r = RobotModel::fr3();
        let last = JointVec::zeros();
        let mut t = [0.0; DOF];
        t[3] = 0.999_999;
        assert_eq!(torque_command_errors(&r, 1e-3, &last, &t), None);
        t[3] = 1.01;
        assert_eq!(
            torque_command_errors(&r, 1e-3, &last, &t),
            Some(bit::TORQUE_DISCONTINUITY)
        );
        t[3] = f64::NAN;
        assert_eq!(
            torque_command_errors(&r, 1e-3, &last, &t),
            Some(bit::TORQUE_DISCONTINUITY)
        );
    }

    #[test]
    fn state_errors_name_the_limit() {
        let r = RobotModel::fr3();
        let th = CollisionThresholds::default();
        let q = JointVec::from(crate::plant::READY);
        let z = JointVec::zeros();
        let mut e = [false; 41];
        assert!(!state_errors(&r, &q, &z, &z, &z, &th, &mut e).0);
        let mut tau = z;
        tau[6] = 12.5;
        assert!(state_errors(&r, &q, &z, &tau, &z, &th, &mut e).0);
        assert!(e[bit::TAU_J_RANGE]);
        let mut e = [false; 41];
        let mut ext = z;
        ext[1] = 15.0;
        assert!(!state_errors(&r, &q, &z, &z, &ext, &th, &mut e).0);
        ext[1] = 25.0;
        let (hit, (contact, collision)) = state_errors(&r, &q, &z, &z, &ext, &th, &mut e);
        assert!(hit && e[bit::JOINT_REFLEX]);
        assert_eq!((contact[1], collision[1], collision[0]), (1.0, 1.0, 0.0));
        let mut e = [false; 41];
        let mut dq = z;
        dq[0] = 3.0;
        assert!(state_errors(&r, &q, &dq, &z, &z, &th, &mut e).0);
        assert!(e[bit::JOINT_VELOCITY]);
    }
}
