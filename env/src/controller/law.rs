//! The paper's control law and its modes (Section III, Fig. 3; Table I and II).

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::gains::Gains;
use super::plan::{Plan, face_jacobian};
use super::pulse::{PulseTable, PulseToml};
use crate::config::{Check, ConfigSource};
use crate::error::{Error, Result};
use crate::hammer::HammerParams;
use crate::model::{JointVec, Kinematics, RobotModel};

/// What M3 commands.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum M3Law {
    /// The lift-up law of Eq. (25).
    Lift,
    /// Zero command (controller A: the hammer is not lifted; gravity compensation only).
    Zero,
}

/// The point whose Jacobian maps Eq. (25)'s lifting force to joint torques. The paper writes
/// `J(q)` without naming its point; libfranka's `zeroJacobian` is the flange's (or the
/// configured end effector's).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LiftPoint {
    /// The hammer face's center (the project's reading; joint 7 gets a lift torque of about
    /// 0.25 m times beta through the face's offset from the joint axis).
    #[default]
    Face,
    /// The flange's origin, on joint 7's axis: joint 7 gets no lift torque.
    Flange,
}

impl LiftPoint {
    fn is_face(&self) -> bool {
        *self == LiftPoint::Face
    }
}

/// One controller preset of `configs/controllers.toml` (a table per preset, Table II).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PresetToml {
    /// Peak of the joint-7 feedforward pulse `alpha` (N m, Eq. 14).
    pub alpha: f64,
    /// Peak lifting force `beta` at the hammer face (N, Eq. 25; Table II writes N m).
    pub beta: f64,
    /// Sharpness of the pulse `gamma` (1/s, Eq. 14).
    pub gamma: f64,
    /// Decay rate of the lifting force `zeta` (1/s, Eq. 25).
    pub zeta: f64,
    /// Pulse peak this long before `T_h`, `T_h,margin` (s, Eq. 14). Default 2 ms. Negative: the
    /// pulse peaks after `T_h` (the first contact comes a few ms after the planned `T_h`).
    #[serde(default = "default_margin")]
    pub t_margin: f64,
    /// M3's command: "lift" (Eq. 25) or "zero" (controller A). Default "lift".
    #[serde(default = "default_m3")]
    pub m3: M3Law,
    /// A free-form joint-7 pulse added to Eq. (14)'s: `{ kind = "table", t0, dt, values }`
    /// ([`PulseTable`]). `hammer tune` writes it with `alpha = 0` (the table is the whole
    /// pulse); a pulse learned on `FR3Hammer-v0` is exported on top of the environment's preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pulse: Option<PulseToml>,
    /// Hammer-face speed at the planned impact (m/s), overriding the experiment's `|v_t|` (its
    /// direction kept): a tuned preset carries the speed it was tuned with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// M2 -> M3 threshold on `|tau_ext,7|` (N m). Default the paper's 0.1; a gripped hammer
    /// rings the estimate above that in the swing and needs more (`docs/calibration.md`, "The M3 trigger").
    #[serde(default = "default_trigger")]
    pub trigger_nm: f64,
    /// The point of Eq. (25)'s Jacobian: "face" (default) or "flange" ([`LiftPoint`]).
    #[serde(default, skip_serializing_if = "LiftPoint::is_face")]
    pub lift_point: LiftPoint,
}

/// The paper's M2 -> M3 threshold on `|tau_ext,7|` (N m).
pub const PAPER_TRIGGER_NM: f64 = 0.1;

fn default_trigger() -> f64 {
    PAPER_TRIGGER_NM
}

fn default_margin() -> f64 {
    0.002
}
fn default_m3() -> M3Law {
    M3Law::Lift
}

/// A controller's constant parameters.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ControllerParams {
    /// Preset name (e.g. "P1").
    pub name: String,
    /// Pulse peak `alpha` (N m).
    pub alpha: f64,
    /// Lifting force peak `beta` (N).
    pub beta: f64,
    /// Pulse sharpness `gamma` (1/s).
    pub gamma: f64,
    /// Lift decay `zeta` (1/s).
    pub zeta: f64,
    /// `T_h,margin` (s).
    pub t_margin: f64,
    /// M3 law.
    pub m3: M3Law,
    /// Keep the Eq. (14) pulse term after the M3 switch (default true: the pulse is a function of
    /// time around `T_h - T_margin`, so the switch does not chop its falling half). The ablation
    /// "pulse cut at contact" sets this false (the pulse term is zero from the switch on).
    pub pulse_after_switch: bool,
    /// M2 -> M3 threshold on `|tau_ext,7|` (N m). Paper: 0.1.
    pub trigger_nm: f64,
    /// The point of Eq. (25)'s Jacobian.
    pub lift_point: LiftPoint,
    /// A free-form joint-7 pulse added to Eq. (14)'s (None: Eq. 14 alone).
    pub pulse_table: Option<PulseTable>,
    /// Face speed at the planned impact (m/s) overriding the experiment's (None: the
    /// experiment's `|v_t|`); see [`crate::experiment::Experiment::for_preset`].
    pub speed: Option<f64>,
}

impl ControllerParams {
    fn from_toml(name: &str, p: &PresetToml, file: &Path) -> Result<Self> {
        let c = Check { file };
        c.non_negative(&format!("{name}.alpha"), p.alpha, "N m")?;
        c.non_negative(&format!("{name}.beta"), p.beta, "N")?;
        c.non_negative(&format!("{name}.gamma"), p.gamma, "1/s")?;
        c.non_negative(&format!("{name}.zeta"), p.zeta, "1/s")?;
        c.finite(&format!("{name}.t_margin"), &[p.t_margin])?;
        if let Some(v) = p.speed {
            c.positive(&format!("{name}.speed"), v, "m/s")?;
        }
        c.positive(&format!("{name}.trigger_nm"), p.trigger_nm, "N m")?;
        let pulse_table = match &p.pulse {
            Some(t) => Some(PulseTable::from_toml(name, t, file)?),
            None => None,
        };
        if p.alpha > 0.0 && p.gamma == 0.0 {
            return Err(c.fail(
                &format!("{name}.gamma"),
                "expected gamma > 0 with a pulse (alpha > 0): gamma = 0 is a constant torque",
            ));
        }
        Ok(Self {
            name: name.to_string(),
            alpha: p.alpha,
            beta: p.beta,
            gamma: p.gamma,
            zeta: p.zeta,
            t_margin: p.t_margin,
            m3: p.m3,
            pulse_after_switch: true,
            trigger_nm: p.trigger_nm,
            lift_point: p.lift_point,
            pulse_table,
            speed: p.speed,
        })
    }

    /// The preset as a `controllers.toml` table (the inverse of loading it).
    pub fn to_toml(&self) -> PresetToml {
        PresetToml {
            alpha: self.alpha,
            beta: self.beta,
            gamma: self.gamma,
            zeta: self.zeta,
            t_margin: self.t_margin,
            m3: self.m3,
            pulse: self.pulse_table.as_ref().map(PulseTable::to_toml),
            speed: self.speed,
            trigger_nm: self.trigger_nm,
            lift_point: self.lift_point,
        }
    }

    /// The text of a `controllers.toml` holding this preset as table `[name]`, after the
    /// comment lines `comment` (each prefixed with `# `).
    pub fn preset_file(&self, name: &str, comment: &str) -> String {
        let mut table = std::collections::BTreeMap::new();
        table.insert(name.to_string(), self.to_toml());
        let mut s: String = comment.lines().map(|l| format!("# {l}\n")).collect();
        s.push_str(&toml::to_string(&table).expect("presets serialize"));
        s
    }
}

/// Loads every preset of `controllers.toml` (file + key in every error).
pub fn load_presets(source: &ConfigSource) -> Result<BTreeMap<String, ControllerParams>> {
    let (file, text) = source.read("controllers.toml")?;
    parse_presets(&file, &text)
}

/// Parses the text of a `controllers.toml` read from `file`.
pub fn parse_presets(file: &Path, text: &str) -> Result<BTreeMap<String, ControllerParams>> {
    let raw: BTreeMap<String, PresetToml> = crate::config::parse(file, text)?;
    if raw.is_empty() {
        return Err(Error::config(
            file,
            "<root>",
            "expected at least one preset table",
        ));
    }
    raw.iter()
        .map(|(k, v)| Ok((k.clone(), ControllerParams::from_toml(k, v, file)?)))
        .collect()
}

/// The controller's modes (Fig. 3), plus the initial positioning phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Mode {
    /// Hold `q_ini` (0 .. `T_p`).
    Positioning = 0,
    /// Backswing (`T_p` .. `T_b`).
    M1 = 1,
    /// Striking (`T_b` .. trigger).
    M2 = 2,
    /// Lift-up (trigger ..).
    M3 = 3,
}

/// Per-episode state of the controller.
#[derive(Clone, Copy, Debug)]
pub struct ControllerState {
    /// Current mode.
    pub mode: Mode,
    /// The actual M2 -> M3 switch time (s): the `T_s` of Eq. (25).
    pub t_switch: Option<f64>,
    /// Eq. (25)'s lifting term `J^T e_z beta exp(-zeta (t - T_s))` of the latest command (N m;
    /// zero outside M3 and for the zero law): the rest of an M3 command is the ramped PD
    /// return to `q_ini` (and the pulse, if it runs on).
    pub lift: JointVec,
}

impl Default for ControllerState {
    fn default() -> Self {
        Self {
            mode: Mode::Positioning,
            t_switch: None,
            lift: JointVec::zeros(),
        }
    }
}

/// The paper's controller: constant plan, gains and preset; per-episode [`ControllerState`].
#[derive(Clone, Debug)]
pub struct Controller {
    /// The preset.
    pub params: ControllerParams,
    /// The planned motion.
    pub plan: Plan,
    /// Table I proportional gains `K_p` (N m/rad).
    pub kp: JointVec,
    /// Table I derivative gains `K_d` (N m s/rad).
    pub kd: JointVec,
    /// Sign of joint-7 torque that lifts the hammer (+1 or -1): the sign of `(J^T e_z)_7` at
    /// `q_t`; the paper's `e_7 alpha` acts "in the hammer-lifting direction".
    pub lift_sign_7: f64,
    robot: RobotModel,
    hammer: HammerParams,
}

impl Controller {
    /// A controller for `plan` with the joint PD `gains` (Table I: `configs/gains.toml`).
    pub fn new(
        params: ControllerParams,
        plan: Plan,
        gains: &Gains,
        robot: &RobotModel,
        hammer: &HammerParams,
    ) -> Self {
        let (kp, kd) = (gains.kp(), gains.kd());
        let j = face_jacobian(robot, hammer, &plan.q_t);
        let lift_sign_7 = if j[(2, 6)] >= 0.0 { 1.0 } else { -1.0 };
        Self {
            params,
            plan,
            kp,
            kd,
            lift_sign_7,
            robot: robot.clone(),
            hammer: *hammer,
        }
    }

    /// The joint-7 pulse in the tick starting at `t` (N m, signed: lifting direction): Eq. (14)
    /// plus the preset's table, if any.
    pub fn pulse(&self, t: f64) -> f64 {
        self.exponential_pulse(t) + self.table_pulse(t)
    }

    /// Eq. (14)'s term alone (N m, signed).
    fn exponential_pulse(&self, t: f64) -> f64 {
        let p = &self.params;
        if p.alpha == 0.0 {
            return 0.0;
        }
        let t_peak = self.plan.timing.t_h - p.t_margin;
        self.lift_sign_7 * p.alpha * (-p.gamma * (t - t_peak).abs()).exp()
    }

    /// The table's term alone (N m, signed; zero without a table or outside its window).
    fn table_pulse(&self, t: f64) -> f64 {
        self.params
            .pulse_table
            .as_ref()
            .map_or(0.0, |table| self.lift_sign_7 * table.value(t))
    }

    /// Adds the pulse to joint 7's command: Eq. (14)'s term, then the table's, in that order,
    /// so that a table holding an episode's extra torques replays it bit for bit
    /// ([`crate::task::TickTask::pulse_preset`]).
    fn add_pulse(&self, tau: &mut JointVec, t: f64) {
        tau[6] += self.exponential_pulse(t);
        tau[6] += self.table_pulse(t);
    }

    /// The command `tau_m` (N m, without gravity) at the start of the tick at time `t` (s),
    /// from the measured `q_s` (rad), `qd_s` (rad/s) and the latest joint-7 external-torque
    /// estimate `tau_ext_7` (N m). Advances the mode: M1 -> M2 at `T_b` (time), M2 -> M3 when
    /// `|tau_ext_7|` exceeds the threshold (0.1 N m). The external-torque estimate is used, not
    /// `tau_J`: `tau_J,7` carries gravity and the arm's inertial torques before impact (the
    /// hammer's weight alone loads joint 7 with about 1.3 N m), so it is never near zero.
    /// Allocation-free.
    pub fn command(
        &self,
        st: &mut ControllerState,
        t: f64,
        q_s: &JointVec,
        qd_s: &JointVec,
        tau_ext_7: f64,
    ) -> JointVec {
        let tm = &self.plan.timing;
        let p = &self.params;
        st.mode = match st.mode {
            Mode::M3 => Mode::M3,
            Mode::M2 if tau_ext_7.abs() > p.trigger_nm => {
                st.t_switch = Some(t);
                Mode::M3
            }
            _ if t >= tm.t_b => Mode::M2,
            _ if t >= tm.t_p => Mode::M1,
            _ => Mode::Positioning,
        };
        match st.mode {
            Mode::Positioning | Mode::M1 => {
                // Eq. (24).
                let (q_d, qd_d) = self.plan.desired(t);
                self.kp.component_mul(&(q_d - q_s)) + self.kd.component_mul(&(qd_d - qd_s))
            }
            Mode::M2 => {
                // Eq. (14).
                let (q_d, qd_d) = self.plan.desired(t);
                let mut tau =
                    self.kp.component_mul(&(q_d - q_s)) + self.kd.component_mul(&(qd_d - qd_s));
                self.add_pulse(&mut tau, t);
                tau
            }
            Mode::M3 => {
                let t_sw = st.t_switch.unwrap_or(t);
                let mut tau = match p.m3 {
                    M3Law::Zero => JointVec::zeros(),
                    M3Law::Lift => {
                        // Eq. (25), T_s = the actual switch time.
                        let j = match p.lift_point {
                            LiftPoint::Face => face_jacobian(&self.robot, &self.hammer, q_s),
                            LiftPoint::Flange => {
                                let k = Kinematics::new(&self.robot, q_s);
                                k.point_jacobian(&k.flange.translation.vector)
                            }
                        };
                        let lift = p.beta * (-p.zeta * (t - t_sw)).exp();
                        let span = tm.t_l - t_sw;
                        let ramp = if span > 0.0 {
                            ((t - t_sw) / span).clamp(0.0, 1.0)
                        } else {
                            1.0
                        };
                        let tau = (self.kp.component_mul(&(self.plan.q_ini - q_s))
                            - self.kd.component_mul(qd_s))
                            * ramp;
                        for i in 0..7 {
                            st.lift[i] = j[(2, i)] * lift;
                        }
                        tau + st.lift
                    }
                };
                if p.pulse_after_switch {
                    self.add_pulse(&mut tau, t);
                }
                tau
            }
        }
    }
}
