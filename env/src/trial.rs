//! One trial of an experiment as a stepper: [`Trial::new`] sets the simulator up at the initial
//! posture, [`Trial::step`] runs one 1 kHz control tick of the paper's controller (optionally
//! with an extra joint-7 torque on top of its command; [`Trial::step_with`]: extra torques on
//! any joints, some only after the M2 -> M3 switch), [`Trial::finish`] returns the figures.
//!
//! [`crate::experiment::Experiment::run_trial`] is `new`, `step(0.0)` until [`Trial::is_done`],
//! `finish`; the tick environment (`task::TickTask`) and the pulse environment drive the same
//! stepper, so the three share one implementation of the tick loop.
//!
//! Also the trial-level types: the seeded [`Variation`], the per-tick [`ExpRow`], the
//! [`TrialResult`] and the windows after the first contact over which the delivered impulse
//! ([`IMPULSE_WINDOW_S`]) and the reaction peaks ([`REACTION_WINDOW_S`]) are taken.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::contacts::{ContactLog, JointPeaks};
use crate::controller::{Controller, ControllerParams, ControllerState, Mode, Plan};
use crate::error::Result;
use crate::metrics::{MetricsAccumulator, StrikeMetrics};
use crate::model::{DOF, JointVec};
use crate::sim::{PULSE_THRESHOLD_N, Sim, SimConfig, TickOutput};

/// `[variation]` of an experiment file: seeded trial-to-trial variation.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Variation {
    /// Standard deviation of the noise on the measured `q` (rad).
    pub q_noise_rad: f64,
    /// Standard deviation of the noise on the measured `qd` (rad/s).
    pub qd_noise_rad_s: f64,
    /// Standard deviation, per world axis, of the actual load-cell position against the planned
    /// one (m).
    pub target_error_m: f64,
}

/// One row of a trial's trace.
#[derive(Clone, Copy, Debug)]
pub struct ExpRow {
    /// Tick start (s).
    pub t: f64,
    /// Mode during the tick.
    pub mode: Mode,
    /// True joint positions at the tick start (rad).
    pub q: JointVec,
    /// True joint velocities at the tick start (rad/s).
    pub qd: JointVec,
    /// The controller's command before the torque interface (N m).
    pub tau_d: JointVec,
    /// Its Eq. (25) lifting term (N m; zero outside M3: [`ControllerState::lift`]).
    pub lift: JointVec,
    /// What the tick produced.
    pub out: TickOutput,
}

/// The result of one trial.
#[derive(Clone, Debug)]
pub struct TrialResult {
    /// Figures; `peak_tau_nm` over M2 and M3 of `|tau_J - g(q)|`.
    pub metrics: StrikeMetrics,
    /// Peak `|tau_ext_hat|` per joint over M2 and M3 (N m).
    pub peak_tau_ext_nm: [f64; DOF],
    /// Peak `|tau_J - g(q)|` per joint over the [`REACTION_WINDOW_S`] from the first contact
    /// tick (N m): the reaction to the impact, without the strike's tracking torques of M2 and
    /// most of M3's return (zero if there was no contact).
    pub peak_tau_reaction_nm: [f64; DOF],
    /// Time per joint (s, trial time: the end of its tick) of `peak_tau_reaction_nm`.
    pub t_peak_reaction_s: [f64; DOF],
    /// The M2 -> M3 switch time (s).
    pub t_switch: Option<f64>,
    /// Delivered impulse: the load-cell impulse over [`IMPULSE_WINDOW_S`] from the first contact
    /// tick (N s). (The plate rings at about 1 kHz, so the strike module's "first pulse", which
    /// ends at the first tick-end reading below 0.5 N, varies erratically between trials.)
    pub impulse_ns: f64,
    /// The actual load-cell position error of this trial (m, world).
    pub target_error: [f64; 3],
    /// The trace (empty unless requested).
    pub rows: Vec<ExpRow>,
}

/// Window of the delivered impulse after the first contact tick (s).
pub const IMPULSE_WINDOW_S: f64 = 0.005;

/// Window of the reaction peaks ([`TrialResult::peak_tau_reaction_nm`]) after the first contact
/// tick (s): the impact, the hammer's rebound and the first lift, as in the paper's figures'
/// post-impact part, before Eq. (25)'s ramped return to `q_ini` carries most of the command.
pub const REACTION_WINDOW_S: f64 = 0.05;

/// Whether the tick starting at `t` (s) lies in the `window` (s) from the first contact tick
/// `t_contact` (s): its midpoint `t + period / 2` in `[t_contact, t_contact + window)`. The rule
/// of every windowed figure ([`IMPULSE_WINDOW_S`], [`REACTION_WINDOW_S`]).
pub fn in_contact_window(t: f64, t_contact: f64, period: f64, window: f64) -> bool {
    (0.0..window).contains(&(t - t_contact + 0.5 * period))
}

/// The start time (s) from which a tick lies past that window: `t_contact + window - period / 2`.
pub fn contact_window_end(t_contact: f64, period: f64, window: f64) -> f64 {
    t_contact + window - 0.5 * period
}

/// A trial in progress: the controller, the simulator and the running figures. A clone
/// continues bit-identically to the original.
#[derive(Clone)]
pub struct Trial {
    ctrl: Controller,
    sim: Sim,
    st: ControllerState,
    rng: ChaCha8Rng,
    unit: Normal<f64>,
    var: Variation,
    /// The measurement the next tick's command reads: `q` (rad) and `qd` (rad/s) with noise.
    q_s: JointVec,
    qd_s: JointVec,
    acc: MetricsAccumulator,
    peak_ext: [f64; DOF],
    peak_reaction: JointPeaks,
    tau_ext_7: f64,
    impulse: f64,
    t_contact: Option<f64>,
    err: [f64; 3],
    period: f64,
    k: usize,
    n: usize,
    rows: Option<Vec<ExpRow>>,
}

impl Trial {
    /// A trial of `params` following `plan` on the setup `cfg` (the load cell at its planned
    /// pose), at rest at the plan's `q_ini`, with the variation `var` drawn from `seed` (the
    /// load-cell position error, then per tick the sensor noise). Keeps the per-tick rows if
    /// `keep_trace`.
    pub fn new(
        mut cfg: SimConfig,
        plan: &Plan,
        var: &Variation,
        params: ControllerParams,
        seed: u64,
        keep_trace: bool,
    ) -> Result<Self> {
        let var = *var;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let unit = Normal::new(0.0, 1.0).expect("unit normal");
        let mut err = [0.0; 3];
        for e in &mut err {
            *e = var.target_error_m * unit.sample(&mut rng);
        }
        for (c, e) in cfg.loadcell.pose.surface_center.iter_mut().zip(err) {
            *c += e;
        }
        let ctrl = Controller::new(params, plan.clone(), &cfg.gains, &cfg.robot, &cfg.hammer);
        let period = cfg.sim.control.period;
        let mut sim = Sim::new(cfg)?;
        sim.reset(&plan.q_ini, &JointVec::zeros())?;
        let n = (plan.timing.t_l / period).round() as usize;
        let mut trial = Self {
            ctrl,
            sim,
            st: ControllerState::default(),
            rng,
            unit,
            var,
            q_s: JointVec::zeros(),
            qd_s: JointVec::zeros(),
            acc: MetricsAccumulator::with_capacity(16),
            peak_ext: [0.0; DOF],
            peak_reaction: JointPeaks::default(),
            tau_ext_7: 0.0,
            impulse: 0.0,
            t_contact: None,
            err,
            period,
            k: 0,
            n,
            rows: keep_trace.then(|| Vec::with_capacity(n)),
        };
        trial.sense();
        Ok(trial)
    }

    /// Draws the measurement of the current state (the noise in the order of the original
    /// loop: per joint, `q` then `qd`).
    fn sense(&mut self) {
        let (mut q_s, mut qd_s) = (self.sim.q(), self.sim.qd());
        for i in 0..DOF {
            q_s[i] += self.var.q_noise_rad * self.unit.sample(&mut self.rng);
            qd_s[i] += self.var.qd_noise_rad_s * self.unit.sample(&mut self.rng);
        }
        self.q_s = q_s;
        self.qd_s = qd_s;
    }

    /// One control tick: the controller's command for the measured state, plus `extra_tau_7`
    /// (N m, without gravity) on joint 7, goes through the torque interface (torque limit, rate
    /// limiter) into the simulator. Returns the tick's row (its start time, mode, true `q`, `qd`
    /// at the start, the command before the interface, the simulator's output).
    /// Allocation-free unless the trace is kept. [`Trial::step_with`] with `extra_tau_7` on
    /// joint 7 of `always`, bit for bit.
    pub fn step(&mut self, extra_tau_7: f64) -> Result<ExpRow> {
        let mut always = [0.0; DOF];
        always[6] = extra_tau_7;
        self.step_with(&always, &[0.0; DOF])
    }

    /// One control tick with extra torques (N m, without gravity, per joint 1-7) on the
    /// controller's command: `always` in every tick, `after_switch` only once the controller
    /// is in M3 (from the tick whose command fired the M2 -> M3 switch on: on top of Eq. (25)'s
    /// lift-up). The sum goes through the torque interface (torque limit, rate limiter) as any
    /// command. A zero entry adds nothing (the command is bit for bit the controller's). The
    /// row's `tau_d` is the command with the extras, its `mode` tells whether `after_switch`
    /// acted. Allocation-free unless the trace is kept.
    pub fn step_with(&mut self, always: &[f64; DOF], after_switch: &[f64; DOF]) -> Result<ExpRow> {
        let t = self.k as f64 * self.period;
        let (q, qd) = (self.sim.q(), self.sim.qd());
        let mut tau_d = self
            .ctrl
            .command(&mut self.st, t, &self.q_s, &self.qd_s, self.tau_ext_7);
        for (c, &x) in tau_d.iter_mut().zip(always) {
            if x != 0.0 {
                *c += x;
            }
        }
        if self.st.mode >= Mode::M3 {
            for (c, &x) in tau_d.iter_mut().zip(after_switch) {
                if x != 0.0 {
                    *c += x;
                }
            }
        }
        let out = self.sim.tick(&tau_d)?;
        self.k += 1;
        self.tau_ext_7 = out.tau_ext[6];
        let counts = self.st.mode >= Mode::M2;
        self.acc.add(t, self.period, &out, counts);
        if self.t_contact.is_none() && out.force_peak > PULSE_THRESHOLD_N {
            self.t_contact = Some(t);
        }
        let in_window = |window| {
            self.t_contact
                .is_some_and(|tc| in_contact_window(t, tc, self.period, window))
        };
        let (in_impulse, in_reaction) = (in_window(IMPULSE_WINDOW_S), in_window(REACTION_WINDOW_S));
        if in_impulse {
            self.impulse += out.impulse;
        }
        let reaction: [f64; DOF] = std::array::from_fn(|i| (out.tau_j[i] - out.gravity[i]).abs());
        if in_reaction {
            self.peak_reaction.add(&reaction, t + self.period);
        }
        if counts {
            for (p, e) in self.peak_ext.iter_mut().zip(out.tau_ext.iter()) {
                *p = p.max(e.abs());
            }
        }
        let row = ExpRow {
            t,
            mode: self.st.mode,
            q,
            qd,
            tau_d,
            lift: self.st.lift,
            out,
        };
        if let Some(rows) = self.rows.as_mut() {
            rows.push(row);
        }
        self.sense();
        Ok(row)
    }

    /// Replaces the controller's preset for the ticks to come. The plan stays, so `params` must
    /// strike at the preset's speed (else an error). For starting many trials from one cached
    /// state where the presets do not differ yet (before M2, a preset's pulse and lift-up have
    /// not acted): the pulse task's cache.
    pub fn set_params(&mut self, params: ControllerParams) -> Result<()> {
        if params.speed != self.ctrl.params.speed {
            return Err(crate::error::Error::InvalidArgument {
                what: format!("{}.speed", params.name),
                message: format!(
                    "expected the running preset's speed {:?} (the plan is kept), found {:?}",
                    self.ctrl.params.speed, params.speed
                ),
            });
        }
        self.ctrl.params = params;
        Ok(())
    }

    /// Whether every tick of the trial (up to `T_l`) has run.
    pub fn is_done(&self) -> bool {
        self.k >= self.n
    }

    /// Ticks run so far.
    pub fn ticks(&self) -> usize {
        self.k
    }

    /// Ticks of the whole trial (`T_l` / period).
    pub fn total_ticks(&self) -> usize {
        self.n
    }

    /// Start time of the next tick (s).
    pub fn time(&self) -> f64 {
        self.k as f64 * self.period
    }

    /// The control period (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The measurement the next command reads: `q` (rad) and `qd` (rad/s), with sensor noise.
    pub fn sensed(&self) -> (&JointVec, &JointVec) {
        (&self.q_s, &self.qd_s)
    }

    /// The controller's state (mode, switch time).
    pub fn controller_state(&self) -> &ControllerState {
        &self.st
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }

    /// The simulator (read-only).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The running figures (peaks over M2 and M3 so far; step counts not filled in).
    pub fn metrics(&self) -> &StrikeMetrics {
        self.acc.current()
    }

    /// The first contact tick (s), if any.
    pub fn contact_time(&self) -> Option<f64> {
        self.t_contact
    }

    /// The running peaks of `|tau_J - g(q)|` per joint over the [`REACTION_WINDOW_S`] from the
    /// first contact tick (N m; zero before the contact).
    pub fn reaction_peaks(&self) -> &[f64; DOF] {
        &self.peak_reaction.peak_nm
    }

    /// The head-plate contacts so far.
    pub fn contacts(&self) -> &ContactLog {
        self.acc.contacts()
    }

    /// The delivered impulse so far: the load-cell impulse within [`IMPULSE_WINDOW_S`] of the
    /// first contact tick (N s).
    pub fn impulse(&self) -> f64 {
        self.impulse
    }

    /// Whether the impulse window has closed (the delivered impulse is final).
    pub fn impulse_final(&self) -> bool {
        self.t_contact
            .is_some_and(|tc| self.time() >= contact_window_end(tc, self.period, IMPULSE_WINDOW_S))
    }

    /// The trial's result.
    pub fn finish(self) -> TrialResult {
        TrialResult {
            metrics: self.acc.finish(self.sim.counts()),
            peak_tau_ext_nm: self.peak_ext,
            peak_tau_reaction_nm: self.peak_reaction.peak_nm,
            t_peak_reaction_s: self.peak_reaction.time_s,
            t_switch: self.st.t_switch,
            impulse_ns: self.impulse,
            target_error: self.err,
            rows: self.rows.unwrap_or_default(),
        }
    }
}
