//! `RobotCommand` (client to server, UDP, 371 bytes): libfranka-common `rbk_types.h` v10, f64.

use super::wire::Reader;

/// Size of an encoded command (bytes).
pub const ROBOT_COMMAND_SIZE: usize = 371;

mod offset {
    pub const MESSAGE_ID: usize = 0;
    pub const Q_C: usize = 8;
    pub const DQ_C: usize = 64;
    pub const O_T_EE_C: usize = 120;
    pub const O_DP_EE_C: usize = 248;
    pub const ELBOW_C: usize = 296;
    pub const VALID_ELBOW: usize = 312;
    pub const MOTION_GENERATION_FINISHED: usize = 313;
    pub const TAU_J_D: usize = 314;
    pub const TORQUE_COMMAND_FINISHED: usize = 370;
}

/// One command of the 1 kHz exchange.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(non_snake_case)]
pub struct RobotCommand {
    /// The id of the newest state the client accepted: matches the command to a state.
    pub message_id: u64,
    /// Joint-position generator output (rad).
    pub q_c: [f64; 7],
    /// Joint-velocity generator output (rad/s).
    pub dq_c: [f64; 7],
    /// Cartesian pose generator output (4x4 column-major).
    pub O_T_EE_c: [f64; 16],
    /// Cartesian velocity generator output (m/s, rad/s).
    pub O_dP_EE_c: [f64; 6],
    /// Elbow command.
    pub elbow_c: [f64; 2],
    /// Whether `elbow_c` is set.
    pub valid_elbow: bool,
    /// Ends a motion-generator motion.
    pub motion_generation_finished: bool,
    /// Torque command without gravity (N m).
    pub tau_J_d: [f64; 7],
    /// Ends a torque-only motion.
    pub torque_command_finished: bool,
}

impl RobotCommand {
    /// Decodes a datagram; `None` unless it is exactly [`ROBOT_COMMAND_SIZE`] bytes.
    pub fn decode(b: &[u8]) -> Option<Self> {
        if b.len() != ROBOT_COMMAND_SIZE {
            return None;
        }
        let r = Reader::new(b);
        Some(Self {
            message_id: r.u64(offset::MESSAGE_ID),
            q_c: r.f64s(offset::Q_C),
            dq_c: r.f64s(offset::DQ_C),
            O_T_EE_c: r.f64s(offset::O_T_EE_C),
            O_dP_EE_c: r.f64s(offset::O_DP_EE_C),
            elbow_c: r.f64s(offset::ELBOW_C),
            valid_elbow: r.bool(offset::VALID_ELBOW),
            motion_generation_finished: r.bool(offset::MOTION_GENERATION_FINISHED),
            tau_J_d: r.f64s(offset::TAU_J_D),
            torque_command_finished: r.bool(offset::TORQUE_COMMAND_FINISHED),
        })
    }

    /// Encodes (what a client sends; for tests and tools).
    pub fn encode(&self) -> [u8; ROBOT_COMMAND_SIZE] {
        let mut b = [0u8; ROBOT_COMMAND_SIZE];
        b[..8].copy_from_slice(&self.message_id.to_le_bytes());
        let mut put = |at: usize, v: &[f64]| {
            for (i, x) in v.iter().enumerate() {
                b[at + 8 * i..at + 8 * i + 8].copy_from_slice(&x.to_le_bytes());
            }
        };
        put(offset::Q_C, &self.q_c);
        put(offset::DQ_C, &self.dq_c);
        put(offset::O_T_EE_C, &self.O_T_EE_c);
        put(offset::O_DP_EE_C, &self.O_dP_EE_c);
        put(offset::ELBOW_C, &self.elbow_c);
        put(offset::TAU_J_D, &self.tau_J_d);
        b[offset::VALID_ELBOW] = u8::from(self.valid_elbow);
        b[offset::MOTION_GENERATION_FINISHED] = u8::from(self.motion_generation_finished);
        b[offset::TORQUE_COMMAND_FINISHED] = u8::from(self.torque_command_finished);
        b
    }

    /// A torque command for state `message_id`.
    #[allow(non_snake_case)]
    pub fn torque(message_id: u64, tau_J_d: [f64; 7], finished: bool) -> Self {
        Self {
            message_id,
            q_c: [0.0; 7],
            dq_c: [0.0; 7],
            O_T_EE_c: [0.0; 16],
            O_dP_EE_c: [0.0; 6],
            elbow_c: [0.0; 2],
            valid_elbow: false,
            motion_generation_finished: false,
            tau_J_d,
            torque_command_finished: finished,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_and_size_match_the_header() {
        assert_eq!(offset::Q_C, offset::MESSAGE_ID + 8);
        assert_eq!(offset::DQ_C, offset::Q_C + 56);
        assert_eq!(offset::O_T_EE_C, offset::DQ_C + 56);
        assert_eq!(offset::O_DP_EE_C, offset::O_T_EE_C + 128);
        assert_eq!(offset::ELBOW_C, offset::O_DP_EE_C + 48);
        assert_eq!(offset::VALID_ELBOW, offset::ELBOW_C + 16);
        assert_eq!(offset::TAU_J_D, offset::MOTION_GENERATION_FINISHED + 1);
        assert_eq!(offset::TORQUE_COMMAND_FINISHED, offset::TAU_J_D + 56);
        assert_eq!(ROBOT_COMMAND_SIZE, offset::TORQUE_COMMAND_FINISHED + 1);
    }

    #[test]
    fn golden_bytes_decode() {
        let mut b = [0u8; ROBOT_COMMAND_SIZE];
        b[0] = 42;
        b[314..322].copy_from_slice(&1.5f64.to_le_bytes());
        b[370] = 1;
        let c = RobotCommand::decode(&b).unwrap();
        assert_eq!(c.message_id, 42);
        assert_eq!(c.tau_J_d[0], 1.5);
        assert!(c.torque_command_finished);
        assert!(!c.motion_generation_finished);
        assert_eq!(c.encode(), b);
    }

    #[test]
    fn wrong_sizes_are_refused() {
        assert!(RobotCommand::decode(&[0u8; ROBOT_COMMAND_SIZE - 1]).is_none());
        assert!(RobotCommand::decode(&[0u8; ROBOT_COMMAND_SIZE + 1]).is_none());
        assert!(RobotCommand::decode(&[]).is_none());
    }
}
