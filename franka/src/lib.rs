//! hammer-franka: the simulated FR3 behind libfranka's network protocol (server version 10), so
//! that unmodified libfranka, pylibfranka and franky programs run against the simulator.
//!
//! - [`codec`]: the wire structs (TCP service messages, the UDP state and command).
//! - [`connection`]: the robot's protocol state machine, sans-I/O.
//! - [`motion`]: the per-tick rules (limits, discontinuity, collision, the joint impedance).
//! - [`plant`]: the simulator ([`hammer_env::sim::Sim`]) as the robot's body.
//! - [`record`]: the side channel, a trace and a summary per motion (the load cell's force).
//! - [`urdf`]: the URDF of GetRobotModel, from the configs.
//! - [`server`]: the thin real-time loop on std::net sockets.
#![warn(missing_docs)]

pub mod codec;
pub mod connection;
pub mod error;
pub mod motion;
pub mod plant;
pub mod record;
pub mod server;
pub mod urdf;

pub use error::{Error, Result};
