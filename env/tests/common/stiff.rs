//! `configs/stiff`: the earlier embedded default (the hammer rigid on link 7, the stiff joint-7
//! sensor), for the tests of the rigid-mount path and of the rapier world against the reduced one
//! on a rigid mount (the gripped default is compared in `grip_rapier.rs`).

#![allow(dead_code)]

use hammer_env::config::ConfigSource;
use hammer_env::sim::SimConfig;

/// The `configs/stiff` directory.
pub fn stiff() -> ConfigSource {
    ConfigSource::dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/stiff"))
}

/// The simulator setup of `configs/stiff`.
pub fn stiff_config() -> SimConfig {
    SimConfig::load(&stiff()).expect("configs/stiff is valid")
}
