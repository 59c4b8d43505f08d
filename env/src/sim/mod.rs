//! The simulator: the world driven through the torque interface at 1 kHz, with adaptive physics
//! substeps (coarse away from contact, fine around it). The world is the reduced-coordinate one
//! ([`crate::reduced`]) for a rigidly mounted hammer, or the rapier [`World`](crate::world::World).
//!
//! The files: `config.rs` (the constant setup), `output.rs` (a tick's outputs and the work
//! counters), `physics.rs` (the world behind the ticks and its probe) and `step.rs` (the adaptive
//! stepping of a tick).

use crate::error::{Error, Result};
use crate::gearbox::{DEFAULT_CUTOFF_HZ, ExtTorqueEstimator, GearState, GearboxSet};
use crate::hammer::MountKind;
use crate::model::{self, JointVec, RobotModel};
use crate::reduced::ReducedDynamics;
use crate::sim_params::Integrator;
use crate::torque_interface::{TorqueInterface, TorqueInterfaceState};
use output::Pulse;
use physics::Physics;
use step::StepKind;

mod config;
mod output;
mod physics;
mod step;

pub use config::{SimConfig, load_gearbox};
pub use output::{PULSE_THRESHOLD_N, StepCounts, TickOutput};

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
            time: 0.0,
            tick: 0,
            fine_hold: 0,
            ring_until: f64::NEG_INFINITY,
            counts: StepCounts::default(),
            gravity_at: None,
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
}
