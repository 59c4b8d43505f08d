//! hammer-env: the FR3 hammering simulator.
pub mod gearbox;
