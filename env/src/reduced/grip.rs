//! The gripped hammer in reduced coordinates: the arm's seven joints plus the **grip angle**
//! `phi`, the hammer's rotation in the gripper about the flange z axis (which is joint 7's axis),
//! with a torsional spring `k_g`, a damper `d_g` and a Coulomb slip torque `T_s`
//! (`configs/hammer.toml`, `[mount]`; `docs/calibration.md`, "The grip as its own
//! coordinate").
//!
//! # Coordinates and dynamics
//!
//! `x = (q_1..q_7, phi)`. Link 7 (and what is bolted to it) sits at `q`; the hammer sits where a
//! hammer rigidly on link 7 would sit at `q' = q + e_7 phi`, because the grip axis is joint 7's
//! axis. With `S = [I_7 | e_7]` (so that `qd' = S xd`) the kinetic and potential energies split
//! into the bare arm at `q` and the hammer at `q'`, and Lagrange's equations give
//!
//! `M(x) = P^T M_arm(q) P + S^T M_h(q') S`, `h(x, xd) = P^T h_arm(q, qd) + S^T h_h(q', qd')`
//!
//! (`P = [I_7 | 0]`; `M_h`, `h_h` the mass matrix and `C qd + g` of a model whose only body is the
//! hammer on link 7), `M xdd + h = (tau_J, -tau_g)`. The grip torque on the hammer side is
//! `tau_g = k_g e + d_g (phid - sd)` of its elastic deflection `e = phi - s`, where `s` is how far
//! the hammer has slipped in the gripper: a Kelvin-Voigt element in series with a Coulomb slider,
//! `|tau_g| <= T_s`, `sd = 0` while it holds (as in `docs/research/grip_slip_1dof.md`).
//!
//! # Why an implicit step
//!
//! Link 7 is light about its own axis (6e-5 kg m^2, franka_description): between the torque
//! sensor's spring (about 1e4 N m/rad) and the grip it rings at over 1e4 rad/s, beyond any
//! explicit step of 1 ms or 250 us. Every step here is therefore **linearly implicit Euler** in
//! the springs that act on the coordinates: the joint torque sensors (`tau_J` from the gear step,
//! taken with the link at the step's start, corrected by `-(k_i dt + d_i) (qd_i+ - qd_i)` for the
//! link's own motion over the step, the link side of backward Euler) and the grip:
//!
//! `(M + dt C) (xd+ - xd) = dt (f - h) + J_n^T Lambda`, `C = diag(k_i dt + d_i, k_g dt + d_g)`,
//!
//! with the same speculative contact impulse `Lambda` as the rigid-mount world. The step is
//! unconditionally stable in those springs and cheaper than the rigid world's RK4 flight step (one
//! evaluation of `M` and `h` instead of four).
//!
//! The grip's own element is integrated by [`GripScheme`]: backward Euler in the contact steps
//! (25-250 us, where the impulse must see the end-of-step rate), the trapezoidal rule in flight.
//! Backward Euler damps the grip's slow mode (the hammer swinging on the grip against the arm,
//! about 100 rad/s) by a ratio of `omega dt / 2`, 0.025 at 0.5 ms: as much as the fitted grip's
//! own damping, which made joint 7's peaks converge only as the step. The trapezoid has no
//! numerical damping there, and the sensor springs stay backward Euler (link 7 rings between them
//! and the grip at over 1e4 rad/s, where only the quasi-static part matters). The flight takes
//! [`FLIGHT_SUBSTEPS`] steps per coarse step, and `stepping.ring_substeps` while an impact still
//! rings (`crate::sim_params::Stepping::ring_substeps`). Convergence as the steps shrink is
//! tested (`env/tests/calibration.rs`, `env/tests/strike.rs`). A slipping step is solved again
//! with the grip torque at `T_s` and the slip advanced by the elastic element's own
//! backward-Euler step.

use nalgebra::{SMatrix, SVector, Translation3, Vector3};

use super::{ContactGeometry, PlateFlow};
use crate::gearbox::GearboxSet;
use crate::hammer::HammerParams;
use crate::model::{
    DOF, Inertial, JointVec, Kinematics, Pose, RobotModel, SpdFactor, axis_rotation,
    chain_mass_matrix, chain_rnea,
};
use crate::world::ContactProbe;

/// Flight steps per coarse step in the swing: the arm's step is first order, and at the 1 ms
/// coarse step the swing's joint-4 peak of `hammer simulate` moves by 1.6 % when the step is
/// halved; two steps of 0.5 ms (still half the dynamics evaluations of the rigid world's RK4
/// step) bring that under 1 %. After an impact the flight takes `stepping.ring_substeps`.
pub const FLIGHT_SUBSTEPS: u32 = 2;

/// A vector over the eight coordinates `(q_1..q_7, phi)`.
pub type GripVec = SVector<f64, 8>;
/// A matrix over the eight coordinates.
pub type GripMat = SMatrix<f64, 8, 8>;

/// How a step integrates the grip's spring and damper (the sensor springs are always backward
/// Euler: they ring far above any step, and only their quasi-static part matters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripScheme {
    /// Backward Euler: L-stable, first order. The contact steps (25-250 us, where the impulse
    /// must see the grip's end-of-step velocity) use it.
    BackwardEuler,
    /// The trapezoidal rule: the grip torque averaged over the step, `phi` advanced by the mean
    /// rate. Free of numerical damping in the grip's own (slow) mode, which backward Euler damps
    /// by `omega dt / 2` (at 0.5 ms about 0.025, as much as the grip's own damping ratio of
    /// 0.03-0.045 in the fits). The flight steps use it.
    Trapezoidal,
}

/// The constant part of the gripped world: the bare arm, the hammer as the only body of a second
/// model, the grip, and the joints' torque-sensor springs (for the implicit link-side step).
#[derive(Clone, Debug)]
pub struct GripModel {
    /// The FR3 without the hammer.
    pub arm: RobotModel,
    /// A model whose links are massless but link 7, which carries the hammer rigidly.
    pub hammer: RobotModel,
    /// The hammer's inertial in link 7's frame at `phi = 0`.
    pub hammer_body: Inertial,
    /// Grip stiffness `k_g` (N m/rad).
    pub stiffness: f64,
    /// Grip damping `d_g` (N m s/rad).
    pub damping: f64,
    /// Slip torque `T_s` (N m); `+inf`: the hammer never slips.
    pub slip_torque: f64,
    /// Torque-sensor stiffness of each joint (N m/rad; 0 for a rigid transmission).
    pub sensor_stiffness: JointVec,
    /// Torque-sensor damping of each joint (N m s/rad; 0 for a rigid transmission).
    pub sensor_damping: JointVec,
    /// The crown's center in the flange frame (m).
    pub crown_flange: Vector3<f64>,
    /// How the flight steps integrate the grip (`sim.toml`'s `stepping.grip_flight`; the
    /// contact steps are always backward Euler).
    pub flight_scheme: GripScheme,
}

impl GripModel {
    /// The gripped `hammer` on `robot` with the transmissions `gears`.
    pub fn new(robot: &RobotModel, hammer: &HammerParams, gears: &GearboxSet) -> Self {
        let mut only = robot.clone();
        for l in &mut only.links {
            *l = Inertial::zero();
        }
        let only = only.with_payload(&hammer.inertial());
        let (k, d) = gears.sensor_springs();
        Self {
            arm: robot.clone(),
            hammer_body: only.links[DOF - 1],
            hammer: only,
            stiffness: hammer.mount.stiffness,
            damping: hammer.mount.damping,
            slip_torque: hammer.mount.slip_torque.unwrap_or(f64::INFINITY),
            sensor_stiffness: k,
            sensor_damping: d,
            crown_flange: hammer.crown_center(),
            flight_scheme: GripScheme::Trapezoidal,
        }
    }

    /// The implicit step's damping-like matrix `C` (diagonal, N m s/rad) for a step of `dt` (s):
    /// backward Euler in the sensor springs, and in the grip as `scheme` says.
    fn compliance(&self, dt: f64, scheme: GripScheme) -> GripVec {
        let mut c = GripVec::zeros();
        c.fixed_rows_mut::<7>(0)
            .copy_from(&(self.sensor_stiffness * dt + self.sensor_damping));
        c[DOF] = match scheme {
            GripScheme::BackwardEuler => self.stiffness * dt + self.damping,
            GripScheme::Trapezoidal => 0.25 * self.stiffness * dt + 0.5 * self.damping,
        };
        c
    }

    /// `M(x)` and `h(x, xd) = C xd + g` (N m) at the state of `w`, with the hammer's kinematics.
    ///
    /// One pass of each rigid-body algorithm over an eight-body chain: links 1..7 at `q`, then
    /// the hammer, turned by `phi` about joint 7's axis (so its joint shares joint 7's axis and
    /// origin). This equals the split `P^T M_arm P + S^T M_h S` of the module's doc (a test) at
    /// half the cost of evaluating the two models apart.
    pub fn mass_and_bias(&self, w: &GripWorld) -> (GripMat, GripVec, Kinematics) {
        const N: usize = DOF + 1;
        let last = DOF - 1;
        let kin = Kinematics::new(&self.arm, &w.q);
        let axis = self.arm.joints[last].axis;
        let grip = Pose::from_parts(Translation3::identity(), axis_rotation(&axis, w.phi));
        let hammer_pose = kin.links[last] * grip;
        let bodies: [Inertial; N] = std::array::from_fn(|i| {
            if i < DOF {
                self.arm.links[i]
            } else {
                self.hammer_body
            }
        });
        let poses: [Pose; N] =
            std::array::from_fn(|i| if i < DOF { kin.links[i] } else { hammer_pose });
        let axes: [Vector3<f64>; N] = std::array::from_fn(|i| kin.axes[i.min(last)]);
        let origins: [Vector3<f64>; N] =
            std::array::from_fn(|i| kin.links[i.min(last)].translation.vector);
        let m = chain_mass_matrix(&poses, &axes, &origins, &bodies);
        let local: [Pose; N] = std::array::from_fn(|i| if i < DOF { kin.local[i] } else { grip });
        let joint_axes: [Vector3<f64>; N] =
            std::array::from_fn(|i| self.arm.joints[i.min(last)].axis);
        let h = chain_rnea(
            &local,
            &joint_axes,
            &bodies,
            &w.velocities(),
            &GripVec::zeros(),
            &self.arm.gravity,
        );
        let mut kin_h = kin;
        kin_h.links[last] = hammer_pose;
        kin_h.local[last] *= grip;
        kin_h.flange = hammer_pose * self.arm.flange;
        (m, h, kin_h)
    }

    /// The hammer's gravity torque about the grip axis (N m) with the arm at `q` and the grip at
    /// `phi` (rad).
    fn grip_gravity(&self, q: &JointVec, phi: f64) -> f64 {
        let mut qh = *q;
        qh[DOF - 1] += phi;
        crate::model::gravity(&self.hammer, &qh)[DOF - 1]
    }
}

/// The dynamics and contact kinematics at one state, held over a few short steps of one length
/// (as [`super::ContactTerms`]): `M`, `h`, the factor of `M + dt C`, the crown and its Jacobian.
pub struct GripTerms {
    /// Coordinates of the evaluation.
    x: GripVec,
    /// `M(x)`.
    mass: GripMat,
    /// `h(x, xd)` (N m).
    bias: GripVec,
    /// The step length the factor is for (s).
    dt: f64,
    /// The grip's integration scheme the factor is for.
    scheme: GripScheme,
    /// `M + dt C`, factored.
    eff: SpdFactor<8>,
    /// Crown center (m, world).
    crown: Vector3<f64>,
    /// Its 3x8 translational Jacobian (m/rad).
    crown_jacobian: SMatrix<f64, 3, 8>,
    /// The contact's normal row `J_n` (m/rad).
    jn: GripVec,
    /// `(M + dt C)^-1 J_n^T`.
    minv_jn: GripVec,
    /// `J_n (M + dt C)^-1 J_n^T` (1/kg).
    w_arm: f64,
}

impl GripTerms {
    /// The terms of `model` at `state` for steps of `dt` (s) in `scheme`; `None` if `M` is not
    /// positive definite.
    pub fn new(
        model: &GripModel,
        g: &ContactGeometry,
        state: &GripWorld,
        dt: f64,
        scheme: GripScheme,
    ) -> Option<Self> {
        let (mass, bias, kin_h) = model.mass_and_bias(state);
        let eff =
            SpdFactor::new(mass + GripMat::from_diagonal(&(model.compliance(dt, scheme) * dt)))?;
        let crown = kin_h
            .flange
            .transform_point(&model.crown_flange.into())
            .coords;
        let jc = kin_h.point_jacobian(&crown);
        let mut crown_jacobian = SMatrix::<f64, 3, 8>::zeros();
        crown_jacobian
            .fixed_view_mut::<3, 7>(0, 0)
            .copy_from(&jc.fixed_rows::<3>(0));
        crown_jacobian
            .fixed_view_mut::<3, 1>(0, DOF)
            .copy_from(&jc.fixed_view::<3, 1>(0, DOF - 1));
        let jn = crown_jacobian.tr_mul(&g.normal);
        let minv_jn = eff.solve(&jn);
        Some(Self {
            x: state.coordinates(),
            mass,
            bias,
            dt,
            scheme,
            w_arm: jn.dot(&minv_jn),
            eff,
            crown,
            crown_jacobian,
            jn,
            minv_jn,
        })
    }
}

/// The state: arm joints, grip, slip, plate.
#[derive(Clone, Copy, Debug)]
pub struct GripWorld {
    /// Joint positions (rad): link 7 is the flange side of the grip.
    pub q: JointVec,
    /// Joint velocities (rad/s).
    pub qd: JointVec,
    /// Grip angle (rad): the hammer's rotation against link 7 about the flange z axis.
    pub phi: f64,
    /// Grip rate (rad/s).
    pub phid: f64,
    /// Slip (rad): the part of `phi` the slider has taken; the spring holds `phi - slip`.
    pub slip: f64,
    /// Plate coordinate along the normal (m; 0 = unloaded spring).
    pub x: f64,
    /// Plate velocity along the normal (m/s).
    pub v: f64,
}

impl GripWorld {
    /// The arm at (`q`, `qd`), the grip at rest at its static deflection under the hammer's
    /// weight (within the slip torque), the plate at rest.
    pub fn new(model: &GripModel, g: &ContactGeometry, q: &JointVec, qd: &JointVec) -> Self {
        // k phi = -g_h(q + e7 phi): a contraction (k >> m g r), converged in a few iterations.
        let mut phi = 0.0;
        for _ in 0..50 {
            phi = -model.grip_gravity(q, phi) / model.stiffness;
        }
        let held = model.slip_torque / model.stiffness;
        let elastic = phi.clamp(-held, held);
        Self {
            q: *q,
            qd: *qd,
            phi,
            phid: 0.0,
            slip: phi - elastic,
            x: g.x_rest,
            v: 0.0,
        }
    }

    /// The coordinates `(q, phi)`.
    pub fn coordinates(&self) -> GripVec {
        let mut x = GripVec::zeros();
        x.fixed_rows_mut::<7>(0).copy_from(&self.q);
        x[DOF] = self.phi;
        x
    }

    /// The velocities `(qd, phid)`.
    pub fn velocities(&self) -> GripVec {
        let mut v = GripVec::zeros();
        v.fixed_rows_mut::<7>(0).copy_from(&self.qd);
        v[DOF] = self.phid;
        v
    }

    /// The joint angles and rates at which a rigid hammer would sit where this one does:
    /// `q' = q + e_7 phi`, `qd' = qd + e_7 phid`.
    pub fn hammer_joints(&self) -> (JointVec, JointVec) {
        let (mut qh, mut qhd) = (self.q, self.qd);
        qh[DOF - 1] += self.phi;
        qhd[DOF - 1] += self.phid;
        (qh, qhd)
    }

    /// The grip torque (N m) the gripper exerts on the hammer's rotation, `-tau_g`, with the
    /// damper at the grip rate (exact while the grip holds; while slipping it is `T_s`).
    pub fn grip_torque(&self, model: &GripModel) -> f64 {
        -(model.stiffness * (self.phi - self.slip) + model.damping * self.phid)
    }

    /// Gap, closing speed and plate speed (the adaptive stepping's probe).
    pub fn probe(&self, model: &GripModel, g: &ContactGeometry) -> ContactProbe {
        let (qh, qhd) = self.hammer_joints();
        let kin = Kinematics::new(&model.hammer, &qh);
        let crown = kin
            .flange
            .transform_point(&model.crown_flange.into())
            .coords;
        let jn = kin
            .point_jacobian(&crown)
            .fixed_rows::<3>(0)
            .tr_mul(&g.normal);
        ContactProbe {
            gap: g.gap(&crown, self.x),
            closing_speed: -(jn.dot(&qhd) - self.v),
            plate_speed: self.v,
        }
    }

    /// One step on `terms` (evaluated at most a few steps ago, for their step length): the
    /// linearly implicit step of the arm and grip (the grip by `terms`' scheme) under the sensor
    /// torques `tau_j` (N m) from the gear step and, if `contact`, the speculative contact
    /// impulse (N s, returned) and the plate's step (its exact `flow`, or its semi-implicit step
    /// with the head). Without `contact` the plate is left to the caller.
    pub fn step(
        &mut self,
        terms: &GripTerms,
        model: &GripModel,
        g: &ContactGeometry,
        flow: &PlateFlow,
        tau_j: &JointVec,
        contact: bool,
    ) -> f64 {
        let dt = terms.dt;
        let (kg, dg) = (model.stiffness, model.damping);
        let elastic = self.phi - self.slip;
        let v0 = self.velocities();
        // Generalized forces at the step's start, with the springs' implicit parts in `C`. The
        // grip: backward Euler's torque at the step's end, `-k_g (e + dt phid+) - d_g phid+`, or
        // the trapezoid's mean of start and end, `-k_g (e + dt (phid + phid+) / 4) - d_g (phid +
        // phid+) / 2`, split into this explicit part and `C`'s share of `phid+ - phid`.
        let trapezoidal = terms.scheme == GripScheme::Trapezoidal;
        let explicit_rate = if trapezoidal { 0.5 } else { 1.0 } * kg * dt + dg;
        // The grip angle at the step's end for the end rate `rate`.
        let phi_end = |rate: f64| {
            if trapezoidal {
                self.phi + 0.5 * dt * (self.phid + rate)
            } else {
                self.phi + dt * rate
            }
        };
        let mut f = GripVec::zeros();
        f.fixed_rows_mut::<7>(0).copy_from(tau_j);
        f[DOF] = -kg * elastic - explicit_rate * self.phid;
        let dv_free = terms.eff.solve(&((f - terms.bias) * dt));
        let plate = g.plate_free(self.x, self.v, dt);
        let crown = terms.crown + terms.crown_jacobian * (self.coordinates() - terms.x);
        let gap = if contact {
            g.gap(&crown, self.x)
        } else {
            f64::INFINITY
        };
        let impulse_for = |dv: &GripVec, minv_jn: &GripVec, w_arm: f64| -> (f64, GripVec) {
            let u_free = terms.jn.dot(&(v0 + dv)) - plate.v;
            let lambda = if gap.is_finite() {
                ((-gap / dt - u_free) / (w_arm + 1.0 / plate.mass)).max(0.0)
            } else {
                0.0
            };
            (lambda, v0 + dv + minv_jn * lambda)
        };
        let (mut impulse, mut v1) = impulse_for(&dv_free, &terms.minv_jn, terms.w_arm);
        let held = kg * (phi_end(v1[DOF]) - self.slip) + dg * v1[DOF];
        if held.abs() > model.slip_torque {
            // The slider gives: the grip transmits exactly the slip torque over the step.
            let ts = held.signum() * model.slip_torque;
            f[DOF] = -ts;
            let mut c = model.compliance(dt, terms.scheme);
            c[DOF] = 0.0;
            if let Some(eff) = SpdFactor::new(terms.mass + GripMat::from_diagonal(&(c * dt))) {
                let dv = eff.solve(&((f - terms.bias) * dt));
                let minv_jn = eff.solve(&terms.jn);
                (impulse, v1) = impulse_for(&dv, &minv_jn, terms.jn.dot(&minv_jn));
                let phi1 = phi_end(v1[DOF]);
                // The elastic element's own backward-Euler step at torque `ts`.
                let e1 = (ts + dg / dt * elastic) / (kg + dg / dt);
                self.slip = phi1 - e1;
            }
        }
        if contact {
            (self.x, self.v) = g.plate_end(flow, (self.x, self.v), plate, impulse, dt);
        }
        self.qd = v1.fixed_rows::<7>(0).into_owned();
        self.phi = phi_end(v1[DOF]);
        self.phid = v1[DOF];
        self.q += self.qd * dt;
        impulse
    }

    /// Whether every state value is finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.qd.iter()).all(|v| v.is_finite())
            && [self.phi, self.phid, self.slip, self.x, self.v]
                .iter()
                .all(|v| v.is_finite())
    }

    /// Total mechanical energy (J) of arm, hammer and grip spring, without the plate and the
    /// joints' sensor springs: `T + V_g + k_g e^2 / 2` (gravity potential relative to the world
    /// origin). For conservation tests.
    pub fn energy(&self, model: &GripModel) -> f64 {
        let (m, _, _) = model.mass_and_bias(self);
        let v = self.velocities();
        let kinetic = 0.5 * v.dot(&(m * v));
        let (qh, _) = self.hammer_joints();
        let potential =
            potential_energy(&model.arm, &self.q) + potential_energy(&model.hammer, &qh);
        let e = self.phi - self.slip;
        kinetic + potential + 0.5 * model.stiffness * e * e
    }
}

/// Gravity potential (J) of every link of `model` at `q`: `-sum m_i g . c_i`.
fn potential_energy(model: &RobotModel, q: &JointVec) -> f64 {
    let kin = Kinematics::new(model, q);
    model
        .links
        .iter()
        .zip(kin.links.iter())
        .map(|(l, pose)| {
            -l.mass
                * model
                    .gravity
                    .dot(&pose.transform_point(&l.com.into()).coords)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ConfigFile, ConfigSource};
    use crate::loadcell::LoadCellParams;
    use crate::model::mass_matrix;
    use crate::reduced::ReducedDynamics;

    fn setup() -> (GripModel, ContactGeometry, RobotModel, HammerParams) {
        let robot = RobotModel::fr3();
        let mut hammer = HammerParams::load(&ConfigSource::embedded()).unwrap();
        hammer.mount.stiffness = 1000.0;
        hammer.mount.damping = 0.0;
        hammer.mount.slip_torque = None;
        let cell = LoadCellParams::load(&ConfigSource::embedded()).unwrap();
        let model = GripModel::new(&robot, &hammer, &GearboxSet::all_rigid());
        let g = ContactGeometry::new(&hammer, &cell, &robot.gravity);
        (model, g, robot, hammer)
    }

    fn q0() -> JointVec {
        JointVec::from_column_slice(&[0.1, 0.6, -0.2, -1.9, 0.3, 2.1, 0.4])
    }

    /// The eight-body chain equals the split of the module's doc, `M = P^T M_arm(q) P +
    /// S^T M_h(q') S` and `h = P^T h_arm(q, qd) + S^T h_h(q', qd')`, evaluated with the two
    /// seven-joint models apart, at a moving state with the grip deflected.
    #[test]
    fn the_chain_equals_the_arm_and_hammer_apart() {
        use crate::model::{mass_matrix, rnea};
        let (model, g, _, _) = setup();
        let qd = JointVec::from_column_slice(&[0.3, -0.5, 0.2, 0.9, -0.4, 0.7, 1.1]);
        let w = GripWorld {
            phi: 0.07,
            phid: -2.3,
            ..GripWorld::new(&model, &g, &q0(), &qd)
        };
        let (m, h, kin_h) = model.mass_and_bias(&w);
        let (qh, qhd) = w.hammer_joints();
        let zero = JointVec::zeros();
        let ma = mass_matrix(&model.arm, &w.q);
        let mh = mass_matrix(&model.hammer, &qh);
        let ha = rnea(&model.arm, &w.q, &w.qd, &zero);
        let hh = rnea(&model.hammer, &qh, &qhd, &zero);
        let mut split = GripMat::zeros();
        split.fixed_view_mut::<7, 7>(0, 0).copy_from(&(ma + mh));
        for i in 0..DOF {
            split[(i, DOF)] = mh[(i, DOF - 1)];
            split[(DOF, i)] = mh[(DOF - 1, i)];
        }
        split[(DOF, DOF)] = mh[(DOF - 1, DOF - 1)];
        let mut bias = GripVec::zeros();
        bias.fixed_rows_mut::<7>(0).copy_from(&(ha + hh));
        bias[DOF] = hh[DOF - 1];
        assert!(
            (m - split).abs().max() < 1e-12 * split.abs().max(),
            "{m} vs {split}"
        );
        assert!(
            (h - bias).abs().max() < 1e-12 * bias.abs().max(),
            "{h} vs {bias}"
        );
        let flange = Kinematics::new(&model.hammer, &qh).flange;
        assert!(
            (kin_h.flange.to_homogeneous() - flange.to_homogeneous())
                .abs()
                .max()
                < 1e-14
        );
    }

    /// With the grip at rest, the arm's block is the rigidly loaded arm's mass matrix, and the
    /// grip's diagonal is the hammer's inertia about the flange axis (parallel-axis theorem).
    #[test]
    fn the_mass_matrix_reduces_to_the_rigid_hammer_and_the_hammer_inertia() {
        let (model, g, robot, hammer) = setup();
        let w = GripWorld {
            phi: 0.0,
            ..GripWorld::new(&model, &g, &q0(), &JointVec::zeros())
        };
        let (m, _, _) = model.mass_and_bias(&w);
        let loaded = mass_matrix(&robot.with_payload(&hammer.inertial()), &q0());
        let block = m.fixed_view::<7, 7>(0, 0).into_owned();
        assert!((block - loaded).abs().max() < 1e-12, "{block} vs {loaded}");
        let (hm, l, s) = (hammer.head.mass, hammer.handle.length, hammer.head.size);
        let rod = hammer.handle.mass * l * l / 3.0;
        let head = hm * (s[0] * s[0] + s[1] * s[1]) / 12.0 + hm * l * l;
        assert!(
            (m[(7, 7)] - (rod + head)).abs() < 1e-12,
            "{} vs {}",
            m[(7, 7)],
            rod + head
        );
    }

    /// Without gravity, torques or damping, a deflected grip rings at the linearized system's
    /// frequency `sqrt(k_g (M^-1)_88)` (the arm free to recoil), and the energy is kept.
    #[test]
    fn a_free_grip_rings_at_its_linear_frequency_and_keeps_its_energy() {
        let (mut model, g, _, _) = setup();
        model.arm.gravity = Vector3::zeros();
        model.hammer.gravity = Vector3::zeros();
        let mut w = GripWorld::new(&model, &g, &q0(), &JointVec::zeros());
        w.phi = 1e-3;
        let (m, _, _) = model.mass_and_bias(&w);
        let omega = (model.stiffness * m.try_inverse().unwrap()[(7, 7)]).sqrt();
        let dt = 2.0e-6;
        let flow = g.flow(dt);
        let e0 = w.energy(&model);
        // Time the first two downward zero crossings of phi: one period apart.
        let (mut t, mut crossings) = (0.0, Vec::new());
        let mut prev = w.phi;
        while crossings.len() < 2 {
            w.flight(&model, &g, &flow, &JointVec::zeros(), dt).unwrap();
            t += dt;
            if prev > 0.0 && w.phi <= 0.0 {
                crossings.push(t - dt * w.phi / (w.phi - prev));
            }
            prev = w.phi;
        }
        let period = crossings[1] - crossings[0];
        let expected = 2.0 * std::f64::consts::PI / omega;
        assert!(
            (period / expected - 1.0).abs() < 1e-3,
            "period {period} vs {expected}"
        );
        assert!(
            (w.energy(&model) / e0 - 1.0).abs() < 1e-6,
            "energy {} vs {e0}",
            w.energy(&model)
        );
    }

    /// The grip's two schemes on the free ringing grip of the test above, over its first 4 ms at
    /// steps of 4 and 2 us: backward Euler loses energy in proportion to the step (its
    /// numerical damping, first order); the trapezoidal flight step has none, and its energy
    /// error (the arm's symplectic step) stays below 1e-4 of backward Euler's loss.
    #[test]
    fn the_trapezoidal_flight_step_has_no_numerical_damping() {
        let (mut model, g, _, _) = setup();
        model.arm.gravity = Vector3::zeros();
        model.hammer.gravity = Vector3::zeros();
        let start = || {
            let mut w = GripWorld::new(&model, &g, &q0(), &JointVec::zeros());
            w.phi = 1e-3;
            w
        };
        let e0 = start().energy(&model);
        let error = |dt: f64, scheme: GripScheme| {
            let mut w = start();
            let flow = g.flow(dt);
            for _ in 0..(4.0e-3 / dt).round() as usize {
                let terms = GripTerms::new(&model, &g, &w, dt, scheme).unwrap();
                w.step(&terms, &model, &g, &flow, &JointVec::zeros(), false);
            }
            1.0 - w.energy(&model) / e0
        };
        let (b1, b2) = (
            error(4.0e-6, GripScheme::BackwardEuler),
            error(2.0e-6, GripScheme::BackwardEuler),
        );
        assert!(b1 > 0.0 && b2 > 0.0, "backward Euler losses {b1} {b2}");
        assert!(
            (b1 / b2 - 2.0).abs() < 0.2,
            "loss ratio {} ({b1}, {b2})",
            b1 / b2
        );
        let (t1, t2) = (
            error(4.0e-6, GripScheme::Trapezoidal).abs(),
            error(2.0e-6, GripScheme::Trapezoidal).abs(),
        );
        assert!(
            t1 < 1e-4 * b1 && t2 < 1e-4 * b2,
            "trapezoidal {t1}, {t2} against backward Euler {b1}, {b2}"
        );
    }

    /// The grip's slider caps the torque it transmits at the slip torque, and slips.
    #[test]
    fn the_slider_caps_the_grip_torque() {
        let (mut model, g, _, _) = setup();
        model.arm.gravity = Vector3::zeros();
        model.hammer.gravity = Vector3::zeros();
        model.slip_torque = 0.5;
        let mut w = GripWorld::new(&model, &g, &q0(), &JointVec::zeros());
        w.phid = 20.0;
        let dt = 1.0e-5;
        let flow = g.flow(dt);
        let mut peak = 0.0f64;
        for _ in 0..2000 {
            w.flight(&model, &g, &flow, &JointVec::zeros(), dt).unwrap();
            peak = peak.max(w.grip_torque(&model).abs());
        }
        assert!(
            peak <= 0.5 + 1e-9,
            "grip torque {peak} above the slip torque"
        );
        assert!(w.slip.abs() > 1e-3, "no slip: {}", w.slip);
    }
}
