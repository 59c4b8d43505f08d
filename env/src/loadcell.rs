//! The load cell: a plate on a stiff prismatic spring along its normal.

use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::config::{Check, ConfigFile};
use crate::error::Result;

/// The plate.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Plate {
    /// Mass (kg).
    pub mass: f64,
    /// Full sides (m); z is the thickness along the normal.
    pub size: [f64; 3],
}

/// The spring under the plate.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Spring {
    /// Stiffness along the normal (N/m).
    pub stiffness: f64,
    /// Damping along the normal (N s/m).
    pub damping: f64,
}

/// Where the load cell is.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// World position of the center of the plate's top surface at rest (m).
    pub surface_center: [f64; 3],
    /// Inclination of the plate (deg) about `inclination_axis`.
    pub inclination_deg: f64,
    /// World axis of the inclination.
    pub inclination_axis: [f64; 3],
}

/// The load cell (`configs/loadcell.toml`).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LoadCellParams {
    /// The plate.
    pub plate: Plate,
    /// The spring.
    pub spring: Spring,
    /// The pose.
    pub pose: Pose,
}

impl ConfigFile for LoadCellParams {
    const FILE: &'static str = "loadcell.toml";

    /// Physical validity.
    fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        c.positive("plate.mass", self.plate.mass, "kg")?;
        for (i, s) in self.plate.size.iter().enumerate() {
            c.positive(&format!("plate.size[{i}]"), *s, "m")?;
        }
        c.positive("spring.stiffness", self.spring.stiffness, "N/m")?;
        c.non_negative("spring.damping", self.spring.damping, "N s/m")?;
        c.finite("pose.surface_center", &self.pose.surface_center)?;
        // Plausible ranges (docs/faults.md): a typo such as a stiffness of 1e30 is named here
        // rather than found as a diverged strike.
        c.within("plate.mass", self.plate.mass, (0.0, 1e3), true, "kg")?;
        for (i, s) in self.plate.size.iter().enumerate() {
            c.within(&format!("plate.size[{i}]"), *s, (0.0, 5.0), true, "m")?;
        }
        c.within(
            "spring.stiffness",
            self.spring.stiffness,
            (0.0, 1e11),
            true,
            "N/m",
        )?;
        c.within(
            "spring.damping",
            self.spring.damping,
            (0.0, 1e8),
            false,
            "N s/m",
        )?;
        for (i, v) in self.pose.surface_center.iter().enumerate() {
            c.within(
                &format!("pose.surface_center[{i}]"),
                *v,
                (-5.0, 5.0),
                false,
                "m (world)",
            )?;
        }
        c.finite("pose.inclination_deg", &[self.pose.inclination_deg])?;
        if self.pose.inclination_deg.abs().partial_cmp(&90.0) != Some(std::cmp::Ordering::Less) {
            return Err(c.fail(
                "pose.inclination_deg",
                format!(
                    "expected an angle in (-90, 90) deg, found {}",
                    self.pose.inclination_deg
                ),
            ));
        }
        let axis = Vector3::from(self.pose.inclination_axis);
        if !axis.iter().all(|v| v.is_finite()) || axis.norm() <= 1e-9 {
            return Err(c.fail(
                "pose.inclination_axis",
                format!(
                    "expected a non-zero vector, found {:?}",
                    self.pose.inclination_axis
                ),
            ));
        }
        Ok(())
    }
}

impl LoadCellParams {
    /// World pose of the plate's top-surface frame at rest (z = outward normal).
    pub fn surface_pose(&self) -> Isometry3<f64> {
        let axis = Unit::new_normalize(Vector3::from(self.pose.inclination_axis));
        let rot = UnitQuaternion::from_axis_angle(&axis, self.pose.inclination_deg.to_radians());
        let c = self.pose.surface_center;
        Isometry3::from_parts(Translation3::new(c[0], c[1], c[2]), rot)
    }

    /// Outward unit normal of the plate in the world frame.
    pub fn normal(&self) -> Vector3<f64> {
        self.surface_pose().rotation * Vector3::z()
    }

    /// Natural angular frequency of the plate on its spring (rad/s).
    pub fn omega(&self) -> f64 {
        (self.spring.stiffness / self.plate.mass).sqrt()
    }
}
