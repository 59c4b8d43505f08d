//! hammer-env: the FR3 hammering simulator.
//!
//! A constant [`model::RobotModel`] (FR3 kinematics, inertials, limits), a rapier [`world::World`]
//! with the hammer and the load cell, the FCI-like [`torque_interface`], the [`gearbox`] model and
//! the strike that ties them together.
#![warn(missing_docs)]

pub mod approach;
pub mod config;
pub mod contacts;
pub mod controller;
pub mod decomposition;
pub mod error;
pub mod gearbox;
pub mod model;

pub use error::{Error, Result};
pub mod experiment;
pub mod franka_log;
pub mod hammer;
pub mod input;
pub mod loadcell;
pub mod metrics;
pub mod mjcf;
pub mod nail;
pub mod plot;
pub mod reduced;
pub mod sim;
pub mod sim_params;
pub mod strike;
pub mod target;
pub mod task;
pub mod torque_interface;
pub mod trace;
pub mod trial;
pub mod world;
