//! The schema of `configs/fr3.toml` (the project's FR3 model, its sources kept in the file; notes: `docs/research/fr3.md`).

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Fr3File {
    pub schema_version: u32,
    pub robot: String,
    pub dof: usize,
    pub joint_names: Vec<String>,
    pub global_limits: GlobalLimits,
    pub joint: Vec<JointEntry>,
    pub flange: FlangeEntry,
    pub link: Vec<LinkEntry>,
    #[allow(dead_code)]
    pub dh_craig: Option<toml::Value>,
    #[allow(dead_code)]
    pub keyframes: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
pub(crate) struct GlobalLimits {
    pub torque_rate_max: f64,
    pub joint_acceleration_max: f64,
    pub joint_jerk_max: f64,
    pub limit_eps: f64,
    pub control_period: f64,
    pub cartesian_translation_velocity_max: f64,
    pub cartesian_translation_acceleration_max: f64,
    pub cartesian_translation_jerk_max: f64,
    pub cartesian_rotation_velocity_max: f64,
    pub cartesian_rotation_acceleration_max: f64,
    pub cartesian_rotation_jerk_max: f64,
    pub elbow_velocity_max: f64,
    pub elbow_acceleration_max: f64,
    pub elbow_jerk_max: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
pub(crate) struct JointEntry {
    pub name: String,
    pub parent: String,
    pub child: String,
    #[serde(rename = "type")]
    pub kind: String,
    pub origin_xyz: [f64; 3],
    pub origin_rpy: [f64; 3],
    pub axis: [f64; 3],
    pub position_lower: f64,
    pub position_upper: f64,
    pub position_lower_wide: Option<f64>,
    pub position_upper_wide: Option<f64>,
    pub velocity_max: f64,
    pub torque_max: f64,
    pub torque_rate_max: f64,
    pub acceleration_max: Option<f64>,
    pub jerk_max: Option<f64>,
    pub velocity_limit_offset: Option<f64>,
    pub velocity_limit_decel: Option<f64>,
    pub velocity_limit_q_ref_upper: Option<f64>,
    pub velocity_limit_q_ref_lower: Option<f64>,
    pub menagerie_armature: Option<f64>,
    pub menagerie_damping: Option<f64>,
    pub menagerie_frictionloss: Option<f64>,
    pub menagerie_position_kp: Option<f64>,
    pub menagerie_position_kv: Option<f64>,
    pub fd_damping: Option<f64>,
    pub fd_friction: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
pub(crate) struct FlangeEntry {
    pub name: String,
    pub parent: String,
    pub origin_xyz: [f64; 3],
    pub origin_rpy: [f64; 3],
    pub mass: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct InertiaEntry {
    pub ixx: f64,
    pub ixy: f64,
    pub ixz: f64,
    pub iyy: f64,
    pub iyz: f64,
    pub izz: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
pub(crate) struct LinkEntry {
    pub name: String,
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: InertiaEntry,
    pub principal_moments: Option<[f64; 3]>,
    pub menagerie_mass: Option<f64>,
    pub menagerie_com: Option<[f64; 3]>,
    pub menagerie_inertia_quat_wxyz: Option<[f64; 4]>,
    pub menagerie_diaginertia: Option<[f64; 3]>,
}
