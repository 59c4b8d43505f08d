//! The paper's controller (Ueda and Kikuuwe, Section III): backward-in-time planning from the
//! impact state ([`plan`]), the three modes and their control laws ([`law`]), and the free-form
//! joint-7 pulse that can replace Eq. (14) ([`pulse`]), and the joint PD gains of Table I
//! ([`gains`], `configs/gains.toml`).

pub mod gains;
pub mod law;
pub mod plan;
pub mod pulse;

pub use gains::Gains;
pub use law::{
    Controller, ControllerParams, ControllerState, LiftPoint, M3Law, Mode, PresetToml,
    load_presets, parse_presets,
};
pub use plan::{
    IkOptions, Plan, TaskRow, Timing, face_jacobian, face_orientation, face_pose, solve_ik,
    strike_velocity,
};
pub use pulse::{PulseKind, PulseTable, PulseToml};
