//! The adaptive stepping of one tick: the step size chosen from the head-plate probe, and the
//! tick on the reduced worlds and on the rapier world (with its free-flight path).

use super::Sim;
use super::output::{ForceTally, Pulse, TickOutput};
use super::physics::{Physics, ring_substeps};
use crate::error::{Error, Result};
use crate::gearbox::{GearState, GearboxSet};
use crate::model::JointVec;
use crate::reduced::{ContactGeometry, PlateFlow, ReducedDynamics, rk4_arm};
use crate::sim_params::Stepping;

/// Below this load-cell reading (N) the plate counts as at rest for the free-flight path.
const PLATE_QUIET_N: f64 = 0.01;

/// The three step sizes of the adaptive stepping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum StepKind {
    Coarse,
    Contact,
    Fine,
}

impl StepKind {
    pub(super) fn dt(self, s: &Stepping) -> f64 {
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

/// The error of a mass matrix that lost positive definiteness at `time_s` (s).
fn lost_definiteness(time_s: f64) -> Error {
    Error::Diverged {
        time_s,
        detail: "the mass matrix lost positive definiteness".into(),
    }
}

impl Sim {
    /// The step the next tick needs: fine when the head is predicted to reach the plate within
    /// the lookahead or head and plate are in fast relative motion; the contact step while the
    /// head rests on (or hovers within the margin of) the plate; coarse otherwise.
    pub(super) fn choose_step(&self) -> StepKind {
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

    /// A tick of a reduced world (see [`reduced_tick`]). Returns the kind of step that ran and
    /// the last `tau_J`.
    pub(super) fn tick_reduced(
        &mut self,
        kind: StepKind,
        tau_m: &[f64; 7],
        out: &mut TickOutput,
    ) -> Result<(StepKind, JointVec)> {
        let mut ctx = TickContext {
            gears: &self.gears,
            gear_states: &mut self.gear_states,
            pulse: &mut self.pulse,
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
    pub(super) fn tick_rapier(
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
            return Ok(tau_j);
        }
        let mut tally = ForceTally {
            out,
            pulse: &mut self.pulse,
            f_prev: f0,
        };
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
            tally.add(world.loadcell_force(), dt);
        }
        Ok(tau_j)
    }
}

/// What a reduced-world tick borrows of the simulator.
struct TickContext<'a> {
    gears: &'a GearboxSet,
    gear_states: &'a mut [GearState; 7],
    pulse: &'a mut Pulse,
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
        let saved = (*state, *ctx.gear_states, *ctx.pulse);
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
        let mut tally = ForceTally {
            out: &mut *out,
            pulse: &mut *ctx.pulse,
            f_prev: f0,
        };
        for _ in 0..(period / dt).round() as u32 {
            let (q, qd) = state.arm();
            tau_j = gear_step(ctx.gears, ctx.gear_states, ctx.tau_m, &q, &qd, dt);
            state
                .flight(model, geometry, flow, &tau_j, dt)
                .ok_or_else(|| lost_definiteness(time))?;
            tally.add(state.force(geometry), dt);
        }
        if !state.below_plate(model, geometry) {
            return Ok(ReducedTick {
                kind,
                tau_j,
                flying: true,
                redone: false,
            });
        }
        (*state, *ctx.gear_states, *ctx.pulse) = saved;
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
    let mut tally = ForceTally {
        out,
        pulse: &mut *ctx.pulse,
        f_prev: f0,
    };
    let hold = ((stepping.terms_dt / dt).round() as u32).max(1);
    let mut terms = None;
    for i in 0..(period / dt).round() as u32 {
        let (q, qd) = state.arm();
        tau_j = gear_step(ctx.gears, ctx.gear_states, ctx.tau_m, &q, &qd, dt);
        if i % hold == 0 {
            terms = state.terms(model, geometry, dt);
        }
        let terms = terms.as_ref().ok_or_else(|| lost_definiteness(time))?;
        state.impulse(terms, model, geometry, flow, &tau_j, dt);
        tally.add(state.force(geometry), dt);
    }
    Ok(ReducedTick {
        kind,
        tau_j,
        flying: false,
        redone: false,
    })
}
