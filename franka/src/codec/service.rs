//! The TCP service commands of v10 (libfranka-common `service_types.h`): requests decoded from
//! their payload, replies encoded as header + status byte (+ payload).

use super::wire::Reader;
use super::{HEADER_SIZE, Header};

/// Command ids (`Command`, u32).
#[allow(missing_docs)]
pub mod id {
    pub const CONNECT: u32 = 0;
    pub const MOVE: u32 = 1;
    pub const STOP_MOVE: u32 = 2;
    pub const SET_COLLISION_BEHAVIOR: u32 = 3;
    pub const SET_JOINT_IMPEDANCE: u32 = 4;
    pub const SET_CARTESIAN_IMPEDANCE: u32 = 5;
    pub const SET_GUIDING_MODE: u32 = 6;
    pub const SET_EE_TO_K: u32 = 7;
    pub const SET_NE_TO_EE: u32 = 8;
    pub const SET_LOAD: u32 = 9;
    pub const AUTOMATIC_ERROR_RECOVERY: u32 = 10;
    pub const GET_ROBOT_MODEL: u32 = 11;
}

/// `Move::ControllerMode` (u32 on the wire).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveController {
    /// The robot's joint impedance controller.
    JointImpedance,
    /// The robot's Cartesian impedance controller.
    CartesianImpedance,
    /// The user's torques (`tau_J_d`).
    External,
}

/// `Move::MotionGeneratorMode` (u32 on the wire).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveGenerator {
    /// `q_c`.
    JointPosition,
    /// `dq_c`.
    JointVelocity,
    /// `O_T_EE_c`.
    CartesianPosition,
    /// `O_dP_EE_c`.
    CartesianVelocity,
    /// No generator (torque control).
    None,
}

/// `Move::Status` (u8).
#[allow(missing_docs)]
pub mod move_status {
    pub const SUCCESS: u8 = 0;
    pub const MOTION_STARTED: u8 = 1;
    pub const PREEMPTED: u8 = 2;
    pub const COMMAND_NOT_POSSIBLE: u8 = 5;
    pub const INVALID_ARGUMENT: u8 = 7;
    pub const REFLEX_ABORTED: u8 = 8;
}

/// The common statuses of the getter/setter commands (u8).
#[allow(missing_docs)]
pub mod status {
    pub const SUCCESS: u8 = 0;
    pub const COMMAND_NOT_POSSIBLE: u8 = 1;
    pub const INVALID_ARGUMENT: u8 = 2;
    /// Connect's `kIncompatibleLibraryVersion`.
    pub const INCOMPATIBLE_VERSION: u8 = 1;
}

/// A decoded request (decoded once per service call, never per tick, so the large
/// SetCollisionBehavior variant is not boxed).
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs, clippy::large_enum_variant)]
pub enum Request {
    Connect {
        version: u16,
        udp_port: u16,
    },
    Move {
        controller: MoveController,
        generator: MoveGenerator,
        /// Maximum path deviation: translation (m), rotation (rad), elbow (rad).
        path_deviation: [f64; 3],
        goal_deviation: [f64; 3],
        asynchronous: bool,
    },
    StopMove,
    SetCollisionBehavior {
        /// Lower / upper torque thresholds, acceleration then nominal (N m).
        torque: [[f64; 7]; 4],
        /// Lower / upper force thresholds, acceleration then nominal (N, N m).
        force: [[f64; 6]; 4],
    },
    SetJointImpedance {
        k_theta: [f64; 7],
    },
    SetCartesianImpedance {
        k_x: [f64; 6],
    },
    SetGuidingMode {
        axes: [bool; 6],
        nullspace: bool,
    },
    SetEEToK {
        ee_t_k: [f64; 16],
    },
    SetNEToEE {
        ne_t_ee: [f64; 16],
    },
    SetLoad {
        mass: f64,
        com: [f64; 3],
        inertia: [f64; 9],
    },
    AutomaticErrorRecovery,
    GetRobotModel,
}

/// Why a frame is not a request this server understands.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// An id outside 0..=11.
    #[error("command: expected an id in 0..=11, found {0}")]
    UnknownCommand(u32),
    /// A payload shorter than the command's.
    #[error("{command}: expected at least {expected} bytes, found {found}")]
    Short {
        /// The command id.
        command: u32,
        /// Bytes the request needs, header included.
        expected: usize,
        /// Bytes in the frame.
        found: usize,
    },
    /// A mode value outside its enum.
    #[error("move: expected controller mode 0..=2 and generator mode 0..=4, found {0} and {1}")]
    BadMode(u32, u32),
}

/// Request sizes, header included (the sizes seen from the clients: Connect 16, Move 125,
/// SetCollisionBehavior 428, SetJointImpedance 68, the bodiless ones 12).
pub fn request_size(command: u32) -> Option<usize> {
    let payload = match command {
        id::CONNECT => 4,
        id::MOVE => 4 + 4 + 24 + 24 + 1 + 56,
        id::STOP_MOVE | id::AUTOMATIC_ERROR_RECOVERY | id::GET_ROBOT_MODEL => 0,
        id::SET_COLLISION_BEHAVIOR => 4 * 56 + 4 * 48,
        id::SET_JOINT_IMPEDANCE => 56,
        id::SET_CARTESIAN_IMPEDANCE => 48,
        id::SET_GUIDING_MODE => 7,
        id::SET_EE_TO_K | id::SET_NE_TO_EE => 128,
        id::SET_LOAD => 8 + 24 + 72,
        _ => return None,
    };
    Some(HEADER_SIZE + payload)
}

impl Request {
    /// Decodes the frame `b` (header included, `b.len()` = the header's size). Trailing bytes
    /// beyond the request are ignored, as the client ignores them in replies.
    pub fn decode(header: &Header, b: &[u8]) -> Result<Self, DecodeError> {
        let need =
            request_size(header.command).ok_or(DecodeError::UnknownCommand(header.command))?;
        if b.len() < need {
            return Err(DecodeError::Short {
                command: header.command,
                expected: need,
                found: b.len(),
            });
        }
        let r = Reader::new(&b[HEADER_SIZE..]);
        Ok(match header.command {
            id::CONNECT => Self::Connect {
                version: r.u16(0),
                udp_port: r.u16(2),
            },
            id::MOVE => {
                let (c, g) = (r.u32(0), r.u32(4));
                let controller = match c {
                    0 => MoveController::JointImpedance,
                    1 => MoveController::CartesianImpedance,
                    2 => MoveController::External,
                    _ => return Err(DecodeError::BadMode(c, g)),
                };
                let generator = match g {
                    0 => MoveGenerator::JointPosition,
                    1 => MoveGenerator::JointVelocity,
                    2 => MoveGenerator::CartesianPosition,
                    3 => MoveGenerator::CartesianVelocity,
                    4 => MoveGenerator::None,
                    _ => return Err(DecodeError::BadMode(c, g)),
                };
                Self::Move {
                    controller,
                    generator,
                    path_deviation: r.f64s(8),
                    goal_deviation: r.f64s(32),
                    asynchronous: r.bool(56),
                }
            }
            id::STOP_MOVE => Self::StopMove,
            id::SET_COLLISION_BEHAVIOR => Self::SetCollisionBehavior {
                torque: std::array::from_fn(|i| r.f64s(56 * i)),
                force: std::array::from_fn(|i| r.f64s(224 + 48 * i)),
            },
            id::SET_JOINT_IMPEDANCE => Self::SetJointImpedance { k_theta: r.f64s(0) },
            id::SET_CARTESIAN_IMPEDANCE => Self::SetCartesianImpedance { k_x: r.f64s(0) },
            id::SET_GUIDING_MODE => Self::SetGuidingMode {
                axes: std::array::from_fn(|i| r.bool(i)),
                nullspace: r.bool(6),
            },
            id::SET_EE_TO_K => Self::SetEEToK { ee_t_k: r.f64s(0) },
            id::SET_NE_TO_EE => Self::SetNEToEE { ne_t_ee: r.f64s(0) },
            id::SET_LOAD => Self::SetLoad {
                mass: r.f64(0),
                com: r.f64s(8),
                inertia: r.f64s(32),
            },
            id::AUTOMATIC_ERROR_RECOVERY => Self::AutomaticErrorRecovery,
            _ => Self::GetRobotModel,
        })
    }
}

/// A reply frame: header (`command`, `command_id`, total size), the status byte, then `extra`.
pub fn reply(command: u32, command_id: u32, status: u8, extra: &[u8]) -> Vec<u8> {
    let size = HEADER_SIZE + 1 + extra.len();
    let mut out = Vec::with_capacity(size);
    Header {
        command,
        command_id,
        size: size as u32,
    }
    .encode(&mut out);
    out.push(status);
    out.extend_from_slice(extra);
    out
}

/// Connect's reply: status and this server's version (15 bytes).
pub fn connect_reply(command_id: u32, status: u8) -> Vec<u8> {
    reply(
        id::CONNECT,
        command_id,
        status,
        &super::VERSION.to_le_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(command: u32, payload: &[u8]) -> (Header, Vec<u8>) {
        let h = Header {
            command,
            command_id: 7,
            size: (HEADER_SIZE + payload.len()) as u32,
        };
        let mut b = Vec::new();
        h.encode(&mut b);
        b.extend_from_slice(payload);
        (h, b)
    }

    #[test]
    fn request_sizes_are_those_the_clients_send() {
        assert_eq!(request_size(id::CONNECT), Some(16));
        assert_eq!(request_size(id::MOVE), Some(125));
        assert_eq!(request_size(id::SET_COLLISION_BEHAVIOR), Some(428));
        assert_eq!(request_size(id::SET_JOINT_IMPEDANCE), Some(68));
        assert_eq!(request_size(id::SET_CARTESIAN_IMPEDANCE), Some(60));
        assert_eq!(request_size(id::SET_GUIDING_MODE), Some(19));
        assert_eq!(request_size(id::SET_EE_TO_K), Some(140));
        assert_eq!(request_size(id::SET_NE_TO_EE), Some(140));
        assert_eq!(request_size(id::SET_LOAD), Some(116));
        for c in [
            id::STOP_MOVE,
            id::AUTOMATIC_ERROR_RECOVERY,
            id::GET_ROBOT_MODEL,
        ] {
            assert_eq!(request_size(c), Some(12));
        }
        assert_eq!(request_size(12), None);
    }

    #[test]
    fn connect_golden_bytes() {
        // Captured from pylibfranka 0.21.3: version 10 (0a 00), then the UDP port.
        let (h, b) = frame(id::CONNECT, &[0x0a, 0x00, 0x39, 0x30]);
        assert_eq!(
            Request::decode(&h, &b),
            Ok(Request::Connect {
                version: 10,
                udp_port: 12345
            })
        );
        let r = connect_reply(0, status::SUCCESS);
        assert_eq!(r, [0, 0, 0, 0, 0, 0, 0, 0, 15, 0, 0, 0, 0, 10, 0]);
    }

    #[test]
    fn move_decodes_the_torque_request() {
        let mut p = Vec::new();
        p.extend_from_slice(&2u32.to_le_bytes());
        p.extend_from_slice(&4u32.to_le_bytes());
        for d in [
            10.0f64,
            3.12,
            std::f64::consts::TAU,
            10.0,
            3.12,
            std::f64::consts::TAU,
        ] {
            p.extend_from_slice(&d.to_le_bytes());
        }
        p.push(0);
        p.extend_from_slice(&[0u8; 56]);
        assert_eq!(p.len() + HEADER_SIZE, 125);
        let (h, b) = frame(id::MOVE, &p);
        let Ok(Request::Move {
            controller,
            generator,
            path_deviation,
            asynchronous,
            ..
        }) = Request::decode(&h, &b)
        else {
            panic!("not a move")
        };
        assert_eq!(controller, MoveController::External);
        assert_eq!(generator, MoveGenerator::None);
        assert_eq!(path_deviation[1], 3.12);
        assert!(!asynchronous);
        p[0] = 9;
        let (h, b) = frame(id::MOVE, &p);
        assert_eq!(Request::decode(&h, &b), Err(DecodeError::BadMode(9, 4)));
    }

    #[test]
    fn short_and_unknown_frames_are_errors() {
        let (h, b) = frame(id::SET_JOINT_IMPEDANCE, &[0u8; 55]);
        assert!(matches!(
            Request::decode(&h, &b),
            Err(DecodeError::Short {
                expected: 68,
                found: 67,
                ..
            })
        ));
        let (h, b) = frame(40, &[]);
        assert_eq!(
            Request::decode(&h, &b),
            Err(DecodeError::UnknownCommand(40))
        );
    }

    #[test]
    fn set_collision_behavior_reads_the_eight_arrays() {
        let mut p = Vec::new();
        for i in 0..4 {
            for j in 0..7 {
                p.extend_from_slice(&f64::from(10 * i + j).to_le_bytes());
            }
        }
        for i in 0..4 {
            for j in 0..6 {
                p.extend_from_slice(&f64::from(100 + 10 * i + j).to_le_bytes());
            }
        }
        let (h, b) = frame(id::SET_COLLISION_BEHAVIOR, &p);
        let Ok(Request::SetCollisionBehavior { torque, force }) = Request::decode(&h, &b) else {
            panic!("not decoded")
        };
        assert_eq!(torque[3][6], 36.0);
        assert_eq!(force[0][0], 100.0);
        assert_eq!(force[3][5], 135.0);
    }
}
