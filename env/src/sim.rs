//! The simulator: the rapier world driven through the torque interface at 1 kHz, with adaptive
//! physics substeps (coarse away from contact, fine around it).

use std::sync::Arc;

use crate::config::{ConfigFile, ConfigSource};
use crate::error::{Error, Result};
use crate::gearbox::{DEFAULT_CUTOFF_HZ, ExtTorqueEstimator, GearState, GearboxConfig, GearboxSet};
use crate::hammer::{HammerParams, MountKind};
use crate::loadcell::LoadCellParams;
use crate::model::{self, JointVec, Kinematics, RobotModel};
use crate::sim_params::{SimParams, TransmissionModel};
use crate::torque_interface::{TorqueInterface, TorqueInterfaceState};
use crate::world::{ContactProbe, World};

/// Everything constant about a simulated setup.
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// The bare FR3.
    pub robot: Arc<RobotModel>,
    /// The hammer.
    pub hammer: HammerParams,
    /// The load cell.
    pub loadcell: LoadCellParams,
    /// Stepping and torque interface.
    pub sim: SimParams,
    /// The joints' gearboxes and torque sensors (`configs/gearbox.toml`).
    pub gearbox: GearboxSet,
}

impl SimConfig {
    /// Loads every file from `source` (embedded defaults for missing files).
    pub fn load(source: &ConfigSource) -> Result<Self> {
        Ok(Self {
            robot: Arc::new(RobotModel::load(source)?),
            hammer: HammerParams::load(source)?,
            loadcell: LoadCellParams::load(source)?,
            sim: SimParams::load(source)?,
            gearbox: load_gearbox(source)?,
        })
    }

    /// The transmissions in use: the gearbox set, or all rigid when `sim.toml` says so.
    pub fn transmissions(&self) -> GearboxSet {
        match self.sim.joints.transmission {
            TransmissionModel::Gearbox => self.gearbox,
            TransmissionModel::Rigid => GearboxSet::all_rigid(),
        }
    }

    /// The embedded defaults.
    pub fn embedded() -> Self {
        Self::load(&ConfigSource::embedded()).expect("the embedded configs are valid")
    }
}

/// Loads `gearbox.toml`; errors name the file and the key.
pub fn load_gearbox(source: &ConfigSource) -> Result<GearboxSet> {
    let (file, cfg) = source.load::<GearboxConfig>("gearbox.toml")?;
    GearboxSet::from_config(&cfg).map_err(|e| match e {
        Error::Config { key, message, .. } => Error::Config { file, key, message },
        other => other,
    })
}

/// What one control tick produced.
#[derive(Clone, Copy, Debug, Default)]
pub struct TickOutput {
    /// Command after the torque interface (N m, without gravity).
    pub tau_cmd: JointVec,
    /// Measured link-side joint torque `tau_J` over the tick's last substep (N m, with gravity):
    /// the torque-sensor spring of each geared joint, the motor torque of a rigid one.
    pub tau_j: JointVec,
    /// Gravity torque `g(q)` of the arm with its load at the tick's start (N m).
    pub gravity: JointVec,
    /// External-torque estimate `tau_ext_hat_filtered` at the tick's end (N m): `tau_J` minus
    /// the model's expected `M(q) qdd + C(q, qd) qd + g(q)` (arm with its load; `qdd` the
    /// backward difference over the tick), first-order low-pass filtered (libfranka's signal of
    /// the same name; see [`ExtTorqueEstimator`]).
    pub tau_ext: JointVec,
    /// Largest load-cell reading within the tick (N).
    pub force_peak: f64,
    /// Load-cell reading at the end of the tick (N).
    pub force_end: f64,
    /// Load-cell impulse within the tick, of the positive reading (N s).
    pub impulse: f64,
    /// The part of `impulse` that belongs to the first load pulse of the episode: from the first
    /// reading above [`PULSE_THRESHOLD_N`] to the first reading below it after that, resolved
    /// at the physics substeps (N s).
    pub pulse_impulse: f64,
    /// Whether the tick was stepped finely.
    pub fine: bool,
}

/// Counters of physics work.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepCounts {
    /// Coarse physics steps.
    pub coarse: u64,
    /// Fine physics steps.
    pub fine: u64,
    /// Control ticks stepped finely.
    pub fine_ticks: u64,
    /// Physics steps of resting contact.
    pub contact: u64,
    /// Free-flight steps of the analytic integrator (no rapier step).
    pub flight: u64,
}

/// One classical Runge-Kutta step (RK4) of the arm's rigid-body dynamics
/// `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))` with `tau` held over the step.
fn rk4_step(
    m: &RobotModel,
    q: &JointVec,
    qd: &JointVec,
    tau: &JointVec,
    dt: f64,
) -> Option<(JointVec, JointVec)> {
    let f = |q: &JointVec, qd: &JointVec| model::forward_dynamics(m, q, qd, tau);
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

/// Threshold of the first load pulse (N).
pub const PULSE_THRESHOLD_N: f64 = 0.5;

/// Where the episode is with respect to its first load pulse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pulse {
    Before,
    Open,
    Done,
}

/// Below this load-cell reading (N) the plate counts as at rest for the free-flight path.
const PLATE_QUIET_N: f64 = 0.01;

/// The three step sizes of the adaptive stepping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StepKind {
    Coarse,
    Contact,
    Fine,
}

/// The simulator state for one episode, plus the constant configuration it was built from.
/// A clone continues bit-identically to the original.
#[derive(Clone)]
pub struct Sim {
    cfg: SimConfig,
    /// The arm with the hammer as its configured load (for gravity compensation).
    loaded: RobotModel,
    world: World,
    iface: TorqueInterface,
    iface_state: TorqueInterfaceState,
    gears: GearboxSet,
    gear_states: [GearState; 7],
    estimators: [ExtTorqueEstimator; 7],
    /// The arm's (q, qd) while the free-flight path integrates it; `None` while rapier does.
    flight: Option<(JointVec, JointVec)>,
    /// Whether the free-flight path may be used (rigid mount, enabled in `sim.toml`).
    flight_allowed: bool,
    pulse: Pulse,
    time: f64,
    tick: u64,
    fine_hold: u32,
    counts: StepCounts,
}

impl Sim {
    /// Builds the world for `cfg`; the arm starts at rest at q = 0.
    pub fn new(cfg: SimConfig) -> Result<Self> {
        let world = World::new(&cfg.robot, Some(&cfg.hammer), Some(&cfg.loadcell))?;
        let loaded = cfg.robot.with_payload(&cfg.hammer.inertial());
        let iface =
            TorqueInterface::new(&cfg.robot, cfg.sim.torque_interface, cfg.sim.control.period);
        let gears = cfg.transmissions();
        let flight_allowed =
            cfg.sim.stepping.free_flight && cfg.hammer.mount.kind == MountKind::Rigid;
        let gear_states = gears.initial_states(&[0.0; 7], &[0.0; 7]);
        Ok(Self {
            cfg,
            loaded,
            world,
            iface,
            iface_state: TorqueInterfaceState::default(),
            gears,
            gear_states,
            estimators: [ExtTorqueEstimator::new(DEFAULT_CUTOFF_HZ); 7],
            flight: None,
            flight_allowed,
            pulse: Pulse::Before,
            time: 0.0,
            tick: 0,
            fine_hold: 0,
            counts: StepCounts::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The arm model with the hammer as load (what the robot's gravity compensation uses).
    pub fn loaded_model(&self) -> &RobotModel {
        &self.loaded
    }

    /// The world (read-only).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Restarts at (`q`, `qd`) with the command history zeroed. The world is rebuilt, so that no
    /// solver state (warm starts, contact manifolds) carries over: a reset simulator and a fresh
    /// one give bit-identical episodes.
    pub fn reset(&mut self, q: &JointVec, qd: &JointVec) -> Result<()> {
        self.cfg.robot.check_position_limits(q)?;
        crate::error::check_finite("q", q.as_slice())?;
        crate::error::check_finite("qd", qd.as_slice())?;
        self.world = World::new(
            &self.cfg.robot,
            Some(&self.cfg.hammer),
            Some(&self.cfg.loadcell),
        )?;
        self.world.set_arm_state(q, qd);
        self.flight = None;
        self.pulse = Pulse::Before;
        // Gear springs preloaded to carry gravity at rest (the motors hold the arm).
        let g = model::gravity(&self.loaded, q);
        self.gear_states = self.gears.initial_states(&(*q).into(), &g.into());
        for e in &mut self.estimators {
            e.reset(0.0);
        }
        self.iface_state = TorqueInterfaceState::default();
        self.time = 0.0;
        self.tick = 0;
        self.fine_hold = 0;
        self.counts = StepCounts::default();
        Ok(())
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Control ticks done.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// Physics work so far.
    pub fn counts(&self) -> StepCounts {
        self.counts
    }

    /// Per-joint gear states (motor-side position `theta`, velocity, `tau_J`, friction).
    pub fn gear_states(&self) -> &[GearState; 7] {
        &self.gear_states
    }

    /// Joint positions (rad).
    pub fn q(&self) -> JointVec {
        self.flight.map_or_else(|| self.world.q(), |(q, _)| q)
    }

    /// Joint velocities (rad/s).
    pub fn qd(&self) -> JointVec {
        self.flight.map_or_else(|| self.world.qd(), |(_, qd)| qd)
    }

    /// Whether the arm is currently integrated by the free-flight path (not by rapier).
    pub fn in_flight(&self) -> bool {
        self.flight.is_some()
    }

    /// The head-plate probe, from the rapier world or, in free flight, from the analytic
    /// kinematics of the rigidly mounted hammer.
    fn probe(&self) -> Option<ContactProbe> {
        match self.flight {
            None => self.world.contact_probe(),
            Some((q, qd)) => {
                let k = Kinematics::new(&self.loaded, &q);
                let crown = k
                    .flange
                    .transform_point(&self.cfg.hammer.crown_center().into())
                    .coords;
                let lowest =
                    crown - self.world.loadcell_normal()? * self.cfg.hammer.head.face_crown_radius;
                let v = k.point_jacobian(&lowest).fixed_rows::<3>(0) * qd;
                self.world.probe_point(&crown, &v)
            }
        }
    }

    /// The step the next tick needs: fine when the head is predicted to reach the plate within
    /// the lookahead or head and plate are in fast relative motion; the contact step while the
    /// head rests on (or hovers within the margin of) the plate; coarse otherwise.
    fn choose_step(&self) -> StepKind {
        let Some(p) = self.probe() else {
            return StepKind::Coarse;
        };
        let s = &self.cfg.sim.stepping;
        let horizon = s.lookahead * self.cfg.sim.control.period;
        let near = p.gap - p.closing_speed.max(0.0) * horizon < s.gap_margin;
        let moving = p.closing_speed.abs() > s.settle_speed || p.plate_speed.abs() > s.settle_speed;
        match (near, moving) {
            (true, true) => StepKind::Fine,
            (true, false) => StepKind::Contact,
            _ => StepKind::Coarse,
        }
    }

    /// One control tick: the user command `tau_d` (N m, without gravity) goes through the torque
    /// interface, gravity compensation is added, and the world advances one control period.
    pub fn tick(&mut self, tau_d: &JointVec) -> Result<TickOutput> {
        let q = self.q();
        let qd_start = self.qd();
        let gravity = model::gravity(&self.loaded, &q);
        let tau_cmd = self.iface.apply(&mut self.iface_state, tau_d);
        let tau = if self.cfg.sim.torque_interface.gravity_compensation {
            tau_cmd + gravity
        } else {
            tau_cmd
        };
        let mut kind = self.choose_step();
        if kind == StepKind::Fine {
            self.fine_hold = self.cfg.sim.stepping.hold_ticks + 1;
        }
        if self.fine_hold > 0 {
            kind = StepKind::Fine;
        }
        self.fine_hold = self.fine_hold.saturating_sub(1);
        let fine = kind == StepKind::Fine;
        let st = &self.cfg.sim.stepping;
        let dt = match kind {
            StepKind::Fine => st.fine_dt,
            StepKind::Contact => st.contact_dt,
            StepKind::Coarse => st.coarse_dt,
        };
        let n = (self.cfg.sim.control.period / dt).round() as u32;
        let mut out = TickOutput {
            tau_cmd,
            gravity,
            fine,
            ..Default::default()
        };
        let mut f_prev = self.world.loadcell_force();
        let tau_m: [f64; 7] = tau.into();
        let mut tau_j = JointVec::zeros();
        // Free flight: nothing near the plate, the plate at rest, a rigid mount. The arm's own
        // dynamics need no rapier step then: the analytic model integrates it (RK4 on
        // M(q) qdd = tau_J - C qd - g, the dynamics the world is tested to reproduce).
        let plate_quiet = f_prev.abs() < PLATE_QUIET_N;
        let flight_ok = kind == StepKind::Coarse && self.flight_allowed && plate_quiet;
        if flight_ok && self.flight.is_none() {
            self.flight = Some((self.world.q(), self.world.qd()));
        } else if !flight_ok {
            if let Some((q, qd)) = self.flight.take() {
                self.world.set_arm_joints(&q, &qd);
            }
        }
        if let Some((q, qd)) = self.flight.as_mut() {
            for _ in 0..n {
                tau_j = JointVec::from(self.gears.step_all(
                    &mut self.gear_states,
                    &tau_m,
                    &(*q).into(),
                    &(*qd).into(),
                    dt,
                ));
                (*q, *qd) =
                    rk4_step(&self.loaded, q, qd, &tau_j, dt).ok_or_else(|| Error::Diverged {
                        time_s: self.time,
                        detail: "the mass matrix lost positive definiteness".into(),
                    })?;
            }
            self.counts.flight += n as u64;
        }
        for _ in 0..if self.flight.is_some() { 0 } else { n } {
            let (q, qd) = (self.world.q(), self.world.qd());
            tau_j = JointVec::from(self.gears.step_all(
                &mut self.gear_states,
                &tau_m,
                &q.into(),
                &qd.into(),
                dt,
            ));
            self.world.step(&tau_j, dt);
            let f = self.world.loadcell_force();
            out.force_peak = out.force_peak.max(f);
            let di = 0.5 * (f_prev.max(0.0) + f.max(0.0)) * dt;
            out.impulse += di;
            if self.pulse == Pulse::Before && f > PULSE_THRESHOLD_N {
                self.pulse = Pulse::Open;
            }
            if self.pulse == Pulse::Open {
                out.pulse_impulse += di;
                if f < PULSE_THRESHOLD_N {
                    self.pulse = Pulse::Done;
                }
            }
            f_prev = f;
        }
        match kind {
            _ if self.flight.is_some() => {}
            StepKind::Fine => {
                self.counts.fine += n as u64;
                self.counts.fine_ticks += 1;
            }
            StepKind::Contact => self.counts.contact += n as u64,
            StepKind::Coarse => self.counts.coarse += n as u64,
        }
        self.tick += 1;
        self.time = self.tick as f64 * self.cfg.sim.control.period;
        out.force_end = f_prev;
        out.tau_j = tau_j;
        let period = self.cfg.sim.control.period;
        let (q1, qd1) = (self.q(), self.qd());
        let expected = model::rnea(&self.loaded, &q1, &qd1, &((qd1 - qd_start) / period));
        for i in 0..7 {
            out.tau_ext[i] = self.estimators[i].update(tau_j[i], expected[i], period);
        }
        let flight_finite = self
            .flight
            .is_none_or(|(q, qd)| q.iter().chain(qd.iter()).all(|v| v.is_finite()));
        let gears_finite = tau_j.iter().all(|v| v.is_finite())
            && self
                .gear_states
                .iter()
                .all(|g| g.theta.is_finite() && g.dtheta.is_finite());
        if !flight_finite || !gears_finite || !self.world.is_finite() {
            return Err(Error::Diverged {
                time_s: self.time,
                detail: "non-finite joint state, gear state, tau_J or load-cell force".into(),
            });
        }
        Ok(out)
    }
}
