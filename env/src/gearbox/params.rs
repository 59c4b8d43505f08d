//! Constant gear-transmission and torque-sensor parameters of one joint.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Label of the gearbox config file in errors raised before the real path is known
/// ([`crate::sim::load_gearbox`] replaces it with the file it read).
pub const GEARBOX_FILE: &str = "gearbox.toml";

/// The largest plausible output-referred inertia of a joint (kg m^2; the FR3's are below 1).
pub const INERTIA_MAX: f64 = 100.0;
/// The largest plausible torque-sensor stiffness (N m/rad; the FR3's is about 1e4).
pub const STIFFNESS_MAX: f64 = 1e8;
/// The largest plausible torque-sensor damping (N m s/rad; the FR3's is about 10).
pub const DAMPING_MAX: f64 = 1e6;

fn bad(key: &str, expected: &str, found: f64) -> Error {
    Error::config(
        GEARBOX_FILE,
        key,
        format!("expected {expected}, found {}", crate::config::short(found)),
    )
}

/// Constant parameters of one joint's gear transmission and torque sensor
/// (Kikuuwe's two-cart model, the paper's Fig. 1), all **output-referred**
/// (torques in N m and angles in rad at the link side of the gear).
///
/// The mesh is a contact between an input cart (motor side) and an output cart
/// at contact angles `theta_m` (to the command direction) and `theta_s` (to the
/// sensor direction), with Coulomb coefficient `mu`. Only the two derived
/// coefficients enter the dynamics:
/// `alpha_i = mu cot(theta_s)` (input side) and `alpha_o = mu cot(theta_m)` (output side),
/// giving the forward efficiency `(1 - alpha_i)/(1 + alpha_o)` and the backward efficiency
/// `(1 - alpha_o)/(1 + alpha_i)`; the gear self-locks against back-driving iff `alpha_o >= 1`.
/// The angles are effective parameters: a literal wedge with the real reduction ratio (about
/// 100) would need `mu < 1/100` to be back-drivable (see the research note), so the reduction
/// only enters through the reflected rotor inertia `inertia_motor`, and
/// [`GearParams::gear_ratio`] is the mesh ratio of the effective wedge, for reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearParams {
    /// Motor-side (input-cart) inertia reflected to the output, `N^2 M` (kg m^2).
    /// FR3: 0.6057 (A1-2), 0.4625 (A3-4), 0.2055 (A5-7), "provided by Franka".
    pub inertia_motor: f64,
    /// Output-side (output-cart) inertia between the mesh and the sensor spring, `m` (kg m^2).
    pub inertia_output: f64,
    /// Contact angle between the mesh surface and the command (input) direction, `theta_m` (deg),
    /// in (0, 90]. Not the motor position `theta`.
    pub contact_angle_m_deg: f64,
    /// Contact angle between the mesh surface and the sensor (output) direction, `theta_s` (deg),
    /// in (0, 90].
    pub contact_angle_s_deg: f64,
    /// Coulomb coefficient of the mesh contact, `mu` (dimensionless, >= 0). Zero: frictionless.
    pub mu: f64,
    /// Torque-sensor spring stiffness `k` (N m/rad), > 0.
    pub stiffness: f64,
    /// Torque-sensor spring damping `d` (N m s/rad), >= 0.
    pub damping: f64,
    /// Ablation: the gear is locked (motor side held fixed, `dtheta = 0`), only the sensor
    /// spring is compliant (default: false).
    #[serde(default)]
    pub locked: bool,
    /// Gain `K_T` of an inner joint torque loop closed on the sensor, `tau_m = tau_c + K_T (tau_c
    /// - tau_J)` (dimensionless, >= 0; default 0: the command drives the motor open loop). The
    /// DLR-lineage torque feedback (Albu-Schaeffer, Ott, Hirzinger 2007, IJRR 26(1)) that the
    /// FR3's joint torque controller descends from: the motor side then obeys
    /// `(N^2 M + m) / (1 + K_T) thetadd = tau_c - tau_J - F_f / (1 + K_T)`, an apparent inertia
    /// [`GearParams::apparent_inertia`] and the mesh friction suppressed by the same factor.
    /// Closed within the step (implicit in `tau_J`): the loop's bandwidth is not modelled.
    /// Franka publishes no gain; MuJoCo Menagerie's torque-mode armature of joints 5-7 (0.074
    /// kg m^2) against the bare 0.2055 + 0.005 corresponds to `K_T = 1.84` (an inference).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub torque_gain: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Default for GearParams {
    /// The nominal wrist joint (joints 5-7) of `configs/gearbox.toml`: FR3 reflected rotor
    /// inertia, a back-drivable gear with 78 % efficiency both ways, `k = 1e4` N m/rad.
    fn default() -> Self {
        Self {
            inertia_motor: 0.2055,
            inertia_output: 0.005,
            contact_angle_m_deg: 45.0,
            contact_angle_s_deg: 45.0,
            mu: 0.124,
            stiffness: 1.0e4,
            damping: 9.1,
            locked: false,
            torque_gain: 0.0,
        }
    }
}

impl GearParams {
    /// Input-side friction coefficient `alpha_i = mu cot(theta_s)` (dimensionless).
    pub fn alpha_i(&self) -> f64 {
        self.mu / self.contact_angle_s_deg.to_radians().tan()
    }

    /// Output-side friction coefficient `alpha_o = mu cot(theta_m)` (dimensionless).
    pub fn alpha_o(&self) -> f64 {
        self.mu / self.contact_angle_m_deg.to_radians().tan()
    }

    /// Mesh ratio of the effective wedge, `N = sin(theta_s)/sin(theta_m)` (input travel per
    /// output travel). For reference only: the dynamics are output-referred.
    pub fn gear_ratio(&self) -> f64 {
        self.contact_angle_s_deg.to_radians().sin() / self.contact_angle_m_deg.to_radians().sin()
    }

    /// Total output-referred inertia `M_eq = m + N^2 M` (kg m^2).
    pub fn inertia_total(&self) -> f64 {
        self.inertia_motor + self.inertia_output
    }

    /// The motor side's apparent inertia under the torque loop, `(N^2 M + m) / (1 + K_T)`
    /// (kg m^2; [`GearParams::torque_gain`]).
    pub fn apparent_inertia(&self) -> f64 {
        self.inertia_total() / (1.0 + self.torque_gain)
    }

    /// Steady forward efficiency (motor drives the load), `(1 - alpha_i)/(1 + alpha_o)`.
    pub fn efficiency_forward(&self) -> f64 {
        (1.0 - self.alpha_i()) / (1.0 + self.alpha_o())
    }

    /// Steady backward efficiency (load back-drives the motor), `(1 - alpha_o)/(1 + alpha_i)`;
    /// zero or negative means self-locking.
    pub fn efficiency_backward(&self) -> f64 {
        (1.0 - self.alpha_o()) / (1.0 + self.alpha_i())
    }

    /// Contact angles `(theta_m, theta_s)` in degrees that realise the given `alpha_i`,
    /// `alpha_o` with coefficient `mu > 0` (`theta = atan(mu/alpha)`; 90 deg for alpha = 0).
    pub fn contact_angles_for(alpha_i: f64, alpha_o: f64, mu: f64) -> (f64, f64) {
        let angle = |alpha: f64| (mu / alpha).atan().to_degrees();
        (angle(alpha_o), angle(alpha_i))
    }

    /// The `(alpha_i, alpha_o)` that give forward efficiency `eta_fwd` and backward efficiency
    /// `eta_back` (solves the two closed forms; `eta_back = 0` is the self-locking limit, which
    /// forces `eta_fwd <= 0.5`).
    pub fn alphas_for_efficiencies(eta_fwd: f64, eta_back: f64) -> (f64, f64) {
        // alpha_i + eta_f alpha_o = 1 - eta_f ; eta_b alpha_i + alpha_o = 1 - eta_b
        let det = 1.0 - eta_fwd * eta_back;
        let alpha_i = ((1.0 - eta_fwd) - eta_fwd * (1.0 - eta_back)) / det;
        let alpha_o = ((1.0 - eta_back) - eta_back * (1.0 - eta_fwd)) / det;
        (alpha_i, alpha_o)
    }

    /// This gear with its contact angles set so that it has the given `alpha_i`, `alpha_o`
    /// (keeping `mu`, or using `mu = 0.1` if it is zero and an alpha is not).
    pub fn with_alphas(mut self, alpha_i: f64, alpha_o: f64) -> Self {
        if alpha_i == 0.0 && alpha_o == 0.0 {
            self.mu = 0.0;
            return self;
        }
        if self.mu <= 0.0 {
            self.mu = 0.1;
        }
        let (m, s) = Self::contact_angles_for(alpha_i, alpha_o, self.mu);
        self.contact_angle_m_deg = m;
        self.contact_angle_s_deg = s;
        self
    }

    /// Checks every value; `prefix` names the table in messages (e.g. `joint7`).
    ///
    /// Requires finite values, `inertia_motor > 0`, `inertia_output >= 0`, angles in (0, 90],
    /// `mu >= 0`, `stiffness > 0`, `damping >= 0`, `alpha_i < 1` (the motor can drive the
    /// load) and, for a self-locking gear, `(alpha_o - 1) m < (1 + alpha_i) N^2 M` (the step
    /// inclusion has a unique solution for small steps; see [`crate::gearbox::solve_mesh`]).
    pub fn validate_named(&self, prefix: &str) -> Result<()> {
        let key = |k: &str| format!("{prefix}.{k}");
        let fields = [
            ("inertia_motor", self.inertia_motor),
            ("inertia_output", self.inertia_output),
            ("contact_angle_m_deg", self.contact_angle_m_deg),
            ("contact_angle_s_deg", self.contact_angle_s_deg),
            ("mu", self.mu),
            ("stiffness", self.stiffness),
            ("damping", self.damping),
            ("torque_gain", self.torque_gain),
        ];
        for (k, v) in fields {
            if !v.is_finite() {
                return Err(bad(&key(k), "a finite number", v));
            }
        }
        if self.inertia_motor <= 0.0 {
            return Err(bad(
                &key("inertia_motor"),
                "> 0 kg m^2 (reflected rotor inertia)",
                self.inertia_motor,
            ));
        }
        if self.torque_gain < 0.0 {
            return Err(bad(
                &key("torque_gain"),
                ">= 0 (the torque loop's gain K_T)",
                self.torque_gain,
            ));
        }
        if self.inertia_output < 0.0 {
            return Err(bad(
                &key("inertia_output"),
                ">= 0 kg m^2",
                self.inertia_output,
            ));
        }
        for (k, v) in [
            ("contact_angle_m_deg", self.contact_angle_m_deg),
            ("contact_angle_s_deg", self.contact_angle_s_deg),
        ] {
            if !(v > 0.0 && v <= 90.0) {
                return Err(bad(&key(k), "an angle in (0, 90] deg", v));
            }
        }
        if self.mu < 0.0 {
            return Err(bad(&key("mu"), ">= 0", self.mu));
        }
        if self.stiffness <= 0.0 {
            return Err(bad(&key("stiffness"), "> 0 N m/rad", self.stiffness));
        }
        if self.damping < 0.0 {
            return Err(bad(&key("damping"), ">= 0 N m s/rad", self.damping));
        }
        // Plausible ranges (docs/faults.md): a typo such as 1e30 is named here, not as a
        // diverged strike.
        for (k, v, hi, what) in [
            ("inertia_motor", self.inertia_motor, INERTIA_MAX, "kg m^2"),
            ("inertia_output", self.inertia_output, INERTIA_MAX, "kg m^2"),
            ("stiffness", self.stiffness, STIFFNESS_MAX, "N m/rad"),
            ("damping", self.damping, DAMPING_MAX, "N m s/rad"),
        ] {
            if v > hi {
                return Err(bad(
                    &key(k),
                    &format!("a value in {what} within the plausible range [0, {hi:e}]"),
                    v,
                ));
            }
        }
        let (ai, ao) = (self.alpha_i(), self.alpha_o());
        if ai >= 1.0 {
            return Err(bad(
                &key("mu"),
                "mu cot(contact_angle_s) = alpha_i < 1 (forward efficiency > 0)",
                ai,
            ));
        }
        if (ao - 1.0) * self.inertia_output >= (1.0 + ai) * self.inertia_motor {
            return Err(bad(
                &key("inertia_output"),
                "(alpha_o - 1) inertia_output < (1 + alpha_i) inertia_motor (well-posed self-locking)",
                self.inertia_output,
            ));
        }
        Ok(())
    }

    /// [`GearParams::validate_named`] with the prefix `gear`.
    pub fn validate(&self) -> Result<()> {
        self.validate_named("gear")
    }
}

/// The transmission of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transmission {
    /// No gear dynamics: `tau_J = tau_m` exactly, `theta = q`, `dtheta = qd` (ablation).
    Rigid,
    /// Gear, friction and torque-sensor spring per [`GearParams`].
    Geared(GearParams),
}
