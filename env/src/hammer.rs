//! The hammer at the flange: geometry, mass properties and how it is mounted.

use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;

use crate::config::{Check, ConfigFile};
use crate::error::Result;
use crate::model::Inertial;

/// Handle: a thin rod from the flange origin to the head center along flange +y.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Handle {
    /// Mass (kg).
    pub mass: f64,
    /// Flange origin to head center (m).
    pub length: f64,
}

/// Head: a box with a crowned striking face on its -x side (flange frame).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Head {
    /// Mass (kg).
    pub mass: f64,
    /// Full box sides along flange x, y, z (m).
    pub size: [f64; 3],
    /// Radius of the spherical cap that forms the striking face (m).
    pub face_crown_radius: f64,
}

/// How the handle is attached to the flange.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum MountKind {
    /// Welded to link7.
    Rigid,
    /// Held in a gripper: a revolute joint about the flange z axis (joint 7's axis) with a
    /// torsional spring and damper in series with a Coulomb slider ([`Mount::slip_torque`]).
    #[serde(alias = "grip")]
    Compliant,
}

/// Mount parameters.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Mount {
    /// Rigid or compliant.
    pub kind: MountKind,
    /// Torsional stiffness about the flange z axis (N m/rad), compliant mount only.
    pub stiffness: f64,
    /// Torsional damping (N m s/rad), compliant mount only.
    pub damping: f64,
    /// Slip torque (N m) of the grip, compliant mount only: the most the gripper's friction holds
    /// about the flange axis before the hammer turns in it. Absent: it never slips.
    #[serde(default)]
    pub slip_torque: Option<f64>,
}

/// The hammer (`configs/hammer.toml`).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HammerParams {
    /// The handle.
    pub handle: Handle,
    /// The head.
    pub head: Head,
    /// The mount.
    pub mount: Mount,
}

impl ConfigFile for HammerParams {
    const FILE: &'static str = "hammer.toml";

    /// Physical validity.
    fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        c.non_negative("handle.mass", self.handle.mass, "kg")?;
        c.positive("handle.length", self.handle.length, "m")?;
        c.positive("head.mass", self.head.mass, "kg")?;
        for (i, s) in self.head.size.iter().enumerate() {
            c.positive(&format!("head.size[{i}]"), *s, "m")?;
        }
        c.positive("head.face_crown_radius", self.head.face_crown_radius, "m")?;
        // Plausible ranges (docs/faults.md): the FR3 carries 3 kg; a typo such as 1e300 is
        // named here rather than found as a diverged strike.
        c.within("handle.mass", self.handle.mass, (0.0, 20.0), false, "kg")?;
        c.within("handle.length", self.handle.length, (0.0, 2.0), true, "m")?;
        c.within("head.mass", self.head.mass, (0.0, 20.0), true, "kg")?;
        for (i, s) in self.head.size.iter().enumerate() {
            c.within(&format!("head.size[{i}]"), *s, (0.0, 1.0), true, "m")?;
        }
        let r = self.head.face_crown_radius;
        if r > 0.5 * self.head.size[1].min(self.head.size[2]) + 1e-12
            || 2.0 * r > self.head.size[0] + 1e-12
        {
            return Err(c.fail(
                "head.face_crown_radius",
                format!(
                    "expected a cap that fits in the head box {:?} m, found radius {r} m",
                    self.head.size
                ),
            ));
        }
        if self.mount.kind == MountKind::Compliant {
            c.positive("mount.stiffness", self.mount.stiffness, "N m/rad")?;
            c.non_negative("mount.damping", self.mount.damping, "N m s/rad")?;
            c.within(
                "mount.stiffness",
                self.mount.stiffness,
                (0.0, 1e8),
                true,
                "N m/rad",
            )?;
            c.within(
                "mount.damping",
                self.mount.damping,
                (0.0, 1e6),
                false,
                "N m s/rad",
            )?;
            if let Some(t) = self.mount.slip_torque {
                c.positive("mount.slip_torque", t, "N m")?;
                c.within("mount.slip_torque", t, (0.0, 1e5), true, "N m")?;
            }
        }
        Ok(())
    }
}

impl HammerParams {
    /// Head center in the flange frame (m).
    pub fn head_center(&self) -> Vector3<f64> {
        Vector3::new(0.0, self.handle.length, 0.0)
    }

    /// Center of the striking face (the -x face of the head box) in the flange frame (m).
    pub fn face_center(&self) -> Vector3<f64> {
        self.head_center() - Vector3::new(0.5 * self.head.size[0], 0.0, 0.0)
    }

    /// Outward normal of the striking face in the flange frame.
    pub fn face_normal(&self) -> Vector3<f64> {
        -Vector3::x()
    }

    /// Center of the face's spherical cap in the flange frame (m).
    pub fn crown_center(&self) -> Vector3<f64> {
        self.face_center() + Vector3::new(self.head.face_crown_radius, 0.0, 0.0)
    }

    /// Mass properties of handle + head in the flange frame.
    pub fn inertial(&self) -> Inertial {
        let handle = Inertial::rod(
            self.handle.mass,
            self.handle.length,
            Vector3::y(),
            Vector3::new(0.0, 0.5 * self.handle.length, 0.0),
        );
        let head = Inertial::solid_box(
            self.head.mass,
            Vector3::from(self.head.size),
            self.head_center(),
        );
        handle.combined(&head)
    }
}
