//! `RobotState` (server to client, UDP, 1377 bytes): libfranka-common `rbk_types.h` v10, every
//! array a `floatarray` of f32, matrices 4x4 column-major, frames as in libfranka's
//! `robot_state.h` (O base, F flange, NE nominal end effector, EE end effector, K stiffness).

use super::wire::Writer;

/// Size of the encoded state (bytes).
pub const ROBOT_STATE_SIZE: usize = 1377;

/// Number of error flags (`research_interface::robot::Error`, 0..40).
pub const ERROR_COUNT: usize = 41;

/// Byte offsets of the fields (libfranka-common `rbk_types.h`, packed).
pub(crate) mod offset {
    pub const MESSAGE_ID: usize = 0;
    pub const O_T_EE: usize = 8;
    pub const M_EE: usize = 392;
    pub const M_LOAD: usize = 444;
    pub const ELBOW: usize = 496;
    pub const TAU_J: usize = 512;
    pub const Q: usize = 596;
    pub const JOINT_CONTACT: usize = 736;
    pub const TAU_EXT_HAT_FILTERED: usize = 840;
    pub const O_DDP_O: usize = 940;
    pub const ELBOW_C: usize = 952;
    pub const O_T_EE_C: usize = 976;
    pub const THETA: usize = 1088;
    pub const ACCELEROMETER_TOP: usize = 1144;
    pub const MOTION_GENERATOR_MODE: usize = 1288;
    pub const CONTROLLER_MODE: usize = 1289;
    pub const ERRORS: usize = 1290;
    pub const REFLEX_REASON: usize = 1331;
    pub const ROBOT_MODE: usize = 1372;
    pub const SUCCESS_RATE: usize = 1373;
}

/// The robot state in f64, as the server computes it; [`RobotState::encode`] rounds to the wire's
/// f32. Field meanings follow libfranka's `franka::RobotState` (units: rad, rad/s, N m, m, kg).
#[derive(Clone, Debug, PartialEq)]
#[allow(non_snake_case, missing_docs)]
pub struct RobotState {
    /// Strictly increasing; the client reads it as time in ms.
    pub message_id: u64,
    pub O_T_EE: [f64; 16],
    pub O_T_EE_d: [f64; 16],
    pub F_T_EE: [f64; 16],
    pub EE_T_K: [f64; 16],
    pub F_T_NE: [f64; 16],
    pub NE_T_EE: [f64; 16],
    pub m_ee: f64,
    pub I_ee: [f64; 9],
    pub F_x_Cee: [f64; 3],
    pub m_load: f64,
    pub I_load: [f64; 9],
    pub F_x_Cload: [f64; 3],
    pub elbow: [f64; 2],
    pub elbow_d: [f64; 2],
    /// Measured link-side joint torque, with gravity (N m).
    pub tau_J: [f64; 7],
    /// Desired torque without gravity: the last command (N m).
    pub tau_J_d: [f64; 7],
    pub dtau_J: [f64; 7],
    pub q: [f64; 7],
    pub q_d: [f64; 7],
    pub dq: [f64; 7],
    pub dq_d: [f64; 7],
    pub ddq_d: [f64; 7],
    pub joint_contact: [f64; 7],
    pub cartesian_contact: [f64; 6],
    pub joint_collision: [f64; 7],
    pub cartesian_collision: [f64; 6],
    pub tau_ext_hat_filtered: [f64; 7],
    pub O_F_ext_hat_K: [f64; 6],
    pub K_F_ext_hat_K: [f64; 6],
    pub O_dP_EE_d: [f64; 6],
    /// Base acceleration; the robot sends gravity, (0, 0, -9.81) m/s^2.
    pub O_ddP_O: [f64; 3],
    pub elbow_c: [f64; 2],
    pub delbow_c: [f64; 2],
    pub ddelbow_c: [f64; 2],
    pub O_T_EE_c: [f64; 16],
    pub O_dP_EE_c: [f64; 6],
    pub O_ddP_EE_c: [f64; 6],
    /// Motor-side position, output-referred (rad).
    pub theta: [f64; 7],
    pub dtheta: [f64; 7],
    pub accelerometer_top: [f64; 18],
    pub accelerometer_bottom: [f64; 18],
    /// 0 Idle, 1 JointPosition, 2 JointVelocity, 3 CartesianPosition, 4 CartesianVelocity, 5 None.
    pub motion_generator_mode: u8,
    /// 0 JointImpedance, 1 CartesianImpedance, 2 ExternalController, 3 Other.
    pub controller_mode: u8,
    /// Current errors (`current_errors` in the client).
    pub errors: [bool; ERROR_COUNT],
    /// Errors that ended the last motion (`last_motion_errors`).
    pub reflex_reason: [bool; ERROR_COUNT],
    /// 0 Other, 1 Idle, 2 Move, 3 Guiding, 4 Reflex, 5 UserStopped, 6 AutomaticErrorRecovery.
    pub robot_mode: u8,
    /// Fraction of the last 100 commands received in time; 0 with no motion.
    pub control_command_success_rate: f64,
}

/// The 4x4 identity, column-major.
pub const IDENTITY: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

impl Default for RobotState {
    fn default() -> Self {
        Self {
            message_id: 0,
            O_T_EE: IDENTITY,
            O_T_EE_d: IDENTITY,
            F_T_EE: IDENTITY,
            EE_T_K: IDENTITY,
            F_T_NE: IDENTITY,
            NE_T_EE: IDENTITY,
            m_ee: 0.0,
            I_ee: [0.0; 9],
            F_x_Cee: [0.0; 3],
            m_load: 0.0,
            I_load: [0.0; 9],
            F_x_Cload: [0.0; 3],
            elbow: [0.0; 2],
            elbow_d: [0.0; 2],
            tau_J: [0.0; 7],
            tau_J_d: [0.0; 7],
            dtau_J: [0.0; 7],
            q: [0.0; 7],
            q_d: [0.0; 7],
            dq: [0.0; 7],
            dq_d: [0.0; 7],
            ddq_d: [0.0; 7],
            joint_contact: [0.0; 7],
            cartesian_contact: [0.0; 6],
            joint_collision: [0.0; 7],
            cartesian_collision: [0.0; 6],
            tau_ext_hat_filtered: [0.0; 7],
            O_F_ext_hat_K: [0.0; 6],
            K_F_ext_hat_K: [0.0; 6],
            O_dP_EE_d: [0.0; 6],
            O_ddP_O: [0.0, 0.0, -9.81],
            elbow_c: [0.0; 2],
            delbow_c: [0.0; 2],
            ddelbow_c: [0.0; 2],
            O_T_EE_c: IDENTITY,
            O_dP_EE_c: [0.0; 6],
            O_ddP_EE_c: [0.0; 6],
            theta: [0.0; 7],
            dtheta: [0.0; 7],
            accelerometer_top: [0.0; 18],
            accelerometer_bottom: [0.0; 18],
            motion_generator_mode: 0,
            controller_mode: 3,
            errors: [false; ERROR_COUNT],
            reflex_reason: [false; ERROR_COUNT],
            robot_mode: 1,
            control_command_success_rate: 0.0,
        }
    }
}

impl RobotState {
    /// Encodes into `out` (every byte written; no allocation).
    pub fn encode(&self, out: &mut [u8; ROBOT_STATE_SIZE]) {
        let mut w = Writer::new(out);
        w.u64(offset::MESSAGE_ID, self.message_id);
        let mut at = offset::O_T_EE;
        for m in [
            &self.O_T_EE,
            &self.O_T_EE_d,
            &self.F_T_EE,
            &self.EE_T_K,
            &self.F_T_NE,
            &self.NE_T_EE,
        ] {
            at = w.f32s(at, m);
        }
        debug_assert_eq!(at, offset::M_EE);
        at = w.f32s(at, &[self.m_ee]);
        at = w.f32s(at, &self.I_ee);
        at = w.f32s(at, &self.F_x_Cee);
        debug_assert_eq!(at, offset::M_LOAD);
        at = w.f32s(at, &[self.m_load]);
        at = w.f32s(at, &self.I_load);
        at = w.f32s(at, &self.F_x_Cload);
        debug_assert_eq!(at, offset::ELBOW);
        at = w.f32s(at, &self.elbow);
        at = w.f32s(at, &self.elbow_d);
        debug_assert_eq!(at, offset::TAU_J);
        for v in [&self.tau_J, &self.tau_J_d, &self.dtau_J] {
            at = w.f32s(at, v);
        }
        debug_assert_eq!(at, offset::Q);
        for v in [&self.q, &self.q_d, &self.dq, &self.dq_d, &self.ddq_d] {
            at = w.f32s(at, v);
        }
        debug_assert_eq!(at, offset::JOINT_CONTACT);
        at = w.f32s(at, &self.joint_contact);
        at = w.f32s(at, &self.cartesian_contact);
        at = w.f32s(at, &self.joint_collision);
        at = w.f32s(at, &self.cartesian_collision);
        debug_assert_eq!(at, offset::TAU_EXT_HAT_FILTERED);
        at = w.f32s(at, &self.tau_ext_hat_filtered);
        at = w.f32s(at, &self.O_F_ext_hat_K);
        at = w.f32s(at, &self.K_F_ext_hat_K);
        at = w.f32s(at, &self.O_dP_EE_d);
        debug_assert_eq!(at, offset::O_DDP_O);
        at = w.f32s(at, &self.O_ddP_O);
        debug_assert_eq!(at, offset::ELBOW_C);
        at = w.f32s(at, &self.elbow_c);
        at = w.f32s(at, &self.delbow_c);
        at = w.f32s(at, &self.ddelbow_c);
        debug_assert_eq!(at, offset::O_T_EE_C);
        at = w.f32s(at, &self.O_T_EE_c);
        at = w.f32s(at, &self.O_dP_EE_c);
        at = w.f32s(at, &self.O_ddP_EE_c);
        debug_assert_eq!(at, offset::THETA);
        at = w.f32s(at, &self.theta);
        at = w.f32s(at, &self.dtheta);
        debug_assert_eq!(at, offset::ACCELEROMETER_TOP);
        at = w.f32s(at, &self.accelerometer_top);
        at = w.f32s(at, &self.accelerometer_bottom);
        debug_assert_eq!(at, offset::MOTION_GENERATOR_MODE);
        w.u8(offset::MOTION_GENERATOR_MODE, self.motion_generator_mode);
        w.u8(offset::CONTROLLER_MODE, self.controller_mode);
        w.bools(offset::ERRORS, &self.errors);
        w.bools(offset::REFLEX_REASON, &self.reflex_reason);
        w.u8(offset::ROBOT_MODE, self.robot_mode);
        w.f32(
            offset::SUCCESS_RATE,
            self.control_command_success_rate as f32,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::wire::Reader;

    /// The offsets of rbk_types.h, summed from the field list by hand (section 3.1 of the
    /// protocol note), and the total size.
    #[test]
    fn offsets_and_size_match_the_header() {
        let f = 4;
        assert_eq!(offset::M_EE, 8 + 6 * 16 * f);
        assert_eq!(offset::M_LOAD, offset::M_EE + 13 * f);
        assert_eq!(offset::ELBOW, offset::M_LOAD + 13 * f);
        assert_eq!(offset::TAU_J, offset::ELBOW + 4 * f);
        assert_eq!(offset::Q, offset::TAU_J + 21 * f);
        assert_eq!(offset::JOINT_CONTACT, offset::Q + 35 * f);
        assert_eq!(offset::TAU_EXT_HAT_FILTERED, offset::JOINT_CONTACT + 26 * f);
        assert_eq!(offset::O_DDP_O, offset::TAU_EXT_HAT_FILTERED + 25 * f);
        assert_eq!(offset::ELBOW_C, offset::O_DDP_O + 3 * f);
        assert_eq!(offset::O_T_EE_C, offset::ELBOW_C + 6 * f);
        assert_eq!(offset::THETA, offset::O_T_EE_C + 28 * f);
        assert_eq!(offset::ACCELEROMETER_TOP, offset::THETA + 14 * f);
        assert_eq!(
            offset::MOTION_GENERATOR_MODE,
            offset::ACCELEROMETER_TOP + 36 * f
        );
        assert_eq!(offset::ERRORS, offset::MOTION_GENERATOR_MODE + 2);
        assert_eq!(offset::REFLEX_REASON, offset::ERRORS + ERROR_COUNT);
        assert_eq!(offset::ROBOT_MODE, offset::REFLEX_REASON + ERROR_COUNT);
        assert_eq!(offset::SUCCESS_RATE, offset::ROBOT_MODE + 1);
        assert_eq!(ROBOT_STATE_SIZE, offset::SUCCESS_RATE + f);
    }

    #[test]
    fn encoded_fields_sit_at_their_offsets() {
        let mut s = RobotState {
            message_id: 0x0102_0304_0506_0708,
            robot_mode: 2,
            motion_generator_mode: 5,
            controller_mode: 2,
            control_command_success_rate: 0.5,
            ..Default::default()
        };
        s.q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
        s.theta[6] = -1.25;
        s.tau_ext_hat_filtered[0] = 3.0;
        s.errors[25] = true;
        s.reflex_reason[32] = true;
        s.O_T_EE[12] = 0.3;
        let mut b = [0xAA; ROBOT_STATE_SIZE];
        s.encode(&mut b);
        // Golden bytes of the first fields.
        assert_eq!(&b[..8], &[8, 7, 6, 5, 4, 3, 2, 1]);
        assert_eq!(&b[8..12], &1.0f32.to_le_bytes());
        let r = Reader::new(&b);
        let f32_at = |at: usize| f32::from_le_bytes(b[at..at + 4].try_into().unwrap());
        assert_eq!(f32_at(offset::O_T_EE + 12 * 4), 0.3f32);
        assert_eq!(f32_at(offset::Q), 0.1f32);
        assert_eq!(f32_at(offset::Q + 6 * 4), 0.7f32);
        assert_eq!(f32_at(offset::THETA + 6 * 4), -1.25f32);
        assert_eq!(f32_at(offset::TAU_EXT_HAT_FILTERED), 3.0f32);
        assert_eq!(f32_at(offset::O_DDP_O + 8), -9.81f32);
        assert_eq!(r.u8(offset::MOTION_GENERATOR_MODE), 5);
        assert_eq!(r.u8(offset::CONTROLLER_MODE), 2);
        assert_eq!(r.u8(offset::ERRORS + 25), 1);
        assert_eq!(r.u8(offset::ERRORS + 24), 0);
        assert_eq!(r.u8(offset::REFLEX_REASON + 32), 1);
        assert_eq!(r.u8(offset::ROBOT_MODE), 2);
        assert_eq!(f32_at(offset::SUCCESS_RATE), 0.5f32);
        // Every byte was written: no 0xAA filler left in the padding-free layout.
        let filler = b.iter().filter(|&&x| x == 0xAA).count();
        assert_eq!(filler, 0);
    }
}
