//! nalgebra <-> rapier (glam) conversions and mass properties.

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::MassProperties;

use crate::model::Inertial;

/// nalgebra vector to rapier vector.
pub fn vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// rapier vector to nalgebra vector.
pub fn na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra unit quaternion to rapier rotation.
pub fn rot(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// nalgebra isometry to rapier pose.
pub fn pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(vec(&iso.translation.vector), rot(&iso.rotation))
}

/// rapier pose to nalgebra isometry.
pub fn iso(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    Isometry3::from_parts(
        nalgebra::Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

/// Rapier mass properties (COM, mass, principal moments and frame) of a body.
pub fn mass_properties(b: &Inertial) -> MassProperties {
    let eig = b.inertia.symmetric_eigen();
    let mut axes: Matrix3<f64> = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    let frame = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
    MassProperties::with_principal_inertia_frame(
        vec(&b.com),
        b.mass,
        vec(&eig.eigenvalues),
        rot(&frame),
    )
}
