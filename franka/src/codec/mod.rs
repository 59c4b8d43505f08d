//! The wire codec of libfranka's robot protocol, server version 10.
//!
//! Every struct is packed little-endian with no padding (libfranka-common
//! `include/research_interface/robot/service_types.h` and `rbk_types.h`, commit d96c221, under
//! `#pragma pack(push, 1)`). Fields are read and written at explicit offsets with
//! `from_le_bytes` / `to_le_bytes`; the sizes are constants checked by the tests.
//!
//! - TCP service channel: a 12-byte [`Header`] (`command`, `command_id`, `size`, all u32, `size`
//!   counting the header), then the request or response payload ([`service`]).
//! - UDP 1 kHz exchange: [`RobotState`] (server to client, 1377 bytes, f32 fields) and
//!   [`RobotCommand`] (client to server, 371 bytes, f64 fields).

mod command;
pub mod service;
mod state;
mod wire;

pub use command::{ROBOT_COMMAND_SIZE, RobotCommand};
pub use state::{ERROR_COUNT, ROBOT_STATE_SIZE, RobotState};

/// The protocol version this server speaks (`kVersion`).
pub const VERSION: u16 = 10;

/// The service port (`kCommandPort`).
pub const COMMAND_PORT: u16 = 1337;

/// Size of the TCP message header (bytes).
pub const HEADER_SIZE: usize = 12;

/// The header in front of every TCP message, in both directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Command id (`Command`, u32): 0 Connect ... 11 GetRobotModel.
    pub command: u32,
    /// The client's running request number; a reply carries the request's.
    pub command_id: u32,
    /// Total message length in bytes, header included.
    pub size: u32,
}

impl Header {
    /// Reads a header from the first [`HEADER_SIZE`] bytes of `b`; `None` if `b` is shorter.
    pub fn decode(b: &[u8]) -> Option<Self> {
        let b = b.get(..HEADER_SIZE)?;
        let r = wire::Reader::new(b);
        Some(Self {
            command: r.u32(0),
            command_id: r.u32(4),
            size: r.u32(8),
        })
    }

    /// Appends the 12 header bytes to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.command.to_le_bytes());
        out.extend_from_slice(&self.command_id.to_le_bytes());
        out.extend_from_slice(&self.size.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_golden_bytes() {
        // The Connect header both clients send (captured: command 0, id 0, size 16).
        let h = Header {
            command: 0,
            command_id: 0,
            size: 16,
        };
        let mut b = Vec::new();
        h.encode(&mut b);
        assert_eq!(b, [0, 0, 0, 0, 0, 0, 0, 0, 16, 0, 0, 0]);
        assert_eq!(Header::decode(&b), Some(h));
        assert_eq!(Header::decode(&b[..11]), None);
    }
}
