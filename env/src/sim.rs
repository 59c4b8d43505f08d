//! The simulator: the world driven through the torque interface at 1 kHz, with adaptive physics
//! substeps (coarse away from contact, fine around it). The world is the reduced-coordinate one
//! ([`crate::reduced`]) for a rigidly mounted hammer, or the rapier [`World`].

use std::sync::Arc;

use crate::config::{ConfigFile, ConfigSource};
use crate::controller::Gains;
use crate::error::{Error, Result};
use crate::gearbox::{DEFAULT_CUTOFF_HZ, ExtTorqueEstimator, GearState, GearboxConfig, GearboxSet};
use crate::hammer::{HammerParams, MountKind};
use crate::loadcell::LoadCellParams;
use crate::model::{self, JointVec, Kinematics, RobotModel};
use crate::reduced::{
    ContactGeometry, GripModel, GripWorld, PlateFlow, ReducedDynamics, ReducedWorld, rk4_arm,
};
use crate::sim_params::{Integrator, SimParams, Stepping, TransmissionModel};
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
    /// The controller's joint PD gains, Table I (`configs/gains.toml`).
    pub gains: Gains,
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
            gains: Gains::load(source)?,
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
    /// Head-plate contacts that began within the tick: physics substeps that pushed the head
    /// against the plate (the gap closed) after one that did not.
    pub touches: u32,
    /// Times (s, from the tick's start) at the end of the substeps where the tick's first
    /// [`MAX_EVENTS`] contacts began (the rest zero).
    pub touch_at: [f64; MAX_EVENTS],
    /// Separations within the tick: substeps without contact after one with.
    pub separations: u32,
    /// Times (s, from the tick's start) at the end of the substeps of the first [`MAX_EVENTS`]
    /// separations (the rest zero).
    pub separation_at: [f64; MAX_EVENTS],
    /// Whether the head touches the plate at the tick's end.
    pub touching: bool,
}

/// Contact events (touches, separations) per tick whose times [`TickOutput`] keeps.
pub const MAX_EVENTS: usize = 4;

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

impl StepKind {
    fn dt(self, s: &Stepping) -> f64 {
        match self {
            StepKind::Coarse => s.coarse_dt,
            StepKind::Contact => s.contact_dt,
            StepKind::Fine => s.fine_dt,
        }
    }
}

/// `tau_J` (N m) of every joint after one gear step of `dt` (s) under the motor torques `tau_m`
/// (N m) at the link state (`q`, `qd`).
fn gear_step(
    gears: &GearboxSet,
    states: &mut [GearState; 7],
    tau_m: &[f64; 7],
    q: &JointVec,
    qd: &JointVec,
    dt: f64,
) -> JointVec {
    JointVec::from(gears.step_all(states, tau_m, &(*q).into(), &(*qd).into(), dt))
}

/// Flight steps per coarse step of world `W` while an impact rings: `stepping.ring_substeps`,
/// but never fewer than its own flight integrator's.
fn ring_substeps<W: ReducedDynamics>(stepping: &Stepping) -> u32 {
    stepping.ring_substeps.max(W::FLIGHT_SUBSTEPS)
}

/// The error of a mass matrix that lost positive definiteness at `time_s` (s).
fn lost_definiteness(time_s: f64) -> Error {
    Error::Diverged {
        time_s,
        detail: "the mass matrix lost positive definiteness".into(),
    }
}

/// The physics behind the ticks. (One per simulator, built at reset and never moved in the hot
/// path, so the reduced world's few hundred bytes stay inline.)
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
enum Physics {
    /// The rapier world. `flight` holds the arm's (q, qd) while the free-flight path integrates
    /// it (RK4 on the model, rigid mount, plate at rest); `None` while rapier does.
    Rapier {
        world: Box<World>,
        flight: Option<(JointVec, JointVec)>,
        /// The torque sensors are rapier's implicit joint springs ([`World::step_sensed`]; a
        /// compliant mount), not explicit torques.
        implicit_sensors: bool,
    },
    /// The rigid-mount world in reduced coordinates ([`crate::reduced`]), with the plate's
    /// flows for the coarse (flight), contact, fine and ringing-flight steps.
    Reduced {
        state: ReducedWorld,
        geometry: ContactGeometry,
        flows: [PlateFlow; 4],
    },
    /// The gripped hammer in reduced coordinates ([`crate::reduced::GripWorld`]): the arm plus the
    /// grip angle, with the plate's flows.
    Grip {
        state: GripWorld,
        model: Arc<GripModel>,
        geometry: ContactGeometry,
        flows: [PlateFlow; 4],
    },
}

/// Below this gap (m) the head counts as touching the plate: a contact begins when the gap
/// closes (the reduced worlds: a substep with a contact impulse; the rapier world: the gap of its
/// body poses below this) and ends when the gap opens past it, so that the few-microsecond
/// separations of a head chattering on the plate within one hit do not count as new contacts.
pub const TOUCH_GAP_M: f64 = 1.0e-5;

/// The running tally of the load-cell signal and the head-plate contact over one tick.
struct ForceTally<'a> {
    out: &'a mut TickOutput,
    pulse: &'a mut Pulse,
    f_prev: f64,
    /// Whether the head touched the plate at the end of the last substep (carried across ticks).
    touching: &'a mut bool,
    /// Time since the tick's start (s).
    elapsed: f64,
}

impl<'a> ForceTally<'a> {
    /// A tally into `out` from the reading `f_prev` (N) and the contact state `touching`.
    fn new(
        out: &'a mut TickOutput,
        pulse: &'a mut Pulse,
        f_prev: f64,
        touching: &'a mut bool,
    ) -> Self {
        Self {
            out,
            pulse,
            f_prev,
            touching,
            elapsed: 0.0,
        }
    }

    /// Adds the reading `f` (N) at the end of a step of `dt` (s) in which the head touched the
    /// plate or not (`touch`).
    fn add(&mut self, f: f64, dt: f64, touch: bool) {
        self.elapsed += dt;
        let out = &mut *self.out;
        if touch && !*self.touching {
            if let Some(at) = out.touch_at.get_mut(out.touches as usize) {
                *at = self.elapsed;
            }
            out.touches += 1;
        } else if !touch && *self.touching {
            if let Some(at) = out.separation_at.get_mut(out.separations as usize) {
                *at = self.elapsed;
            }
            out.separations += 1;
        }
        *self.touching = touch;
        self.out.touching = touch;
        self.out.force_peak = self.out.force_peak.max(f);
        let di = 0.5 * (self.f_prev.max(0.0) + f.max(0.0)) * dt;
        self.out.impulse += di;
        if *self.pulse == Pulse::Before && f > PULSE_THRESHOLD_N {
            *self.pulse = Pulse::Open;
        }
        if *self.pulse == Pulse::Open {
            self.out.pulse_impulse += di;
            if f < PULSE_THRESHOLD_N {
                *self.pulse = Pulse::Done;
            }
        }
        self.f_prev = f;
    }
}

/// The simulator state for one episode, plus the constant configuration it was built from.
/// A clone continues bit-identically to the original.
#[derive(Clone)]
pub struct Sim {
    cfg: SimConfig,
    /// The arm with the hammer as its configured load (for gravity compensation, and the
    /// dynamics of the reduced world).
    loaded: RobotModel,
    physics: Physics,
    iface: TorqueInterface,
    iface_state: TorqueInterfaceState,
    gears: GearboxSet,
    gear_states: [GearState; 7],
    estimators: [ExtTorqueEstimator; 7],
    /// Whether the free-flight path may be used by the rapier integrator (rigid mount,
    /// `free_flight` in `sim.toml`).
    flight_allowed: bool,
    /// Whether the last tick ran on the flight (RK4) integrator.
    flying: bool,
    pulse: Pulse,
    /// Whether the head touched the plate at the end of the last physics substep.
    touching: bool,
    time: f64,
    tick: u64,
    fine_hold: u32,
    /// The flight takes the finer ringing step until this time (s): `stepping.ring_time` after
    /// the last fine or contact tick.
    ring_until: f64,
    counts: StepCounts,
    /// `g(q)` of the loaded arm at the joint angles where the last tick ended (computed there
    /// beside the estimator's inverse dynamics, from the same joint transforms): the next tick's
    /// gravity compensation when it starts at those angles (bit for bit).
    gravity_at: Option<(JointVec, JointVec)>,
}

impl Sim {
    /// Builds the world for `cfg`; the arm starts at rest at q = 0.
    pub fn new(cfg: SimConfig) -> Result<Self> {
        let loaded = cfg.robot.with_payload(&cfg.hammer.inertial());
        let physics = Self::build_physics(&cfg, &loaded, &JointVec::zeros(), &JointVec::zeros())?;
        let iface =
            TorqueInterface::new(&cfg.robot, cfg.sim.torque_interface, cfg.sim.control.period);
        let gears = cfg.transmissions();
        let flight_allowed =
            cfg.sim.stepping.free_flight && cfg.hammer.mount.kind == MountKind::Rigid;
        let gear_states = gears.initial_states(&[0.0; 7], &[0.0; 7]);
        Ok(Self {
            cfg,
            loaded,
            physics,
            iface,
            iface_state: TorqueInterfaceState::default(),
            gears,
            gear_states,
            estimators: [ExtTorqueEstimator::new(DEFAULT_CUTOFF_HZ); 7],
            flight_allowed,
            flying: false,
            pulse: Pulse::Before,
            touching: false,
            time: 0.0,
            tick: 0,
            fine_hold: 0,
            ring_until: f64::NEG_INFINITY,
            counts: StepCounts::default(),
            gravity_at: None,
        })
    }

    /// The physics for `cfg` at (`q`, `qd`), plate at rest: the reduced world (rigid or gripped
    /// hammer) unless `sim.toml` asks for rapier.
    fn build_physics(
        cfg: &SimConfig,
        loaded: &RobotModel,
        q: &JointVec,
        qd: &JointVec,
    ) -> Result<Physics> {
        let rigid = cfg.hammer.mount.kind == MountKind::Rigid;
        if cfg.sim.stepping.integrator == Integrator::Reduced {
            let geometry = ContactGeometry::new(&cfg.hammer, &cfg.loadcell, &loaded.gravity);
            let s = &cfg.sim.stepping;
            let flows = |flight: u32, ring: u32| {
                [
                    s.coarse_dt / f64::from(flight),
                    s.contact_dt,
                    s.fine_dt,
                    s.coarse_dt / f64::from(ring),
                ]
                .map(|dt| geometry.flow(dt))
            };
            if rigid {
                return Ok(Physics::Reduced {
                    state: ReducedWorld::new(&geometry, q, qd),
                    flows: flows(ReducedWorld::FLIGHT_SUBSTEPS, ReducedWorld::FLIGHT_SUBSTEPS),
                    geometry,
                });
            }
            let model = Arc::new(GripModel {
                flight_scheme: s.grip_flight,
                ..GripModel::new(&cfg.robot, &cfg.hammer, &cfg.transmissions())
            });
            return Ok(Physics::Grip {
                state: GripWorld::new(&model, &geometry, q, qd),
                model,
                flows: flows(GripWorld::FLIGHT_SUBSTEPS, ring_substeps::<GripWorld>(s)),
                geometry,
            });
        }
        let mut world = World::new(&cfg.robot, Some(&cfg.hammer), Some(&cfg.loadcell))?;
        let implicit_sensors = !rigid;
        if implicit_sensors {
            // With the grip, link 7 alone rings between its sensor spring and the grip far above
            // any explicit step: the sensors are implicit, as in the reduced grip world.
            let (k, d) = cfg.transmissions().sensor_springs();
            world.set_sensor_springs(&k, &d);
        }
        world.set_arm_state(q, qd);
        Ok(Physics::Rapier {
            world: Box::new(world),
            flight: None,
            implicit_sensors,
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

    /// Which integrator runs this simulator: a reduced world (rigid or gripped hammer), or rapier.
    pub fn integrator(&self) -> Integrator {
        match self.physics {
            Physics::Reduced { .. } | Physics::Grip { .. } => Integrator::Reduced,
            Physics::Rapier { .. } => Integrator::Rapier,
        }
    }

    /// Restarts at (`q`, `qd`) with the command history zeroed. The world is rebuilt, so that no
    /// solver state (warm starts, contact manifolds) carries over: a reset simulator and a fresh
    /// one give bit-identical episodes.
    pub fn reset(&mut self, q: &JointVec, qd: &JointVec) -> Result<()> {
        self.cfg.robot.check_position_limits(q)?;
        crate::error::check_finite("q", q.as_slice())?;
        crate::error::check_finite("qd", qd.as_slice())?;
        self.physics = Self::build_physics(&self.cfg, &self.loaded, q, qd)?;
        self.flying = false;
        self.pulse = Pulse::Before;
        self.touching = false;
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
        self.ring_until = f64::NEG_INFINITY;
        self.counts = StepCounts::default();
        self.gravity_at = None;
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
        match &self.physics {
            Physics::Rapier { world, flight, .. } => flight.map_or_else(|| world.q(), |(q, _)| q),
            Physics::Reduced { state, .. } => state.q,
            Physics::Grip { state, .. } => state.q,
        }
    }

    /// Joint velocities (rad/s).
    pub fn qd(&self) -> JointVec {
        match &self.physics {
            Physics::Rapier { world, flight, .. } => {
                flight.map_or_else(|| world.qd(), |(_, qd)| qd)
            }
            Physics::Reduced { state, .. } => state.qd,
            Physics::Grip { state, .. } => state.qd,
        }
    }

    /// Compliant-mount deflection (rad) and rate (rad/s); zero for a rigid mount.
    pub fn mount_state(&self) -> (f64, f64) {
        match &self.physics {
            Physics::Rapier { world, .. } => world.mount_state(),
            Physics::Reduced { .. } => (0.0, 0.0),
            Physics::Grip { state, .. } => (state.phi, state.phid),
        }
    }

    /// How far the hammer has slipped in the gripper (rad); zero for a rigid mount.
    pub fn mount_slip(&self) -> f64 {
        match &self.physics {
            Physics::Grip { state, .. } => state.slip,
            Physics::Rapier { world, .. } => world.mount_slip(),
            Physics::Reduced { .. } => 0.0,
        }
    }

    /// Load-cell reading now (N): the tared spring force, positive in compression.
    pub fn loadcell_force(&self) -> f64 {
        match &self.physics {
            Physics::Rapier { world, .. } => world.loadcell_force(),
            Physics::Reduced {
                state, geometry, ..
            } => state.loadcell_force(geometry),
            Physics::Grip {
                state, geometry, ..
            } => state.force(geometry),
        }
    }

    /// Whether the last tick integrated the arm on the flight path (RK4 on the model, no contact
    /// step).
    pub fn in_flight(&self) -> bool {
        self.flying
    }

    /// The head-plate probe: from the reduced world; from the rapier world or, in its free
    /// flight, from the analytic kinematics of the rigidly mounted hammer.
    fn probe(&self) -> Option<ContactProbe> {
        match &self.physics {
            Physics::Reduced {
                state, geometry, ..
            } => Some(state.probe(&self.loaded, geometry)),
            Physics::Grip {
                state,
                model,
                geometry,
                ..
            } => Some(state.probe(model, geometry)),
            Physics::Rapier { world, flight, .. } => match flight {
                None => world.contact_probe(),
                Some((q, qd)) => {
                    let k = Kinematics::new(&self.loaded, q);
                    let crown = k
                        .flange
                        .transform_point(&self.cfg.hammer.crown_center().into())
                        .coords;
                    let lowest =
                        crown - world.loadcell_normal()? * self.cfg.hammer.head.face_crown_radius;
                    let v = k.point_jacobian(&lowest).fixed_rows::<3>(0) * qd;
                    world.probe_point(&crown, &v)
                }
            },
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
        let gravity = match self.gravity_at {
            Some((at, g)) if at == q => g,
            _ => model::gravity(&self.loaded, &q),
        };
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
        if kind != StepKind::Coarse {
            self.ring_until = self.time + self.cfg.sim.stepping.ring_time;
        }
        let mut out = TickOutput {
            tau_cmd,
            gravity,
            ..Default::default()
        };
        let tau_m: [f64; 7] = tau.into();
        let (kind, tau_j) = if matches!(self.physics, Physics::Rapier { .. }) {
            (kind, self.tick_rapier(kind, &tau_m, &mut out)?)
        } else {
            self.tick_reduced(kind, &tau_m, &mut out)?
        };
        let n = (self.cfg.sim.control.period / kind.dt(&self.cfg.sim.stepping)).round() as u64;
        out.fine = kind == StepKind::Fine;
        match kind {
            _ if self.flying => self.counts.flight += n,
            StepKind::Fine => {
                self.counts.fine += n;
                self.counts.fine_ticks += 1;
            }
            StepKind::Contact => self.counts.contact += n,
            StepKind::Coarse => self.counts.coarse += n,
        }
        self.tick += 1;
        self.time = self.tick as f64 * self.cfg.sim.control.period;
        out.force_end = self.loadcell_force();
        out.tau_j = tau_j;
        let period = self.cfg.sim.control.period;
        let (q1, qd1) = (self.q(), self.qd());
        let (expected, g1) =
            model::rnea_and_gravity(&self.loaded, &q1, &qd1, &((qd1 - qd_start) / period));
        self.gravity_at = Some((q1, g1));
        for i in 0..7 {
            out.tau_ext[i] = self.estimators[i].update(tau_j[i], expected[i], period);
        }
        let state_finite = match &self.physics {
            Physics::Rapier { world, flight, .. } => {
                world.is_finite()
                    && flight.is_none_or(|(q, qd)| q.iter().chain(qd.iter()).all(|v| v.is_finite()))
            }
            Physics::Reduced { state, .. } => state.is_finite(),
            Physics::Grip { state, .. } => state.is_finite(),
        };
        let gears_finite = tau_j.iter().all(|v| v.is_finite())
            && self
                .gear_states
                .iter()
                .all(|g| g.theta.is_finite() && g.dtheta.is_finite());
        if !state_finite || !gears_finite {
            return Err(Error::Diverged {
                time_s: self.time,
                detail: "non-finite joint state, gear state, tau_J or load-cell force".into(),
            });
        }
        Ok(out)
    }

    /// A tick of a reduced world (see [`reduced_tick`]). Returns the kind of step that ran and
    /// the last `tau_J`.
    fn tick_reduced(
        &mut self,
        kind: StepKind,
        tau_m: &[f64; 7],
        out: &mut TickOutput,
    ) -> Result<(StepKind, JointVec)> {
        let mut ctx = TickContext {
            gears: &self.gears,
            gear_states: &mut self.gear_states,
            pulse: &mut self.pulse,
            touching: &mut self.touching,
            stepping: self.cfg.sim.stepping,
            period: self.cfg.sim.control.period,
            time: self.time,
            tau_m,
            ringing: self.time < self.ring_until,
        };
        let r = match &mut self.physics {
            Physics::Reduced {
                state,
                geometry,
                flows,
            } => reduced_tick(state, &self.loaded, geometry, flows, &mut ctx, kind, out)?,
            Physics::Grip {
                state,
                model,
                geometry,
                flows,
            } => reduced_tick(state, model, geometry, flows, &mut ctx, kind, out)?,
            Physics::Rapier { .. } => unreachable!("tick_reduced on a reduced world"),
        };
        self.flying = r.flying;
        if r.redone {
            self.fine_hold = self.cfg.sim.stepping.hold_ticks;
        }
        Ok((r.kind, r.tau_j))
    }

    /// A tick of the rapier world (with its free-flight path). Returns the last `tau_J`.
    fn tick_rapier(
        &mut self,
        kind: StepKind,
        tau_m: &[f64; 7],
        out: &mut TickOutput,
    ) -> Result<JointVec> {
        let time = self.time;
        let dt = kind.dt(&self.cfg.sim.stepping);
        let n = (self.cfg.sim.control.period / dt).round() as u32;
        let f0 = self.loadcell_force();
        let Physics::Rapier {
            world,
            flight,
            implicit_sensors,
        } = &mut self.physics
        else {
            unreachable!("tick_rapier on the rapier world");
        };
        // Free flight: nothing near the plate, the plate at rest, a rigid mount. The arm's own
        // dynamics need no rapier step then: the analytic model integrates it (RK4 on
        // M(q) qdd = tau_J - C qd - g, the dynamics the world is tested to reproduce).
        let plate_quiet = f0.abs() < PLATE_QUIET_N;
        let flight_ok = kind == StepKind::Coarse && self.flight_allowed && plate_quiet;
        if flight_ok && flight.is_none() {
            *flight = Some((world.q(), world.qd()));
        } else if !flight_ok {
            if let Some((q, qd)) = flight.take() {
                world.set_arm_joints(&q, &qd);
            }
        }
        let mut tau_j = JointVec::zeros();
        self.flying = false;
        if let Some((q, qd)) = flight.as_mut() {
            for _ in 0..n {
                tau_j = gear_step(&self.gears, &mut self.gear_states, tau_m, q, qd, dt);
                (*q, *qd) = rk4_arm(&self.loaded, q, qd, &tau_j, dt)
                    .ok_or_else(|| lost_definiteness(time))?;
            }
            self.flying = true;
            self.touching = false;
            return Ok(tau_j);
        }
        let mut tally = ForceTally::new(out, &mut self.pulse, f0, &mut self.touching);
        for _ in 0..n {
            let (q, qd) = (world.q(), world.qd());
            tau_j = gear_step(&self.gears, &mut self.gear_states, tau_m, &q, &qd, dt);
            if *implicit_sensors {
                let theta = JointVec::from_fn(|i, _| self.gear_states[i].theta);
                let dtheta = JointVec::from_fn(|i, _| self.gear_states[i].dtheta);
                world.step_sensed(&tau_j, &theta, &dtheta, dt);
            } else {
                world.step(&tau_j, dt);
            }
            let touch = world.contact_probe().is_some_and(|p| p.gap < TOUCH_GAP_M);
            tally.add(world.loadcell_force(), dt, touch);
        }
        Ok(tau_j)
    }
}

/// What a reduced-world tick borrows of the simulator.
struct TickContext<'a> {
    gears: &'a GearboxSet,
    gear_states: &'a mut [GearState; 7],
    pulse: &'a mut Pulse,
    /// The simulator's head-plate contact state ([`ForceTally`]).
    touching: &'a mut bool,
    stepping: Stepping,
    period: f64,
    time: f64,
    tau_m: &'a [f64; 7],
    /// Within `stepping.ring_time` of the last fine or contact tick.
    ringing: bool,
}

/// What a reduced-world tick did.
struct ReducedTick {
    kind: StepKind,
    tau_j: JointVec,
    /// It ran on the flight integrator.
    flying: bool,
    /// A coarse tick ended below the plate and was redone finely.
    redone: bool,
}

/// A tick of a reduced world. A coarse tick runs the flight integrator; if it ends with the crown
/// below the plate (a contact the lookahead missed), it is undone and redone with fine impulse
/// steps.
fn reduced_tick<W: ReducedDynamics>(
    state: &mut W,
    model: &W::Model,
    geometry: &ContactGeometry,
    flows: &[PlateFlow; 4],
    ctx: &mut TickContext<'_>,
    kind: StepKind,
    out: &mut TickOutput,
) -> Result<ReducedTick> {
    let (period, time, stepping) = (ctx.period, ctx.time, ctx.stepping);
    let f0 = state.force(geometry);
    let mut tau_j = JointVec::zeros();
    if kind == StepKind::Coarse {
        let saved = (*state, *ctx.gear_states, *ctx.pulse, *ctx.touching);
        let (dt, flow) = if W::RINGS && ctx.ringing {
            (
                stepping.coarse_dt / f64::from(ring_substeps::<W>(&stepping)),
                &flows[3],
            )
        } else {
            (
                stepping.coarse_dt / f64::from(W::FLIGHT_SUBSTEPS),
                &flows[0],
            )
        };
        let mut tally = ForceTally::new(&mut *out, &mut *ctx.pulse, f0, &mut *ctx.touching);
        for _ in 0..(period / dt).round() as u32 {
            let (q, qd) = state.arm();
            tau_j = gear_step(ctx.gears, ctx.gear_states, ctx.tau_m, &q, &qd, dt);
            state
                .flight(model, geometry, flow, &tau_j, dt)
                .ok_or_else(|| lost_definiteness(time))?;
            tally.add(state.force(geometry), dt, false);
        }
        if !state.below_plate(model, geometry) {
            return Ok(ReducedTick {
                kind,
                tau_j,
                flying: true,
                redone: false,
            });
        }
        (*state, *ctx.gear_states, *ctx.pulse, *ctx.touching) = saved;
        *out = TickOutput {
            tau_cmd: out.tau_cmd,
            gravity: out.gravity,
            ..Default::default()
        };
        let r = reduced_tick(state, model, geometry, flows, ctx, StepKind::Fine, out)?;
        return Ok(ReducedTick { redone: true, ..r });
    }
    let (dt, flow) = match kind {
        StepKind::Contact => (stepping.contact_dt, &flows[1]),
        _ => (stepping.fine_dt, &flows[2]),
    };
    let mut tally = ForceTally::new(out, &mut *ctx.pulse, f0, &mut *ctx.touching);
    let hold = ((stepping.terms_dt / dt).round() as u32).max(1);
    let mut terms = None;
    for i in 0..(period / dt).round() as u32 {
        let (q, qd) = state.arm();
        tau_j = gear_step(ctx.gears, ctx.gear_states, ctx.tau_m, &q, &qd, dt);
        if i % hold == 0 {
            terms = state.terms(model, geometry, dt);
        }
        let terms = terms.as_ref().ok_or_else(|| lost_definiteness(time))?;
        let impulse = state.impulse(terms, model, geometry, flow, &tau_j, dt);
        let touch =
            impulse > 0.0 || (*tally.touching && state.probe(model, geometry).gap < TOUCH_GAP_M);
        tally.add(state.force(geometry), dt, touch);
    }
    Ok(ReducedTick {
        kind,
        tau_j,
        flying: false,
        redone: false,
    })
}
