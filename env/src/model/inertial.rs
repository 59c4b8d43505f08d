//! Rigid-body inertial parameters: mass, center of mass, rotational inertia about the COM.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::Pose;

use crate::config::Check;
use crate::error::Result;

/// Mass properties of one rigid body, in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Mass (kg).
    pub mass: f64,
    /// Center of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the COM, body-frame axes (kg m^2).
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    /// No mass.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// A solid box of `mass` and full side lengths `size` centered at `center` (axes aligned).
    pub fn solid_box(mass: f64, size: Vector3<f64>, center: Vector3<f64>) -> Self {
        let (x2, y2, z2) = (size.x * size.x, size.y * size.y, size.z * size.z);
        let inertia =
            Matrix3::from_diagonal(&Vector3::new(y2 + z2, x2 + z2, x2 + y2)) * (mass / 12.0);
        Self {
            mass,
            com: center,
            inertia,
        }
    }

    /// A thin rod of `mass` and `length` along the unit `axis`, centered at `center`.
    pub fn rod(mass: f64, length: f64, axis: Vector3<f64>, center: Vector3<f64>) -> Self {
        let i = mass * length * length / 12.0;
        let inertia = (Matrix3::identity() - axis * axis.transpose()) * i;
        Self {
            mass,
            com: center,
            inertia,
        }
    }

    /// The same body expressed in a parent frame in which this body's frame has pose `pose`.
    pub fn transformed(&self, pose: &Pose) -> Self {
        let r = pose.rotation;
        Self {
            mass: self.mass,
            com: pose.transform_point(&self.com.into()).coords,
            inertia: r.matrix() * self.inertia * r.matrix().transpose(),
        }
    }

    /// Two bodies in the same frame, combined into one (parallel-axis theorem).
    pub fn combined(&self, other: &Inertial) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &Inertial| {
            let d = b.com - com;
            b.inertia + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.mass
        };
        Self {
            mass,
            com,
            inertia: shift(self) + shift(other),
        }
    }

    /// Physical validity: positive mass, finite COM, symmetric positive-definite inertia that
    /// satisfies the triangle inequality of principal moments.
    pub fn validate(&self, file: &Path, key: &str) -> Result<()> {
        let check = Check { file };
        check.positive(&format!("{key}.mass"), self.mass, "kg")?;
        // Plausible range (docs/faults.md): an FR3 link weighs a few kg.
        check.within(&format!("{key}.mass"), self.mass, (0.0, 1e3), true, "kg")?;
        check.finite(&format!("{key}.com"), self.com.as_slice())?;
        check.finite(&format!("{key}.inertia"), self.inertia.as_slice())?;
        let eig = self.inertia.symmetric_eigen().eigenvalues;
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        if eig.iter().any(|&e| e <= 0.0) {
            return Err(check.fail(
                &format!("{key}.inertia"),
                format!("expected a symmetric positive-definite tensor (kg m^2), found principal moments {a:.3e}, {b:.3e}, {c:.3e}"),
            ));
        }
        let tol = 1e-12 * (a + b + c);
        if a + b < c - tol || a + c < b - tol || b + c < a - tol {
            return Err(check.fail(
                &format!("{key}.inertia"),
                format!(
                    "principal moments {a:.3e}, {b:.3e}, {c:.3e} violate the triangle inequality"
                ),
            ));
        }
        Ok(())
    }
}
