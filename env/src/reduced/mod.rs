//! The rigid-mount world in reduced coordinates: the arm integrated by its own model (CRBA + RNEA),
//! the load-cell plate by the exact flow of its linear spring-damper, and the head-plate contact
//! by speculative impulses. It is the default integrator of [`crate::sim::Sim`]; the rapier
//! [`crate::world::World`] is the reference it is tested against (`env/tests/reduced.rs`). A
//! hammer held in the gripper runs on [`GripWorld`] (`grip.rs`), the same world with the grip as
//! an eighth coordinate; both implement [`ReducedDynamics`], which the simulator steps.
//!
//! Why it is exact enough, and cheap: with a rigid mount the hammer is part of link 7, the head's
//! striking face is a sphere (the crown) and the plate a plane moving along its normal `n`, so the
//! system is the 7-joint arm, one plate coordinate `x` and one frictionless unilateral contact
//! (the rapier world uses friction 0 as well), active while the crown is over the plate's face.
//! Its gap is
//!
//! `phi(q, x) = n . (c(q) - s0 - n x) - r`
//!
//! (`c` the crown center on the flange, `s0` the plate surface at `x = 0`, `r` the crown radius),
//! and its normal Jacobian is `J_n = n^T J_c(q)` on the arm, `-1` on the plate (the normal
//! velocity of the contact point equals that of the crown center for a sphere).
//!
//! Integrators (per physics step of length `dt`, joint torque `tau_J` held over it):
//! - **flight** (coarse ticks, no contact possible): classical RK4 on `M qdd = tau_J - C qd - g`;
//! - **impulse** (fine and resting-contact steps): semi-implicit Euler of arm and plate (the
//!   plate spring explicit on short steps, `omega dt < 1`, backward Euler on longer ones), with the contact impulse `Lambda >= 0` that keeps the gap at the step's end
//!   non-negative (`W Lambda = max(0, -phi/dt - u_free)`, with the Delassus scalar
//!   `W = J_n M^-1 J_n^T + 1/m_p`), as in speculative contact: a perfectly inelastic,
//!   frictionless impact resolved at the step. While head and plate touch they move as one body
//!   on the spring; a plate that does not touch the head follows its exact flow instead.
//!
//! The plate's flow `exp(A dt)` of `m_p y'' + d y' + k y = 0` (`y = x - x_rest`, gravity in the
//! rest offset) is exact at any step, so a ringing plate never limits the coarse step.

mod grip;

pub use grip::{GripModel, GripScheme, GripTerms, GripWorld};

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::hammer::HammerParams;
use crate::loadcell::LoadCellParams;
use crate::model::{DynamicsTerms, JointVec, Kinematics, RobotModel, SpdFactor};
use crate::world::ContactProbe;

/// The exact flow over one step of the plate's spring-damper, `(y, y')(t + dt) = Phi (y, y')(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateFlow {
    phi: Matrix2<f64>,
}

impl PlateFlow {
    /// The flow of `m y'' + d y' + k y = 0` over `dt` (s): `exp(A dt)`, `A = [0 1; -k/m -d/m]`,
    /// by scaling and squaring of its Taylor series (accurate to round-off for any damping).
    pub fn new(stiffness: f64, damping: f64, mass: f64, dt: f64) -> Self {
        let a = Matrix2::new(0.0, 1.0, -stiffness / mass, -damping / mass) * dt;
        let norm = a.abs().row_sum().max();
        let squarings = if norm > 0.5 {
            (norm / 0.5).log2().ceil() as u32
        } else {
            0
        };
        let a = a / f64::from(2u32.pow(squarings));
        let mut term = Matrix2::identity();
        let mut phi = Matrix2::identity();
        for k in 1..=16 {
            term = term * a / f64::from(k);
            phi += term;
        }
        for _ in 0..squarings {
            phi = phi * phi;
        }
        Self { phi }
    }

    /// Advances `(y, y')` (m, m/s) by one step.
    pub fn apply(&self, y: f64, v: f64) -> (f64, f64) {
        let s = self.phi * Vector2::new(y, v);
        (s.x, s.y)
    }
}

/// One classical Runge-Kutta step (RK4) of the arm's rigid-body dynamics
/// `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))` with `tau` (N m) held over the step of `dt` (s).
/// `None` if the mass matrix lost positive definiteness.
pub fn rk4_arm(
    model: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    tau: &JointVec,
    dt: f64,
) -> Option<(JointVec, JointVec)> {
    let f = |q: &JointVec, qd: &JointVec| crate::model::forward_dynamics(model, q, qd, tau);
    let a1 = f(q, qd)?;
    let (q2, v2) = (q + qd * (0.5 * dt), qd + a1 * (0.5 * dt));
    let a2 = f(&q2, &v2)?;
    let (q3, v3) = (q + v2 * (0.5 * dt), qd + a2 * (0.5 * dt));
    let a3 = f(&q3, &v3)?;
    let (q4, v4) = (q + v3 * dt, qd + a3 * dt);
    let a4 = f(&q4, &v4)?;
    let q_next = q + (qd + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
    let qd_next = qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
    Some((q_next, qd_next))
}

/// The plate's free velocity over a step and its apparent mass ([`ContactGeometry::plate_free`]).
#[derive(Clone, Copy, Debug)]
pub struct PlateFree {
    /// Velocity along the normal after the step without contact (m/s).
    pub v: f64,
    /// Apparent mass for the contact impulse (kg).
    pub mass: f64,
}

/// The constant geometry and parameters of the contact: crown, plate, spring.
#[derive(Clone, Copy, Debug)]
pub struct ContactGeometry {
    /// Crown center in the flange frame (m).
    pub crown_flange: Vector3<f64>,
    /// Crown radius (m).
    pub radius: f64,
    /// World position of the plate surface at `x = 0` (m).
    pub surface: Vector3<f64>,
    /// Outward plate normal, world (unit).
    pub normal: Vector3<f64>,
    /// The plate's in-plane axes, world (unit; the surface frame's x and y).
    pub tangents: [Vector3<f64>; 2],
    /// Half side lengths of the plate's top face along `tangents` (m).
    pub half_extent: [f64; 2],
    /// Plate thickness (m): a crown deeper than this below the surface is past the plate.
    pub thickness: f64,
    /// Plate mass (kg).
    pub plate_mass: f64,
    /// Spring stiffness (N/m) and damping (N s/m).
    pub stiffness: f64,
    /// Spring damping (N s/m).
    pub damping: f64,
    /// Plate coordinate at rest under gravity (m, along the normal).
    pub x_rest: f64,
}

impl ContactGeometry {
    /// The geometry of `hammer` on `cell` under gravity `g` (m/s^2, world).
    pub fn new(hammer: &HammerParams, cell: &LoadCellParams, g: &Vector3<f64>) -> Self {
        let pose = cell.surface_pose();
        let normal = pose.rotation * Vector3::z();
        Self {
            crown_flange: hammer.crown_center(),
            radius: hammer.head.face_crown_radius,
            surface: pose.translation.vector,
            normal,
            tangents: [pose.rotation * Vector3::x(), pose.rotation * Vector3::y()],
            half_extent: [0.5 * cell.plate.size[0], 0.5 * cell.plate.size[1]],
            thickness: cell.plate.size[2],
            plate_mass: cell.plate.mass,
            stiffness: cell.spring.stiffness,
            damping: cell.spring.damping,
            x_rest: cell.plate.mass * g.dot(&normal) / cell.spring.stiffness,
        }
    }

    /// The plate's flow over `dt` (s).
    pub fn flow(&self, dt: f64) -> PlateFlow {
        PlateFlow::new(self.stiffness, self.damping, self.plate_mass, dt)
    }

    /// Load-cell reading (N) at plate coordinate `x` (m) and velocity `v` (m/s): the tared
    /// spring force, positive in compression.
    pub fn reading(&self, x: f64, v: f64) -> f64 {
        -(self.stiffness * (x - self.x_rest) + self.damping * v)
    }

    /// The plate's velocity after a step of `dt` (s) under its spring alone, and its apparent
    /// mass for the contact impulse (as one body with the head while they touch: the impulse
    /// shares it with the arm). Explicit on short steps (`omega dt < 1`: the ringing resolved, no
    /// numerical damping), backward Euler on long ones (stable at rest), which divides the plate's
    /// response by `D = 1 + d dt / m + k dt^2 / m` (the impulse's too: the spring reacts within
    /// the step): a plate of apparent mass `m D`.
    pub fn plate_free(&self, x: f64, v: f64, dt: f64) -> PlateFree {
        let (k, d, m) = (self.stiffness, self.damping, self.plate_mass);
        let y = x - self.x_rest;
        if (k / m).sqrt() * dt < 1.0 {
            PlateFree {
                v: v - (k * y + d * v) / m * dt,
                mass: m,
            }
        } else {
            let big_d = 1.0 + d / m * dt + k / m * dt * dt;
            PlateFree {
                v: (v - k * y / m * dt) / big_d,
                mass: m * big_d,
            }
        }
    }

    /// The plate `(x, v)` at the end of a step of `dt` (s) that began at `(x, v)`: under the
    /// contact impulse `impulse` (N s), semi-implicit Euler of head and plate together from
    /// `free`; without one, the plate's exact `flow`.
    pub fn plate_end(
        &self,
        flow: &PlateFlow,
        (x, v): (f64, f64),
        free: PlateFree,
        impulse: f64,
        dt: f64,
    ) -> (f64, f64) {
        if impulse > 0.0 {
            let v1 = free.v - impulse / free.mass;
            (x + v1 * dt, v1)
        } else {
            let (y, v1) = flow.apply(x - self.x_rest, v);
            (y + self.x_rest, v1)
        }
    }

    /// Signed gap (m) from the crown centered at `crown` (m, world) to the plate surface at plate
    /// coordinate `x` (m), along the normal; `+inf` where the crown is not over the plate's face
    /// or already past its thickness (no contact possible).
    pub fn gap(&self, crown: &Vector3<f64>, x: f64) -> f64 {
        let d = crown - self.surface - self.normal * x;
        let over = (0..2).all(|i| d.dot(&self.tangents[i]).abs() <= self.half_extent[i]);
        let gap = d.dot(&self.normal) - self.radius;
        if over && gap > -self.thickness {
            gap
        } else {
            f64::INFINITY
        }
    }
}

/// The arm's dynamics and contact kinematics at one state, held over a few short impulse steps
/// (`stepping.terms_dt`): over 125 us the joints move by about 0.2 mrad, which changes `M(q)` and
/// `J_n` by ~1e-4 relative; the crown's position is carried to first order, `c(q0) + J_c (q - q0)`
/// (error ~1e-8 m against ~1e-4 m of spring travel). The velocities in `C(q, qd) qd` are those
/// of the evaluation.
pub struct ContactTerms {
    /// Joint positions of the evaluation (rad).
    pub q: JointVec,
    /// `M(q) = L L^T`.
    pub mass: SpdFactor<7>,
    /// `C(q, qd) qd + g(q)` (N m).
    pub bias: JointVec,
    /// Crown center (m, world).
    pub crown: Vector3<f64>,
    /// Its 3x7 translational Jacobian (m/rad).
    pub crown_jacobian: nalgebra::SMatrix<f64, 3, 7>,
    /// The contact's normal row `J_n = n^T J_c` (m/rad).
    pub jn: JointVec,
    /// `M^-1 J_n^T` (rad/(N s)).
    pub minv_jn: JointVec,
    /// `J_n M^-1 J_n^T` (1/kg).
    pub w_arm: f64,
}

impl ContactTerms {
    /// The terms at `state`; `None` if the mass matrix is not positive definite.
    pub fn new(model: &RobotModel, g: &ContactGeometry, state: &ReducedWorld) -> Option<Self> {
        let terms = DynamicsTerms::new(model, &state.q, &state.qd)?;
        let kin = &terms.kinematics;
        let crown = kin.flange.transform_point(&g.crown_flange.into()).coords;
        let crown_jacobian: nalgebra::SMatrix<f64, 3, 7> =
            kin.point_jacobian(&crown).fixed_rows::<3>(0).into_owned();
        let jn = crown_jacobian.tr_mul(&g.normal);
        let minv_jn = terms.mass.solve(&jn);
        Some(Self {
            q: state.q,
            w_arm: jn.dot(&minv_jn),
            mass: terms.mass,
            bias: terms.bias,
            crown,
            crown_jacobian,
            jn,
            minv_jn,
        })
    }
}

/// The state: arm joints and plate coordinate.
#[derive(Clone, Copy, Debug)]
pub struct ReducedWorld {
    /// Joint positions (rad).
    pub q: JointVec,
    /// Joint velocities (rad/s).
    pub qd: JointVec,
    /// Plate coordinate along the normal (m; 0 = unloaded spring, `x_rest` at rest).
    pub x: f64,
    /// Plate velocity along the normal (m/s).
    pub v: f64,
}

impl ReducedWorld {
    /// The arm at (`q`, `qd`), the plate at rest.
    pub fn new(geometry: &ContactGeometry, q: &JointVec, qd: &JointVec) -> Self {
        Self {
            q: *q,
            qd: *qd,
            x: geometry.x_rest,
            v: 0.0,
        }
    }

    /// Load-cell reading (N): the tared spring force, positive in compression.
    pub fn loadcell_force(&self, g: &ContactGeometry) -> f64 {
        g.reading(self.x, self.v)
    }

    /// Crown center (m, world) and the normal row `J_n = n^T J_c` of the contact (m/rad).
    fn contact_row(&self, kin: &Kinematics, g: &ContactGeometry) -> (Vector3<f64>, JointVec) {
        let crown = kin.flange.transform_point(&g.crown_flange.into()).coords;
        let jac = kin.point_jacobian(&crown);
        let jn = jac.fixed_rows::<3>(0).tr_mul(&g.normal);
        (crown, jn)
    }

    /// Gap, closing speed and plate speed (the adaptive stepping's probe).
    pub fn probe(&self, model: &RobotModel, g: &ContactGeometry) -> ContactProbe {
        let kin = Kinematics::new(model, &self.q);
        let (crown, jn) = self.contact_row(&kin, g);
        ContactProbe {
            gap: g.gap(&crown, self.x),
            closing_speed: -(jn.dot(&self.qd) - self.v),
            plate_speed: self.v,
        }
    }

    /// One flight step (no contact): RK4 of the arm under `tau` (N m, held), the plate's exact
    /// flow. `None` if the mass matrix lost positive definiteness.
    pub fn step_flight(
        &mut self,
        model: &RobotModel,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> Option<()> {
        (self.q, self.qd) = rk4_arm(model, &self.q, &self.qd, tau, dt)?;
        let (y, v) = flow.apply(self.x - g.x_rest, self.v);
        (self.x, self.v) = (y + g.x_rest, v);
        Some(())
    }

    /// One impulse step with the dynamics evaluated now (see [`ReducedWorld::step_impulse_held`]).
    /// `None` if the mass matrix lost positive definiteness.
    pub fn step_impulse(
        &mut self,
        model: &RobotModel,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> Option<f64> {
        let terms = ContactTerms::new(model, g, self)?;
        Some(self.step_impulse_held(&terms, g, flow, tau, dt))
    }

    /// One impulse step: semi-implicit Euler of the arm under `tau` (N m, held), the plate's exact
    /// flow, and the speculative contact impulse (N s, returned) that closes the step with a
    /// non-negative gap. The arm's dynamics and contact Jacobian are `terms`, evaluated at most a
    /// few steps ago ([`ContactTerms`]).
    pub fn step_impulse_held(
        &mut self,
        terms: &ContactTerms,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> f64 {
        let qd_free = self.qd + terms.mass.solve(&(tau - terms.bias)) * dt;
        let plate = g.plate_free(self.x, self.v, dt);
        let crown = terms.crown + terms.crown_jacobian * (self.q - terms.q);
        let gap = g.gap(&crown, self.x);
        // Normal separation speed over the step without contact (m/s; < 0 closing).
        let u_free = terms.jn.dot(&qd_free) - plate.v;
        let delassus = terms.w_arm + 1.0 / plate.mass;
        let impulse = if gap.is_finite() {
            ((-gap / dt - u_free) / delassus).max(0.0)
        } else {
            0.0
        };
        self.qd = qd_free + terms.minv_jn * impulse;
        (self.x, self.v) = g.plate_end(flow, (self.x, self.v), plate, impulse, dt);
        self.q += self.qd * dt;
        impulse
    }

    /// Whether every state value is finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.qd.iter()).all(|v| v.is_finite())
            && self.x.is_finite()
            && self.v.is_finite()
    }
}

/// What the simulator's adaptive stepping needs of a reduced-coordinate world: a flight step
/// (no contact), the dynamics held over short steps, an impulse step on them, and the probes.
/// Implemented by the rigid-mount [`ReducedWorld`] and the gripped [`GripWorld`].
pub trait ReducedDynamics: Copy {
    /// The constant model the world is integrated on.
    type Model;
    /// The dynamics held over a few short steps.
    type Terms;
    /// Flight steps per coarse step (`stepping.coarse_dt`): what the integrator's order needs.
    const FLIGHT_SUBSTEPS: u32;
    /// Whether the flight after a contact takes `stepping.ring_substeps` (the gripped hammer's
    /// ringing, [`crate::sim_params::Stepping::ring_substeps`]); the rigid hammer's RK4 flight
    /// needs none.
    const RINGS: bool;
    /// The held terms for steps of `dt` (s); `None` if the mass matrix is not positive definite.
    fn terms(&self, model: &Self::Model, g: &ContactGeometry, dt: f64) -> Option<Self::Terms>;
    /// One flight step of `dt` (s) under the joint torques `tau` (N m); `None` as [`Self::terms`].
    fn flight(
        &mut self,
        model: &Self::Model,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> Option<()>;
    /// One impulse step of `dt` (s) on `terms` (for that `dt`); returns the impulse (N s).
    fn impulse(
        &mut self,
        terms: &Self::Terms,
        model: &Self::Model,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> f64;
    /// Gap, closing speed and plate speed (the adaptive stepping's probe).
    fn probe(&self, model: &Self::Model, g: &ContactGeometry) -> ContactProbe;
    /// Joint positions (rad) and velocities (rad/s) of the arm.
    fn arm(&self) -> (JointVec, JointVec);
    /// Plate coordinate (m) and velocity (m/s) along the normal.
    fn plate(&self) -> (f64, f64);
    /// Whether the crown is below the plate surface (a flight step went too far).
    fn below_plate(&self, model: &Self::Model, g: &ContactGeometry) -> bool {
        self.probe(model, g).gap < 0.0
    }
    /// Load-cell reading (N).
    fn force(&self, g: &ContactGeometry) -> f64 {
        let (x, v) = self.plate();
        g.reading(x, v)
    }
}

impl ReducedDynamics for ReducedWorld {
    type Model = RobotModel;
    type Terms = ContactTerms;
    const FLIGHT_SUBSTEPS: u32 = 1;
    const RINGS: bool = false;
    fn terms(&self, model: &RobotModel, g: &ContactGeometry, _dt: f64) -> Option<ContactTerms> {
        ContactTerms::new(model, g, self)
    }
    fn flight(
        &mut self,
        model: &RobotModel,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> Option<()> {
        self.step_flight(model, g, flow, tau, dt)
    }
    fn impulse(
        &mut self,
        terms: &ContactTerms,
        _model: &RobotModel,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> f64 {
        self.step_impulse_held(terms, g, flow, tau, dt)
    }
    fn probe(&self, model: &RobotModel, g: &ContactGeometry) -> ContactProbe {
        ReducedWorld::probe(self, model, g)
    }
    fn arm(&self) -> (JointVec, JointVec) {
        (self.q, self.qd)
    }
    fn plate(&self) -> (f64, f64) {
        (self.x, self.v)
    }
}

impl ReducedDynamics for GripWorld {
    type Model = GripModel;
    type Terms = GripTerms;
    const FLIGHT_SUBSTEPS: u32 = grip::FLIGHT_SUBSTEPS;
    const RINGS: bool = true;
    fn terms(&self, model: &GripModel, g: &ContactGeometry, dt: f64) -> Option<GripTerms> {
        GripTerms::new(model, g, self, dt, GripScheme::BackwardEuler)
    }
    /// The dynamics evaluated now, no contact; the plate's exact flow.
    fn flight(
        &mut self,
        model: &GripModel,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        dt: f64,
    ) -> Option<()> {
        let terms = GripTerms::new(model, g, self, dt, model.flight_scheme)?;
        self.step(&terms, model, g, flow, tau, false);
        let (y, v) = flow.apply(self.x - g.x_rest, self.v);
        (self.x, self.v) = (y + g.x_rest, v);
        Some(())
    }
    /// `terms` carry their own step length.
    fn impulse(
        &mut self,
        terms: &GripTerms,
        model: &GripModel,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau: &JointVec,
        _dt: f64,
    ) -> f64 {
        self.step(terms, model, g, flow, tau, true)
    }
    fn probe(&self, model: &GripModel, g: &ContactGeometry) -> ContactProbe {
        GripWorld::probe(self, model, g)
    }
    fn arm(&self) -> (JointVec, JointVec) {
        (self.q, self.qd)
    }
    fn plate(&self) -> (f64, f64) {
        (self.x, self.v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flow matches the closed-form underdamped solution and has the right determinant.
    #[test]
    fn plate_flow_is_the_exact_solution() {
        let (k, d, m): (f64, f64, f64) = (1.0e7, 15.0, 0.3);
        let w0 = (k / m).sqrt();
        let zeta = d / (2.0 * (k * m).sqrt());
        let wd = w0 * (1.0 - zeta * zeta).sqrt();
        for dt in [5.0e-5, 2.5e-4, 1.0e-3, 3.7e-3] {
            let flow = PlateFlow::new(k, d, m, dt);
            let (y, v) = flow.apply(1.0e-4, 0.0);
            let decay = (-zeta * w0 * dt).exp();
            let y_exact = 1.0e-4 * decay * ((wd * dt).cos() + zeta * w0 / wd * (wd * dt).sin());
            let v_exact = -1.0e-4 * decay * w0 * w0 / wd * (wd * dt).sin();
            assert!((y - y_exact).abs() < 1e-12, "dt {dt}: y {y} vs {y_exact}");
            assert!(
                (v - v_exact).abs() < 1e-12 * w0,
                "dt {dt}: v {v} vs {v_exact}"
            );
            // det exp(A dt) = exp(tr(A) dt) = exp(-d/m dt).
            let det = flow.phi.determinant();
            assert!((det - (-d / m * dt).exp()).abs() < 1e-10, "det {det}");
        }
    }

    /// Without damping the flow conserves the spring-mass energy over many steps.
    #[test]
    fn undamped_plate_flow_conserves_energy() {
        let (k, m) = (1.0e7, 0.3);
        let flow = PlateFlow::new(k, 0.0, m, 1.0e-3);
        let (mut y, mut v) = (1.0e-4, 0.3);
        let e0 = 0.5 * k * y * y + 0.5 * m * v * v;
        for _ in 0..10_000 {
            (y, v) = flow.apply(y, v);
        }
        let e = 0.5 * k * y * y + 0.5 * m * v * v;
        // Round-off only: about 1e-11 per step.
        assert!((e / e0 - 1.0).abs() < 1e-6, "energy drift {}", e / e0 - 1.0);
    }
}
