//! The scene as MJCF (MuJoCo's XML): the FR3, the hammer and the load cell of a config source,
//! so that the same robot can be loaded into MuJoCo and the same strike stepped there
//! (`hammer export-mjcf`, `hammer_gym.export_mjcf`, `scripts/mujoco_strike.py`).
//!
//! What is exported, in the world (= FR3 base, link0) frame, SI units:
//!
//! - **The arm:** bodies `link1` .. `link7`, each at its joint origin in its parent
//!   (`Trans(origin_xyz) Rot(origin_rpy)` as `pos` and `quat`), with a hinge `joint1` .. `joint7`
//!   about the configured axis and the configured position range (recorded, `limited="false"`:
//!   the simulator does not stop the joints at their limits either), and the link inertial
//!   (`mass`, `pos` = COM, `fullinertia` about the COM in link axes) exactly as `fr3.toml`.
//!   `link0` is a static body with its inertial. The flange (link8) is the body `flange`.
//! - **The hammer:** the body `hammer` in the flange frame with the mass properties of
//!   [`HammerParams::inertial`] (handle rod + head box). Mounted `rigid`: welded to the flange.
//!   Mounted `grip`/`compliant`: a hinge `grip` about the flange z axis with the mount's
//!   torsional stiffness and damping (the spring-damper of the grip; its Coulomb slider,
//!   `mount.slip_torque`, is not exported, so the exported grip never slips). Geoms: the handle
//!   and the head box (visual only) and the crowned striking face as a sphere of
//!   `face_crown_radius` whose surface touches the face center (the one colliding geom of the
//!   hammer, as the crown is the simulator's contact shape).
//! - **The load cell:** the body `plate` whose frame is the plate's top surface at rest (z = the
//!   outward normal, at the configured surface center and inclination), on a slide joint
//!   `loadcell` along that normal with the spring's stiffness and damping. Its `springref`
//!   carries the plate's weight, so the plate rests at `q = 0` and the tared reading (positive in
//!   compression) is `F = -k q - c qd`, as the simulator's. The plate box has the plate's mass.
//! - **Actuators:** torque motors `motor1` .. `motor7` on the seven joints (gear 1), unlimited,
//!   with the joints' torque limits recorded as `ctrlrange` (the torque interface clips the
//!   command before the robot adds gravity, so a clamp of the total torque would differ).
//! - **Contact:** only the face sphere against the plate box (`contype`/`conaffinity`),
//!   frictionless (`condim 1`), with a stiff, critically damped soft contact in MuJoCo's direct
//!   `solref` format ([`CONTACT_HZ`], [`CONTACT_ZETA`]); the simulator's contact is rigid
//!   (impulses), so this is the one modelling choice of the export.
//! - **Keyframe** `impact` (when `strike.toml` is given): the impact posture, grip and plate at 0.
//!
//! Not exported: the gearbox (motor inertia, compliance, friction of `gearbox.toml`), the
//! joint-torque sensor springs, and the torque interface (rate limiter, gravity compensation,
//! low-pass: the controller's side, done by `scripts/mujoco_strike.py`).

use std::fmt::Write as _;

use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

use crate::config::{ConfigFile, ConfigSource};
use crate::error::Result;
use crate::hammer::{HammerParams, MountKind};
use crate::loadcell::LoadCellParams;
use crate::model::{DOF, Inertial, JointVec, RobotModel, quaternion_pose};
use crate::strike::StrikeParams;

/// Natural frequency (Hz) of the exported head-plate contact in MuJoCo's mass-normalised units.
pub const CONTACT_HZ: f64 = 5000.0;
/// Damping ratio of the exported head-plate contact.
pub const CONTACT_ZETA: f64 = 1.0;

/// The arm's body names, link1 .. link7, then the flange, the hammer and the plate.
pub const BODY_NAMES: [&str; 11] = [
    "link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "flange", "hammer",
    "plate",
];

/// What the scene is made of.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The arm.
    pub robot: RobotModel,
    /// The hammer at the flange.
    pub hammer: HammerParams,
    /// The load cell.
    pub loadcell: LoadCellParams,
    /// Mass properties of link0 (the fixed base), if known.
    pub base: Option<Inertial>,
    /// The impact posture for the keyframe `impact`, if any.
    pub q_impact: Option<JointVec>,
}

impl Scene {
    /// The scene of `fr3.toml`, `hammer.toml`, `loadcell.toml` and `strike.toml` from `source`.
    pub fn load(source: &ConfigSource) -> Result<Self> {
        let robot = RobotModel::load(source)?;
        let hammer = HammerParams::load(source)?;
        let loadcell = LoadCellParams::load(source)?;
        let strike = StrikeParams::load(source)?;
        Ok(Self {
            robot,
            hammer,
            loadcell,
            base: Some(crate::model::base_inertial(source)?),
            q_impact: Some(JointVec::from_column_slice(&strike.q_impact)),
        })
    }

    /// The MJCF document.
    pub fn to_mjcf(&self) -> String {
        let mut x = String::new();
        let r = &self.robot;
        let g = r.gravity;
        let _ = writeln!(
            x,
            "<!-- Written by hammer-gym (env/src/mjcf.rs) from its fr3.toml, hammer.toml, \
             loadcell.toml and strike.toml.\n     Not exported: the gearbox, the joint-torque \
             sensor springs, the torque interface (rate limiter, gravity compensation, \
             low-pass), the grip's slip torque. -->"
        );
        let _ = writeln!(x, "<mujoco model=\"hammer_gym_fr3_hammer\">");
        let _ = writeln!(x, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
        let _ = writeln!(
            x,
            "  <option timestep=\"1e-5\" integrator=\"implicitfast\" gravity=\"{}\"/>",
            v3(&g)
        );
        let _ = writeln!(x, "  <worldbody>");
        let base = self.base.unwrap_or_else(Inertial::zero);
        let _ = writeln!(x, "    <body name=\"link0\">");
        if base.mass > 0.0 {
            let _ = writeln!(x, "      {}", inertial(&base));
        }
        let _ = writeln!(x, "    </body>");
        let mut indent = 4;
        for (i, (j, l)) in r.joints.iter().zip(r.links.iter()).enumerate() {
            let pad = " ".repeat(indent);
            let _ = writeln!(
                x,
                "{pad}<body name=\"link{}\" {}>",
                i + 1,
                pose_attrs(&quaternion_pose(&j.origin))
            );
            let _ = writeln!(x, "{pad}  {}", inertial(l));
            let _ = writeln!(
                x,
                "{pad}  <joint name=\"joint{}\" type=\"hinge\" axis=\"{}\" range=\"{} {}\" \
                 limited=\"false\"/>",
                i + 1,
                v3(&j.axis),
                j.q_min,
                j.q_max
            );
            indent += 2;
        }
        let pad = " ".repeat(indent);
        let _ = writeln!(
            x,
            "{pad}<body name=\"flange\" {}>",
            pose_attrs(&quaternion_pose(&r.flange))
        );
        let _ = writeln!(x, "{pad}  <site name=\"flange\" size=\"0.002\"/>");
        self.write_hammer(&mut x, indent + 2);
        let _ = writeln!(x, "{pad}</body>");
        for _ in 0..DOF {
            indent -= 2;
            let _ = writeln!(x, "{}</body>", " ".repeat(indent));
        }
        self.write_plate(&mut x);
        let _ = writeln!(x, "  </worldbody>");
        let _ = writeln!(x, "  <actuator>");
        for (i, j) in r.joints.iter().enumerate() {
            let _ = writeln!(
                x,
                "    <motor name=\"motor{n}\" joint=\"joint{n}\" gear=\"1\" ctrllimited=\"false\" \
                 ctrlrange=\"{} {}\"/>",
                -j.tau_max,
                j.tau_max,
                n = i + 1
            );
        }
        let _ = writeln!(x, "  </actuator>");
        if let Some(q) = &self.q_impact {
            let grip = if self.hammer.mount.kind == MountKind::Compliant {
                " 0"
            } else {
                ""
            };
            let qs: Vec<String> = q.iter().map(|v| v.to_string()).collect();
            let _ = writeln!(x, "  <keyframe>");
            let _ = writeln!(
                x,
                "    <key name=\"impact\" qpos=\"{}{grip} 0\"/>",
                qs.join(" ")
            );
            let _ = writeln!(x, "  </keyframe>");
        }
        let _ = writeln!(x, "</mujoco>");
        x
    }

    fn write_hammer(&self, x: &mut String, indent: usize) {
        let h = &self.hammer;
        let pad = " ".repeat(indent);
        let _ = writeln!(x, "{pad}<body name=\"hammer\">");
        let _ = writeln!(x, "{pad}  {}", inertial(&h.inertial()));
        if h.mount.kind == MountKind::Compliant {
            let _ = writeln!(
                x,
                "{pad}  <joint name=\"grip\" type=\"hinge\" axis=\"0 0 1\" stiffness=\"{}\" \
                 damping=\"{}\" limited=\"false\"/>",
                h.mount.stiffness, h.mount.damping
            );
        }
        let len = h.handle.length;
        let _ = writeln!(
            x,
            "{pad}  <geom name=\"handle\" type=\"cylinder\" fromto=\"0 0 0 0 {len} 0\" \
             size=\"0.012\" mass=\"0\" contype=\"0\" conaffinity=\"0\" rgba=\"0.6 0.4 0.2 1\"/>"
        );
        let s = Vector3::from(h.head.size) * 0.5;
        let _ = writeln!(
            x,
            "{pad}  <geom name=\"head\" type=\"box\" pos=\"{}\" size=\"{}\" mass=\"0\" \
             contype=\"0\" conaffinity=\"0\" rgba=\"0.3 0.3 0.35 1\"/>",
            v3(&h.head_center()),
            v3(&s)
        );
        let _ = writeln!(
            x,
            "{pad}  <geom name=\"face\" type=\"sphere\" pos=\"{}\" size=\"{}\" mass=\"0\" \
             contype=\"1\" conaffinity=\"0\" {} rgba=\"0.8 0.2 0.2 1\"/>",
            v3(&h.crown_center()),
            h.head.face_crown_radius,
            contact_attrs()
        );
        let _ = writeln!(
            x,
            "{pad}  <site name=\"face\" pos=\"{}\" size=\"0.002\"/>",
            v3(&h.face_center())
        );
        let _ = writeln!(x, "{pad}</body>");
    }

    fn write_plate(&self, x: &mut String) {
        let c = &self.loadcell;
        let pose = c.surface_pose();
        let t = c.plate.size[2];
        let half = Vector3::from(c.plate.size) * 0.5;
        let center = Vector3::new(0.0, 0.0, -0.5 * t);
        let plate = Inertial::solid_box(c.plate.mass, Vector3::from(c.plate.size), center);
        let weight_along_normal = c.plate.mass * self.robot.gravity.dot(&c.normal());
        let springref = -weight_along_normal / c.spring.stiffness;
        let _ = writeln!(x, "    <body name=\"plate\" {}>", pose_attrs(&pose));
        let _ = writeln!(x, "      {}", inertial(&plate));
        let _ = writeln!(
            x,
            "      <joint name=\"loadcell\" type=\"slide\" axis=\"0 0 1\" stiffness=\"{}\" \
             damping=\"{}\" springref=\"{springref}\" limited=\"false\"/>",
            c.spring.stiffness, c.spring.damping
        );
        let _ = writeln!(
            x,
            "      <geom name=\"plate\" type=\"box\" pos=\"{}\" size=\"{}\" mass=\"0\" \
             contype=\"0\" conaffinity=\"1\" {} rgba=\"0.7 0.7 0.75 1\"/>",
            v3(&center),
            v3(&half),
            contact_attrs()
        );
        let _ = writeln!(x, "      <site name=\"surface\" size=\"0.002\"/>");
        let _ = writeln!(x, "    </body>");
    }
}

/// The MJCF of the scene of `source` (see the module docs for what it holds).
pub fn export(source: &ConfigSource) -> Result<String> {
    Ok(Scene::load(source)?.to_mjcf())
}

/// `solref` (direct format: -stiffness, -damping, mass-normalised) and `solimp` of the contact.
fn contact_attrs() -> String {
    let w = 2.0 * std::f64::consts::PI * CONTACT_HZ;
    format!(
        "condim=\"1\" solref=\"{} {}\" solimp=\"0.99 0.99 0.001 0.5 2\"",
        -w * w,
        -2.0 * CONTACT_ZETA * w
    )
}

/// `<inertial>` of `i`: COM, mass and the full inertia tensor about the COM in body axes.
fn inertial(i: &Inertial) -> String {
    let m: &Matrix3<f64> = &i.inertia;
    format!(
        "<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        v3(&i.com),
        i.mass,
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 2)]
    )
}

/// `pos` and `quat` (w x y z) attributes of `pose`.
fn pose_attrs(pose: &Isometry3<f64>) -> String {
    let q: &UnitQuaternion<f64> = &pose.rotation;
    format!(
        "pos=\"{}\" quat=\"{} {} {} {}\"",
        v3(&pose.translation.vector),
        q.w,
        q.i,
        q.j,
        q.k
    )
}

/// A vector as three numbers, each written so that it parses back to the same `f64`.
fn v3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}
