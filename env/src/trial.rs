//! One trial of an experiment as a stepper: [`Trial::new`] sets the simulator up at the initial
//! posture, [`Trial::step`] runs one 1 kHz control tick of the paper's controller (optionally
//! with an extra joint-7 torque on top of its command), [`Trial::finish`] returns the figures.
//!
//! [`Experiment::run_trial`] is `new`, `step(0.0)` until [`Trial::is_done`], `finish`; the tick
//! environment (`task::TickTask`) and the pulse environment drive the same stepper, so the three
//! share one implementation of the tick loop.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::controller::{Controller, ControllerParams, ControllerState, Mode};
use crate::error::Result;
use crate::experiment::{
    ExpRow, Experiment, IMPULSE_WINDOW_S, REACTION_WINDOW_S, TrialResult, Variant, Variation,
    apply_variant,
};
use crate::model::{DOF, JointVec};
use crate::sim::Sim;
use crate::strike::{MetricsAccumulator, StrikeMetrics};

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
    peak_reaction: [f64; DOF],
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
    /// Trial `trial` of `params` under `variant` with base seed `seed` (the seed of its random
    /// numbers is `seed + trial`: load-cell position error, then per tick the sensor noise), at
    /// rest at the plan's `q_ini`. Keeps the per-tick rows if `keep_trace`.
    pub fn new(
        exp: &Experiment,
        params: &ControllerParams,
        trial: usize,
        seed: u64,
        variant: &Variant,
        keep_trace: bool,
    ) -> Result<Self> {
        let mut cfg = exp.sim.clone();
        let mut params = params.clone();
        apply_variant(&mut cfg, &mut params, variant)?;
        let var = exp.spec.variation;
        let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(trial as u64));
        let unit = Normal::new(0.0, 1.0).expect("unit normal");
        let mut err = [0.0; 3];
        for e in &mut err {
            *e = var.target_error_m * unit.sample(&mut rng);
        }
        for (c, e) in cfg.loadcell.pose.surface_center.iter_mut().zip(err) {
            *c += e;
        }
        let ctrl = Controller::new(params, exp.plan.clone(), &cfg.robot, &cfg.hammer);
        let period = cfg.sim.control.period;
        let mut sim = Sim::new(cfg)?;
        sim.reset(&exp.plan.q_ini, &JointVec::zeros())?;
        let n = (exp.plan.timing.t_l / period).round() as usize;
        let mut trial = Self {
            ctrl,
            sim,
            st: ControllerState::default(),
            rng,
            unit,
            var,
            q_s: JointVec::zeros(),
            qd_s: JointVec::zeros(),
            acc: MetricsAccumulator::default(),
            peak_ext: [0.0; DOF],
            peak_reaction: [0.0; DOF],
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
    /// Allocation-free unless the trace is kept.
    pub fn step(&mut self, extra_tau_7: f64) -> Result<ExpRow> {
        let t = self.k as f64 * self.period;
        let (q, qd) = (self.sim.q(), self.sim.qd());
        let mut tau_d = self
            .ctrl
            .command(&mut self.st, t, &self.q_s, &self.qd_s, self.tau_ext_7);
        if extra_tau_7 != 0.0 {
            tau_d[6] += extra_tau_7;
        }
        let out = self.sim.tick(&tau_d)?;
        self.k += 1;
        self.tau_ext_7 = out.tau_ext[6];
        let counts = self.st.mode >= Mode::M2;
        self.acc.add(t, &out, counts);
        if self.t_contact.is_none() && out.force_peak > crate::strike::PULSE_THRESHOLD_N {
            self.t_contact = Some(t);
        }
        let since_contact = self.t_contact.map(|tc| t - tc + 0.5 * self.period);
        if since_contact.is_some_and(|s| s < IMPULSE_WINDOW_S) {
            self.impulse += out.impulse;
        }
        if since_contact.is_some_and(|s| s < REACTION_WINDOW_S) {
            for i in 0..DOF {
                let r = (out.tau_j[i] - out.gravity[i]).abs();
                self.peak_reaction[i] = self.peak_reaction[i].max(r);
            }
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

    /// The delivered impulse so far: the load-cell impulse within [`IMPULSE_WINDOW_S`] of the
    /// first contact tick (N s).
    pub fn impulse(&self) -> f64 {
        self.impulse
    }

    /// Whether the impulse window has closed (the delivered impulse is final).
    pub fn impulse_final(&self) -> bool {
        self.t_contact
            .is_some_and(|tc| self.time() >= tc + IMPULSE_WINDOW_S - 0.5 * self.period)
    }

    /// The trial's result.
    pub fn finish(self) -> TrialResult {
        TrialResult {
            metrics: self.acc.finish(self.sim.counts()),
            peak_tau_ext_nm: self.peak_ext,
            peak_tau_reaction_nm: self.peak_reaction,
            t_switch: self.st.t_switch,
            impulse_ns: self.impulse,
            target_error: self.err,
            rows: self.rows.unwrap_or_default(),
        }
    }
}
