//! A 1-DOF bench of joint 7: motor, gear, torque-sensor spring and the hammer as a rotating
//! cart (the paper's Fig. 1), PD-controlled at 1 kHz through libfranka's rate limiter, hit by
//! an impulsive external torque: the research harness of `hammer gearbox-demo` and of its tests
//! (`gearbox_bench/tests`), on the core's gear model ([`hammer_env::gearbox`]) but outside the
//! core library (it has its own PD loop and rate limiter, which the simulator does not use).
//!
//! Coordinates: hammer (link) angle `p` (rad) about joint 7, positive in the hammer-*lifting*
//! direction, which is also the direction of the impact torque on the hammer and of the
//! feedforward pulse. The spring is compressed by the impact, so the reaction shows as a
//! negative `tau_J`; peaks are reported as `max |tau_J|` from the impact's onset on.
//!
//! The step is fully implicit (hammer, spring and gear together, the research note's steps
//! 1-5): the hammer's new velocity is affine in the motor velocity, so the sensor torque is
//! `tau_J = c0 + b v` and [`GearParams::step_affine`] solves the friction inclusion exactly.

use serde::Serialize;

use hammer_env::gearbox::{GearParams, GearState};

/// How the impact is applied to the hammer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Impact {
    /// Prescribed half-sine torque pulse on the hammer from the planned hit time `T_h`:
    /// the same impact in every run ("at equal impact").
    ForcePulse {
        /// Angular impulse (N m s); 0.19 = a 0.75 N s hit at a 0.25 m lever.
        impulse: f64,
        /// Duration (s).
        duration: f64,
    },
    /// The head, carried down by the wrist (a translating mass, `approach_speed` at `T_h`),
    /// hits a compression-only load-cell spring at `T_h`; the pulse's pre-move changes the hit.
    /// The contact force decelerates the wrist (`wrist_mass ddx = -F`) and lifts the hammer
    /// (torque `lever F`); the inertial coupling between the two is neglected.
    LoadCell {
        /// Load-cell stiffness (N/m).
        stiffness: f64,
        /// Lever from joint 7 to the head's contact point (m).
        lever: f64,
        /// Closing speed of the wrist toward the load cell (m/s).
        approach_speed: f64,
        /// Effective translating mass of the wrist with the hammer (kg); the 1-DOF study used
        /// about 4; `f64::INFINITY` prescribes the wrist's motion.
        wrist_mass: f64,
    },
}

/// How the feedforward pulse reaches the motor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PulseMode {
    /// libfranka's rate limiter on (1 N m per tick from the last sent command), as on the
    /// paper's hardware.
    LimiterOn,
    /// No rate limiter (torque clip only).
    LimiterOff,
    /// Limiter on, but from the first tick at or after `T_h` the command is that of a shadow
    /// controller that never had the pulse (same measurements, same limiter): removes the
    /// limiter's after-impact tail, keeps the pre-impact move.
    TailCut,
}

/// Gear settings compared in the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FrictionSetting {
    /// `mu = 0`.
    Frictionless,
    /// The base parameters as given (nominal back-drivable gear).
    Nominal,
    /// The base `alpha_i` with `alpha_o = 1.2` (self-locking, as in the 1-DOF study).
    SelfLocking,
    /// Motor side locked (`dtheta = 0`): only the sensor spring is compliant.
    Locked,
}

impl FrictionSetting {
    /// All four settings.
    pub const ALL: [FrictionSetting; 4] = [
        FrictionSetting::Frictionless,
        FrictionSetting::Nominal,
        FrictionSetting::SelfLocking,
        FrictionSetting::Locked,
    ];

    /// The base gear modified for this setting.
    pub fn apply(self, base: &GearParams) -> GearParams {
        match self {
            FrictionSetting::Frictionless => GearParams { mu: 0.0, ..*base },
            FrictionSetting::Nominal => *base,
            FrictionSetting::SelfLocking => base.with_alphas(base.alpha_i(), 1.2),
            FrictionSetting::Locked => GearParams {
                locked: true,
                ..*base
            },
        }
    }

    /// Lower-case name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            FrictionSetting::Frictionless => "frictionless",
            FrictionSetting::Nominal => "nominal",
            FrictionSetting::SelfLocking => "self_locking",
            FrictionSetting::Locked => "locked",
        }
    }
}

impl PulseMode {
    /// Lower-case name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            PulseMode::LimiterOn => "limiter_on",
            PulseMode::LimiterOff => "limiter_off",
            PulseMode::TailCut => "tail_cut",
        }
    }
}

impl Impact {
    /// Lower-case name used in tables.
    pub fn name(&self) -> &'static str {
        match self {
            Impact::ForcePulse { .. } => "force_pulse",
            Impact::LoadCell { .. } => "load_cell",
        }
    }
}

/// The bench: plant, controller and timing. All angles/torques about joint 7.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bench1Dof {
    /// Gear and sensor of joint 7.
    pub gear: GearParams,
    /// Hammer inertia about joint 7 (kg m^2); 0.5 kg head at 0.25 m: 0.03125.
    pub hammer_inertia: f64,
    /// The impact.
    pub impact: Impact,
    /// PD stiffness on the link angle (N m/rad), Table I joint 7: 600.
    pub kp: f64,
    /// PD damping on the link velocity (N m s/rad), Table I joint 7: 8.
    pub kd: f64,
    /// Command clip (N m): 12 on joints 5-7.
    pub tau_max: f64,
    /// Rate limit (N m per control tick): 1.0 (1000 N m/s at 1 kHz).
    pub max_delta_per_tick: f64,
    /// Control period (s), zero-order hold: 1e-3.
    pub control_dt: f64,
    /// Physics step (s): 2e-6 (a divisor of `control_dt`; peak `tau_J` within 1 % of the
    /// half-step value with the 3e6 N/m load cell).
    pub dt: f64,
    /// Planned hit time `T_h` from the run's start (s); a multiple of `control_dt`.
    pub t_hit: f64,
    /// Simulated time after `T_h` (s).
    pub t_after: f64,
    /// Pulse sharpness `gamma` (1/s): 420.
    pub gamma: f64,
}

impl Default for Bench1Dof {
    fn default() -> Self {
        Self {
            gear: GearParams::default(),
            hammer_inertia: 0.5 * 0.25 * 0.25,
            impact: Impact::ForcePulse {
                impulse: 0.19,
                duration: 1.0e-3,
            },
            kp: 600.0,
            kd: 8.0,
            tau_max: 12.0,
            max_delta_per_tick: 1.0,
            control_dt: 1.0e-3,
            dt: 2.0e-6,
            t_hit: 0.030,
            t_after: 0.030,
            gamma: 420.0,
        }
    }
}

/// State of the bench: hammer angle/velocity and the gear.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BenchState {
    /// Hammer (link) angle `p` (rad).
    pub p: f64,
    /// Hammer velocity (rad/s).
    pub w: f64,
    /// Gear and sensor state.
    pub gear: GearState,
}

/// Total mechanical energy (J): hammer, gear inertia and sensor spring.
pub fn energy(gear: &GearParams, hammer_inertia: f64, s: &BenchState) -> f64 {
    let x = s.gear.theta - s.p;
    0.5 * hammer_inertia * s.w * s.w
        + 0.5 * gear.inertia_total() * s.gear.dtheta * s.gear.dtheta
        + 0.5 * gear.stiffness * x * x
}

/// One fully implicit step of hammer + spring + gear over `dt` (s), motor torque `tau_m`
/// (N m) and an external torque on the hammer affine in its new velocity,
/// `tau_ext = fe0 - fe1 w` (N m, `fe1 >= 0` N m s/rad). Returns `tau_J` (N m).
pub fn step_implicit(
    gear: &GearParams,
    hammer_inertia: f64,
    s: &mut BenchState,
    tau_m: f64,
    fe0: f64,
    fe1: f64,
    dt: f64,
) -> f64 {
    let c = gear.stiffness * dt + gear.damping;
    let s0 = gear.stiffness * (s.gear.theta - s.p);
    // Hammer: J (w - w0)/dt = fe0 - fe1 w + s0 + c (v - w)  =>  w = a_w + b_w v.
    let den = hammer_inertia / dt + fe1 + c;
    let a_w = (hammer_inertia * s.w / dt + fe0 + s0) / den;
    let b_w = c / den;
    let tau_j = gear.step_affine(&mut s.gear, tau_m, s0 - c * a_w, c * (1.0 - b_w), dt);
    s.w = a_w + b_w * s.gear.dtheta;
    s.p += dt * s.w;
    tau_j
}

/// libfranka's rate limiter on one joint: the sent command moves from `last` toward
/// `desired` by at most `max_delta` (N m per tick).
#[inline]
pub fn limit_rate(desired: f64, last: f64, max_delta: f64) -> f64 {
    last + (desired - last).clamp(-max_delta, max_delta)
}

/// Outcome of one bench run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchRun {
    /// `max |tau_J|` from the impact's onset to the end (N m).
    pub peak_tau_j: f64,
    /// Largest sent command (N m).
    pub peak_cmd: f64,
    /// Sent command in effect at the impact's onset (N m).
    pub cmd_at_contact: f64,
    /// Time after the onset until the sent command first drops to zero or below (s): the
    /// limiter's after-impact tail of the pulse (the full window if it never does).
    pub tail: f64,
    /// Angular impulse delivered by the impact (N m s).
    pub impulse: f64,
    /// Hammer velocity at the onset (rad/s).
    pub hammer_speed_at_contact: f64,
    /// Motor velocity `dtheta` at the onset (rad/s).
    pub motor_speed_at_contact: f64,
    /// Onset of the impact (s from the run's start).
    pub t_contact: f64,
}

/// A sample of a traced run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceSample {
    /// Time (s).
    pub t: f64,
    /// Hammer angle (rad).
    pub p: f64,
    /// Motor angle `theta` (rad).
    pub theta: f64,
    /// Sensor torque `tau_J` (N m).
    pub tau_j: f64,
    /// Sent command (N m).
    pub tau_cmd: f64,
    /// External torque on the hammer (N m).
    pub tau_ext: f64,
    /// Mesh friction torque (N m).
    pub tau_f: f64,
}

impl Bench1Dof {
    /// The desired pulse `alpha exp(-gamma |t - (T_h - margin)|)` (N m) at time `t` (s).
    pub fn pulse(&self, alpha: f64, margin: f64, t: f64) -> f64 {
        alpha * (-self.gamma * (t - (self.t_hit - margin)).abs()).exp()
    }

    /// Runs the bench with gear `gear`, pulse peak `alpha` (N m) and margin (s).
    pub fn run(&self, gear: &GearParams, mode: PulseMode, alpha: f64, margin: f64) -> BenchRun {
        self.run_impl(gear, mode, alpha, margin, |_| {})
    }

    /// [`Bench1Dof::run`] recording every `every`-th physics step.
    pub fn run_traced(
        &self,
        gear: &GearParams,
        mode: PulseMode,
        alpha: f64,
        margin: f64,
        every: usize,
    ) -> (BenchRun, Vec<TraceSample>) {
        let mut trace = Vec::new();
        let mut n = 0usize;
        let run = self.run_impl(gear, mode, alpha, margin, |s| {
            if n % every.max(1) == 0 {
                trace.push(s);
            }
            n += 1;
        });
        (run, trace)
    }

    fn run_impl(
        &self,
        gear: &GearParams,
        mode: PulseMode,
        alpha: f64,
        margin: f64,
        mut record: impl FnMut(TraceSample),
    ) -> BenchRun {
        let sub = (self.control_dt / self.dt).round().max(1.0) as usize;
        let dt = self.control_dt / sub as f64;
        let ticks = ((self.t_hit + self.t_after) / self.control_dt).round() as usize;
        let hit_tick = (self.t_hit / self.control_dt).round() as usize;
        let mut s = BenchState {
            gear: gear.initial_state(0.0, 0.0),
            ..BenchState::default()
        };
        let (mut sent, mut shadow) = (0.0_f64, 0.0_f64);
        let delta = match mode {
            PulseMode::LimiterOff => f64::INFINITY,
            _ => self.max_delta_per_tick,
        };
        let mut out = BenchRun {
            peak_tau_j: 0.0,
            peak_cmd: 0.0,
            cmd_at_contact: f64::NAN,
            tail: 0.0,
            impulse: 0.0,
            hammer_speed_at_contact: f64::NAN,
            motor_speed_at_contact: f64::NAN,
            t_contact: f64::NAN,
        };
        let mut t_tail_end = f64::NAN;
        // Load cell: wrist position relative to contact (m, + = into the cell) and speed (m/s).
        let (mut x_w, mut u_w) = match self.impact {
            Impact::LoadCell { approach_speed, .. } => {
                (-approach_speed * self.t_hit, approach_speed)
            }
            Impact::ForcePulse { .. } => (0.0, 0.0),
        };
        for tick in 0..ticks {
            let t_tick = tick as f64 * self.control_dt;
            let pd = -self.kp * s.p - self.kd * s.w;
            let clip = |x: f64| x.clamp(-self.tau_max, self.tau_max);
            shadow = limit_rate(clip(pd), shadow, delta);
            let with_pulse = limit_rate(clip(pd + self.pulse(alpha, margin, t_tick)), sent, delta);
            sent = if mode == PulseMode::TailCut && tick >= hit_tick {
                shadow
            } else {
                with_pulse
            };
            out.peak_cmd = out.peak_cmd.max(sent);
            let in_contact_phase = !out.t_contact.is_nan();
            if in_contact_phase && t_tail_end.is_nan() && sent <= 0.0 {
                t_tail_end = t_tick;
            }
            for k in 0..sub {
                let t0 = t_tick + k as f64 * dt;
                let (fe0, fe1) = self.impact_affine(&s, x_w, u_w, t0, dt);
                if out.t_contact.is_nan() && (fe0 > 0.0 || fe1 > 0.0) {
                    out.t_contact = t0;
                    out.cmd_at_contact = sent;
                    out.hammer_speed_at_contact = s.w;
                    out.motor_speed_at_contact = s.gear.dtheta;
                    if sent <= 0.0 {
                        t_tail_end = t0;
                    }
                }
                let tau_j = step_implicit(gear, self.hammer_inertia, &mut s, sent, fe0, fe1, dt);
                let tau_ext = fe0 - fe1 * s.w;
                out.impulse += dt * tau_ext;
                if let Impact::LoadCell {
                    lever, wrist_mass, ..
                } = self.impact
                {
                    u_w -= dt * tau_ext / lever / wrist_mass;
                    x_w += dt * u_w;
                }
                if !out.t_contact.is_nan() {
                    out.peak_tau_j = out.peak_tau_j.max(tau_j.abs());
                }
                record(TraceSample {
                    t: t0 + dt,
                    p: s.p,
                    theta: s.gear.theta,
                    tau_j,
                    tau_cmd: sent,
                    tau_ext,
                    tau_f: s.gear.tau_f,
                });
            }
        }
        let t_end = ticks as f64 * self.control_dt;
        if !out.t_contact.is_nan() {
            out.tail = if t_tail_end.is_nan() {
                t_end
            } else {
                t_tail_end
            } - out.t_contact;
            out.tail = out.tail.max(0.0);
        }
        out
    }

    /// The impact torque over the step starting at `t0`, as `fe0 - fe1 w_new` (N m), given the
    /// wrist position `x_w` (m) and speed `u_w` (m/s) at the step's start.
    fn impact_affine(&self, s: &BenchState, x_w: f64, u_w: f64, t0: f64, dt: f64) -> (f64, f64) {
        match self.impact {
            Impact::ForcePulse { impulse, duration } => {
                let tm = t0 + 0.5 * dt - self.t_hit;
                if tm > 0.0 && tm < duration {
                    let amp = std::f64::consts::PI * impulse / (2.0 * duration);
                    (amp * (std::f64::consts::PI * tm / duration).sin(), 0.0)
                } else {
                    (0.0, 0.0)
                }
            }
            Impact::LoadCell {
                stiffness,
                lever,
                wrist_mass,
                ..
            } => {
                // Penetration at the step's end, implicit in the new wrist and hammer velocities:
                // F = k (pen0 + dt (u - lever w)), u = u_w - dt F / M  =>  F = kappa (...).
                let pen0 = x_w - lever * s.p;
                let pen_pred = pen0 + dt * (u_w - lever * s.w);
                if pen_pred > 0.0 {
                    let kappa = stiffness / (1.0 + stiffness * dt * dt / wrist_mass);
                    (
                        lever * kappa * (pen0 + dt * u_w),
                        lever * lever * kappa * dt,
                    )
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }
}

/// One row of [`pulse_sweep`]: a (setting, mode, alpha, margin) run against its no-pulse
/// baseline (same setting and mode, `alpha = 0`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// Impact model name (`force_pulse`, `load_cell`).
    pub impact: String,
    /// Friction setting name.
    pub setting: String,
    /// Pulse mode name.
    pub mode: String,
    /// Pulse peak `alpha` (N m).
    #[serde(rename = "alpha_Nm")]
    pub alpha_nm: f64,
    /// Timing margin `T_h,margin` (ms).
    pub margin_ms: f64,
    /// Peak `|tau_J|` after the impact's onset (N m).
    #[serde(rename = "peak_tau_J_Nm")]
    pub peak_tau_j_nm: f64,
    /// The same without the pulse (N m).
    #[serde(rename = "baseline_peak_tau_J_Nm")]
    pub baseline_peak_tau_j_nm: f64,
    /// `100 (1 - peak / baseline)` (%): positive = attenuation.
    pub attenuation_pct: f64,
    /// Largest sent command (N m).
    #[serde(rename = "peak_cmd_Nm")]
    pub peak_cmd_nm: f64,
    /// Sent command at the impact's onset (N m).
    #[serde(rename = "cmd_at_contact_Nm")]
    pub cmd_at_contact_nm: f64,
    /// Limiter tail after the onset (ms).
    pub tail_ms: f64,
    /// Delivered angular impulse (N m s).
    #[serde(rename = "impulse_Nms")]
    pub impulse_nms: f64,
    /// Change of the delivered impulse against the baseline (%).
    pub impulse_change_pct: f64,
    /// Hammer velocity at the onset (rad/s).
    pub hammer_speed_at_contact_rad_s: f64,
}

impl SweepRow {
    /// CSV header matching [`SweepRow::csv_line`].
    pub const CSV_HEADER: &'static str = "impact,setting,mode,alpha_Nm,margin_ms,peak_tau_J_Nm,baseline_peak_tau_J_Nm,attenuation_pct,peak_cmd_Nm,cmd_at_contact_Nm,tail_ms,impulse_Nms,impulse_change_pct,hammer_speed_at_contact_rad_s";

    /// The row as one CSV line (no newline).
    pub fn csv_line(&self) -> String {
        format!(
            "{},{},{},{},{},{:.6},{:.6},{:.4},{:.6},{:.6},{:.3},{:.6},{:.4},{:.6}",
            self.impact,
            self.setting,
            self.mode,
            self.alpha_nm,
            self.margin_ms,
            self.peak_tau_j_nm,
            self.baseline_peak_tau_j_nm,
            self.attenuation_pct,
            self.peak_cmd_nm,
            self.cmd_at_contact_nm,
            self.tail_ms,
            self.impulse_nms,
            self.impulse_change_pct,
            self.hammer_speed_at_contact_rad_s
        )
    }
}

/// Peak sensor torque against pulse amplitude `alphas` (N m) and margins `margins_ms` (ms),
/// for each friction setting and pulse mode, each against its no-pulse baseline.
pub fn pulse_sweep(
    bench: &Bench1Dof,
    settings: &[FrictionSetting],
    modes: &[PulseMode],
    alphas: &[f64],
    margins_ms: &[f64],
) -> Vec<SweepRow> {
    let mut rows = Vec::new();
    for &setting in settings {
        let gear = setting.apply(&bench.gear);
        for &mode in modes {
            let base = bench.run(&gear, mode, 0.0, 0.0);
            for &alpha in alphas {
                for &margin_ms in margins_ms {
                    let r = bench.run(&gear, mode, alpha, margin_ms * 1e-3);
                    rows.push(SweepRow {
                        impact: bench.impact.name().to_owned(),
                        setting: setting.name().to_owned(),
                        mode: mode.name().to_owned(),
                        alpha_nm: alpha,
                        margin_ms,
                        peak_tau_j_nm: r.peak_tau_j,
                        baseline_peak_tau_j_nm: base.peak_tau_j,
                        attenuation_pct: 100.0 * (1.0 - r.peak_tau_j / base.peak_tau_j),
                        peak_cmd_nm: r.peak_cmd,
                        cmd_at_contact_nm: r.cmd_at_contact,
                        tail_ms: 1e3 * r.tail,
                        impulse_nms: r.impulse,
                        impulse_change_pct: 100.0 * (r.impulse / base.impulse - 1.0),
                        hammer_speed_at_contact_rad_s: r.hammer_speed_at_contact,
                    });
                }
            }
        }
    }
    rows
}
