//! The nail target: a nail set into a wooden block, driven by blows of the hammer's face
//! (docs/nail.md; the physics and its sources: docs/research/nail_driving.md).
//!
//! - `params.rs`: `configs/nail.toml`, nail and wood presets resolved into [`NailParams`];
//! - `resistance.rs`: the driving and holding thresholds, buckling, yield, glancing, and the
//!   per-blow closed forms;
//! - `contact.rs`: the per-episode [`NailState`] and its contact with the face over a step;
//! - `blow.rs`: one blow of a free head, the 1-DOF reference;
//! - `reduced.rs`: the rigid-mount arm's face on the nail in the reduced world.

mod blow;
mod contact;
mod params;
mod reduced;
mod resistance;

pub use blow::{Blow, free_head_blow};
pub use contact::{NailState, NailStep};
pub use params::{
    FaceContact, JANKA_AREA, NailConfig, NailParams, NailPose, NailPreset, Quake, Selection, Steel,
    WOOD_HANDBOOK_WITHDRAWAL, WoodPreset,
};
pub use reduced::NailContact;
pub use resistance::{K_HELD, K_SLIDING};
