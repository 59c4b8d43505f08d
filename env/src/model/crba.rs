//! Composite rigid body algorithm (Walker and Orin 1982; Featherstone 2008, ch. 6): the joint-space
//! mass matrix `M(q)`, for the serial chain, with spatial quantities in world coordinates.
//!
//! Spatial motion `V = [w; v_O]` (angular velocity, velocity of the body point at the world
//! origin); joint `i`'s motion subspace is `S_i = [a_i; b_i]`, `b_i = o_i x a_i` (world axis
//! `a_i` through `o_i`). A body's spatial inertia about the world origin,
//! `I_O = [J_O, [h]x; [h]x^T, m 1]`, is held as its mass `m`, first moment `h = m c` and
//! rotational inertia about the origin `J_O = I_c - m [c]x [c]x` (world axes; `c` the centre of
//! mass). The composite `I^c_j` of bodies `j..N` sums those three; its force on joint `j`'s
//! motion is `F_j = I^c_j S_j = [J_O a_j + h x b_j; a_j x h + m b_j]` and
//! `M_ij = S_i^T F_max(i,j)`.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::kinematics::Kinematics;
use super::{DOF, Inertial, JointMat, JointVec, Pose, RobotModel};

/// The joint-space mass matrix `M(q)` (kg m^2), symmetric positive definite.
pub fn mass_matrix(model: &RobotModel, q: &JointVec) -> JointMat {
    mass_matrix_at(model, &Kinematics::new(model, q))
}

/// [`mass_matrix`] at the configuration whose kinematics `k` are already computed.
pub fn mass_matrix_at(model: &RobotModel, k: &Kinematics) -> JointMat {
    let origins: [Vector3<f64>; DOF] = std::array::from_fn(|i| k.links[i].translation.vector);
    chain_mass_matrix(&k.links, &k.axes, &origins, &model.links)
}

/// A body's (or a composite's) spatial inertia about the world origin: mass (kg), first moment
/// `m c` (kg m) and rotational inertia about the origin (kg m^2), world axes.
#[derive(Clone, Copy)]
struct OriginInertia {
    mass: f64,
    moment: Vector3<f64>,
    rotational: Matrix3<f64>,
}

impl OriginInertia {
    /// `body` (in its own frame) at the world pose `pose`.
    fn of(body: &Inertial, pose: &Pose) -> Self {
        let r = pose.rotation.matrix();
        let c = pose.transform_point(&body.com.into()).coords;
        let m = body.mass;
        let cx = c.cross_matrix();
        Self {
            mass: m,
            moment: c * m,
            rotational: r * body.inertia * r.transpose() - cx * cx * m,
        }
    }

    fn add(&mut self, other: &Self) {
        self.mass += other.mass;
        self.moment += other.moment;
        self.rotational += other.rotational;
    }

    /// The spatial force `I_O [a; b]` as (moment about the origin, force).
    fn force(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.rotational * a + self.moment.cross(b),
            a.cross(&self.moment) + b * self.mass,
        )
    }
}

/// The mass matrix of a serial chain of `N` revolute joints (kg m^2): joint `i` turns body `i`
/// and everything after it about the world axis `axes[i]` through `origins[i]` (m); body `i`
/// (`bodies[i]`, in its own frame) sits at the world pose `poses[i]`. Two joints may share an
/// axis (the gripped hammer's grip turns about joint 7's).
pub(crate) fn chain_mass_matrix<const N: usize>(
    poses: &[Pose; N],
    axes: &[Vector3<f64>; N],
    origins: &[Vector3<f64>; N],
    bodies: &[Inertial; N],
) -> SMatrix<f64, N, N> {
    let b: [Vector3<f64>; N] = std::array::from_fn(|i| origins[i].cross(&axes[i]));
    let mut composite: [OriginInertia; N] =
        std::array::from_fn(|i| OriginInertia::of(&bodies[i], &poses[i]));
    for i in (0..N - 1).rev() {
        let child = composite[i + 1];
        composite[i].add(&child);
    }
    let mut mm = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let (n, f) = composite[j].force(&axes[j], &b[j]);
        for i in 0..=j {
            let v = axes[i].dot(&n) + b[i].dot(&f);
            mm[(i, j)] = v;
            mm[(j, i)] = v;
        }
    }
    mm
}
