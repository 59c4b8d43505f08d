//! [`TickTask`], the per-tick task of `hammer_gym/FR3Hammer-v0`: in a window around the planned
//! impact the agent adds a joint-7 torque to the paper's controller's command every 1 kHz
//! control tick; the controller (plan, PD, M2 -> M3 switch, lift-up) does everything else.
//!
//! [`TickTask::reset`] simulates the approach (positioning, M1, the start of M2) with the
//! controller alone up to the window's start, `window_before_s` before the planned impact
//! `T_h`; the episode then runs tick by tick until the contact has settled (see
//! [`TickOptions`]). The constant task is apart from the per-episode state ([`TickEpisode`]).

use std::sync::Arc;

use serde::Serialize;

use crate::config::ConfigSource;
use crate::controller::{ControllerParams, PulseTable};
use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::model::DOF;
use crate::sim::{PULSE_THRESHOLD_N, StepCounts};
use crate::trial::{ExpRow, Trial};

use super::options::{Episode, TargetKind, TaskOptions, TaskSetup};
use super::reward::RewardTerms;
use super::scene::scene_points;

/// Length of the observation without privileged entries.
pub const TICK_OBS_DIM: usize = 4 * DOF + 4;

/// Names of the observation entries, in order (units and frames in the env's docstring).
pub const TICK_OBS_NAMES: [&str; TICK_OBS_DIM] = [
    "q1",
    "q2",
    "q3",
    "q4",
    "q5",
    "q6",
    "q7",
    "qd1",
    "qd2",
    "qd3",
    "qd4",
    "qd5",
    "qd6",
    "qd7",
    "tau1",
    "tau2",
    "tau3",
    "tau4",
    "tau5",
    "tau6",
    "tau7",
    "tau_ext1",
    "tau_ext2",
    "tau_ext3",
    "tau_ext4",
    "tau_ext5",
    "tau_ext6",
    "tau_ext7",
    "tau_cmd7",
    "time_to_impact",
    "target",
    "extra_tau7",
];

/// Length of the privileged entries appended with [`TaskOptions::privileged_obs`].
pub const TICK_PRIVILEGED_DIM: usize = 4;

/// Names of the privileged entries, in order.
pub const TICK_PRIVILEGED_NAMES: [&str; TICK_PRIVILEGED_DIM] = [
    "contact_force",
    "stiffness_scale",
    "height_offset",
    "inclination_offset",
];

/// The options of a [`TickTask`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TickOptions {
    /// The options both tasks share (default preset "B": the lift-up, no pulse; the agent
    /// shapes the pulse).
    pub task: TaskOptions,
    /// The window starts this long before the planned impact `T_h` (s, default 0.04).
    pub window_before_s: f64,
    /// The episode ends at the latest this long after `T_h` (s, default 0.1; at most `T_l`).
    pub max_after_s: f64,
    /// After the contact, the episode ends once the delivered impulse is final and this many
    /// consecutive ticks were quiet: not stepped finely (head and plate at rest relative to each
    /// other) and without load-cell load (default 3).
    pub settle_ticks: usize,
    /// Action +-1 maps to an extra joint-7 torque of +-this (N m, default 12, at most joint 7's
    /// 12 N m limit). The sum with the controller's command still goes through the torque
    /// interface: limit 12 N m, rate limiter 1 N m per tick.
    pub tau7_max_nm: f64,
}

impl Default for TickOptions {
    fn default() -> Self {
        Self {
            task: TaskOptions {
                preset: "B".into(),
                ..TaskOptions::default()
            },
            window_before_s: 0.04,
            max_after_s: 0.1,
            settle_ticks: 3,
            tau7_max_nm: 12.0,
        }
    }
}

/// The figures of an episode, in the final step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TickMetrics {
    /// Peak `|tau_J - g(q)|` per joint over M2 and M3 (N m; includes M2 before the window).
    pub peak_tau_nm: [f64; DOF],
    /// Peak load-cell force (N).
    pub peak_force_n: f64,
    /// Load-cell impulse over 5 ms from the first contact tick (N s).
    pub impulse_ns: f64,
    /// First contact tick (s), if any.
    pub contact_time_s: Option<f64>,
    /// The M2 -> M3 switch time (s), if it fired.
    pub t_switch_s: Option<f64>,
    /// Steps of the episode.
    pub steps: usize,
    /// Physics work of the whole strike (approach included).
    #[serde(skip)]
    pub counts: StepCounts,
}

/// What one [`TickTask::step`] produced (the observation is written into the caller's buffer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickStep {
    /// The reward's terms ([`RewardTerms::total`] is the reward).
    pub reward: RewardTerms,
    /// Whether the episode ended.
    pub terminated: bool,
    /// The episode's figures, in its last step.
    pub metrics: Option<TickMetrics>,
}

/// One episode in progress.
#[derive(Clone)]
pub struct TickEpisode {
    ep: Episode,
    trial: Trial,
    /// The last tick's row (the observation reads it).
    last: ExpRow,
    /// The agent's last extra joint-7 torque (N m).
    last_extra_nm: f64,
    /// The running peaks at the previous step (N m).
    prev_peaks: [f64; DOF],
    /// Hard end of the episode (s).
    t_end: f64,
    quiet: usize,
    steps: usize,
    done: bool,
    /// The actions so far (capacity for the whole window: no reallocation), so that the episode
    /// can be replayed from its seed (pickling).
    actions: Vec<f64>,
}

impl std::fmt::Debug for TickEpisode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TickEpisode")
            .field("episode", &self.ep)
            .field("t_s", &self.trial.time())
            .field("steps", &self.steps)
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

impl TickEpisode {
    /// The episode's draw.
    pub fn episode(&self) -> &Episode {
        &self.ep
    }

    /// The running trial.
    pub fn trial(&self) -> &Trial {
        &self.trial
    }

    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Whether the episode has ended.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The actions taken so far, in order.
    pub fn actions(&self) -> &[f64] {
        &self.actions
    }

    /// The last tick's row (at the window's start: the approach's last tick).
    pub fn last_row(&self) -> &ExpRow {
        &self.last
    }
}

/// The constant task: the planned setup and the window.
#[derive(Clone, Debug)]
pub struct TickTask {
    setup: TaskSetup,
    options: TickOptions,
    /// Ticks of the approach simulated in reset.
    approach_ticks: usize,
    /// Most steps an episode can take.
    max_steps: usize,
    /// The episode at the window's start, when every episode starts there alike (nothing
    /// randomized, no sensor noise): a reset clones it instead of simulating the approach.
    cached: Option<Arc<TickEpisode>>,
}

impl TickTask {
    /// Plans the task from the embedded configs.
    pub fn new(options: TickOptions) -> Result<Self> {
        Self::with_source(&ConfigSource::embedded(), options)
    }

    /// Plans the task from `source` (configs override the embedded defaults file by file).
    pub fn with_source(source: &ConfigSource, options: TickOptions) -> Result<Self> {
        let bad = |what: &str, message: String| Error::InvalidArgument {
            what: what.into(),
            message,
        };
        let setup = TaskSetup::new(source, options.task.clone())?;
        let exp = setup.experiment();
        let tm = &exp.plan.timing;
        let period = exp.sim.sim.control.period;
        let before = options.window_before_s;
        if !(before.is_finite() && before >= period && before <= tm.t_h - tm.t_b) {
            return Err(bad(
                "window_before_s",
                format!(
                    "expected a time in [{period}, {}] s (within M2, before T_h), found {before}",
                    tm.t_h - tm.t_b
                ),
            ));
        }
        let after = options.max_after_s;
        if !(after.is_finite() && after > 0.0) {
            return Err(bad(
                "max_after_s",
                format!("expected a positive time in s, found {after}"),
            ));
        }
        let tau7 = options.tau7_max_nm;
        let limit = exp.sim.robot.tau_max()[6];
        if !(tau7.is_finite() && tau7 >= 0.0 && tau7 <= limit) {
            return Err(bad(
                "tau7_max_nm",
                format!("expected a torque in [0, {limit}] N m (joint 7's limit), found {tau7}"),
            ));
        }
        let approach_ticks = ((tm.t_h - before) / period).round() as usize;
        let end_ticks = (((tm.t_h + after).min(tm.t_l)) / period).round() as usize;
        let mut task = Self {
            setup,
            options,
            approach_ticks,
            max_steps: end_ticks.saturating_sub(approach_ticks).max(1),
            cached: None,
        };
        if task.setup.is_fixed() && !task.setup.options().sensor_noise {
            task.cached = Some(Arc::new(task.simulate_approach(0)?));
        }
        Ok(task)
    }

    /// Whether resets restore the cached window start instead of simulating the approach.
    pub fn caches_approach(&self) -> bool {
        self.cached.is_some()
    }

    /// The options.
    pub fn options(&self) -> &TickOptions {
        &self.options
    }

    /// The setup (shared options, planned experiment, base preset).
    pub fn setup(&self) -> &TaskSetup {
        &self.setup
    }

    /// The planned experiment.
    pub fn experiment(&self) -> &Experiment {
        self.setup.experiment()
    }

    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        TICK_OBS_DIM
            + if self.setup.options().privileged_obs {
                TICK_PRIVILEGED_DIM
            } else {
                0
            }
    }

    /// Most steps an episode can take (the window up to its hard end).
    pub fn max_steps(&self) -> usize {
        self.max_steps
    }

    /// Starts episode `seed`: draws it and returns it at the window's start, after the approach
    /// with the controller alone. Deterministic in `seed`. When every episode starts alike
    /// ([`TickTask::caches_approach`]) it clones the cached start (bit-identical to simulating
    /// it, a test), else it simulates the approach.
    pub fn reset(&self, seed: u64) -> Result<TickEpisode> {
        match &self.cached {
            Some(c) => {
                let mut e = TickEpisode::clone(c);
                e.ep.seed = seed;
                // A clone keeps no spare capacity: give the whole window's back.
                e.actions = Vec::with_capacity(self.max_steps);
                Ok(e)
            }
            None => self.simulate_approach(seed),
        }
    }

    /// [`TickTask::reset`] without the cache: simulates the approach of episode `seed`.
    pub fn simulate_approach(&self, seed: u64) -> Result<TickEpisode> {
        let ep = self.setup.new_episode(seed);
        let exp = self.setup.episode_experiment(&ep);
        let mut trial = Trial::new(
            exp.sim.clone(),
            &exp.plan,
            &exp.spec.variation,
            self.setup.base().clone(),
            seed,
            false,
        )?;
        let mut last = None;
        for _ in 0..self.approach_ticks {
            last = Some(trial.step(0.0)?);
        }
        let last = last.ok_or_else(|| Error::InvalidArgument {
            what: "window_before_s".into(),
            message: "expected the window to start after the first tick".into(),
        })?;
        let tm = &exp.plan.timing;
        let t_end = (tm.t_h + self.options.max_after_s).min(tm.t_l);
        Ok(TickEpisode {
            ep,
            prev_peaks: trial.metrics().peak_tau_nm,
            trial,
            last,
            last_extra_nm: 0.0,
            t_end,
            quiet: 0,
            steps: 0,
            done: false,
            actions: Vec::with_capacity(self.max_steps),
        })
    }

    /// Episode `seed` replayed through `actions` (the actions taken since its reset, as
    /// [`TickEpisode::actions`] records them): bit for bit the episode that took them, since an
    /// episode is a function of its seed and its actions. Writes its observation into `obs`
    /// (length [`TickTask::obs_dim`]). Errors, naming `what`, if the episode ends before its
    /// last action (the actions are not one episode's), or if an action is not finite.
    pub fn replay(
        &self,
        what: &str,
        seed: u64,
        actions: &[f64],
        obs: &mut [f32],
    ) -> Result<TickEpisode> {
        let mut e = self.reset(seed)?;
        self.observe(&e, obs)?;
        for (k, &a) in actions.iter().enumerate() {
            if e.done {
                return Err(Error::InvalidArgument {
                    what: what.into(),
                    message: format!(
                        "expected the actions of one episode, found {} where episode seed \
                         {seed} ends after {k}",
                        actions.len()
                    ),
                });
            }
            self.step(&mut e, a, obs)?;
        }
        Ok(e)
    }

    /// Writes the observation of `e` into `out` (length [`TickTask::obs_dim`]); see
    /// [`TICK_OBS_NAMES`]: the measured `q` (rad), `qd` (rad/s) the next command reads, the
    /// measured `tau_J - g(q)` and `tau_ext_hat_filtered` of the last tick (N m), the last
    /// joint-7 command after the torque interface (N m), the time to the planned impact
    /// `T_h - t` (s), the target (N or N s) and the agent's last extra torque (N m); with
    /// privileged entries the load-cell reading at the tick's end (N), the stiffness scale, the
    /// height offset (m) and the inclination offset (deg).
    pub fn observe(&self, e: &TickEpisode, out: &mut [f32]) -> Result<()> {
        let n = self.obs_dim();
        if out.len() != n {
            return Err(Error::Shape {
                what: "observation buffer".into(),
                expected: format!("({n},)"),
                found: format!("({},)", out.len()),
            });
        }
        let (q_s, qd_s) = e.trial.sensed();
        let o = &e.last.out;
        for i in 0..DOF {
            out[i] = q_s[i] as f32;
            out[DOF + i] = qd_s[i] as f32;
            out[2 * DOF + i] = (o.tau_j[i] - o.gravity[i]) as f32;
            out[3 * DOF + i] = o.tau_ext[i] as f32;
        }
        let t_h = self.setup.experiment().plan.timing.t_h;
        out[4 * DOF] = o.tau_cmd[6] as f32;
        out[4 * DOF + 1] = (t_h - e.trial.time()) as f32;
        out[4 * DOF + 2] = e.ep.target as f32;
        out[4 * DOF + 3] = e.last_extra_nm as f32;
        if self.setup.options().privileged_obs {
            let p = &mut out[TICK_OBS_DIM..];
            p[0] = o.force_end as f32;
            p[1] = e.ep.stiffness_scale as f32;
            p[2] = e.ep.height_offset_m as f32;
            p[3] = e.ep.inclination_offset_deg as f32;
        }
        Ok(())
    }

    /// The extra joint-7 torque of `action` (clipped to [-1, 1], N m).
    pub fn action_to_torque(&self, action: f64) -> f64 {
        action.clamp(-1.0, 1.0) * self.options.tau7_max_nm
    }

    /// The episode's extra joint-7 torques as a controller preset named `name`: the task's base
    /// preset with a table pulse (`t0` the window's start, one value per tick taken) holding
    /// them, and the task's strike speed if the options set one. Run by `hammer compare` or
    /// `hammer experiment --controller`, it applies the same torques open loop; on the
    /// episode's own experiment and seed it replays the episode bit for bit (a test), and on an
    /// experiment's trials it shows how the learned pulse does against the analytic ones.
    ///
    /// Errors if the episode has taken no step, or if the base preset has a table pulse of its
    /// own (one table per preset: the export would drop it).
    pub fn pulse_preset(&self, e: &TickEpisode, name: &str) -> Result<ControllerParams> {
        if e.actions.is_empty() {
            return Err(Error::InvalidArgument {
                what: "pulse_preset".into(),
                message: "expected an episode with at least one step, found none".into(),
            });
        }
        if self.setup.base().pulse_table.is_some() {
            return Err(Error::InvalidArgument {
                what: "pulse_preset".into(),
                message: format!(
                    "expected a base preset without a table pulse, found one in {:?}",
                    self.setup.base().name
                ),
            });
        }
        let sign = e.trial.controller().lift_sign_7;
        let values = e
            .actions
            .iter()
            .map(|&a| sign * self.action_to_torque(a))
            .collect();
        let period = e.trial.period();
        let table = PulseTable::new(self.approach_ticks as f64 * period, period, values).map_err(
            |message| Error::InvalidArgument {
                what: "pulse_preset".into(),
                message,
            },
        )?;
        let mut p = self.setup.base().clone();
        p.name = name.to_string();
        p.pulse_table = Some(table);
        p.speed = self.setup.options().strike_speed_m_s;
        Ok(p)
    }

    /// One control tick with the extra joint-7 torque of `action` (finite; clipped to [-1, 1]
    /// and scaled by `tau7_max_nm`); writes the next observation into `obs`.
    ///
    /// The reward: `reward_tau = -w_tau * sum_j (P_j - P_j,prev) / tau_max_j`, the growth of the
    /// running peaks `P_j` of `|tau_J - g|` of the counted joints in this tick (over an episode
    /// the terms sum to the peaks' growth over the window), and in the last step the target
    /// term `-w_target * |achieved - target| / target`. Allocation-free.
    pub fn step(&self, e: &mut TickEpisode, action: f64, obs: &mut [f32]) -> Result<TickStep> {
        if e.done {
            return Err(Error::InvalidArgument {
                what: "step".into(),
                message: "expected an episode in progress, found a finished one: call reset()"
                    .into(),
            });
        }
        if !action.is_finite() {
            return Err(Error::NonFinite {
                what: "action".into(),
                index: 0,
                value: action,
            });
        }
        let extra = self.action_to_torque(action);
        let row = e.trial.step(extra)?;
        e.actions.push(action);
        e.last = row;
        e.last_extra_nm = extra;
        e.steps += 1;
        let opts = self.setup.options();
        let tau_max = self.setup.tau_max();
        let peaks = e.trial.metrics().peak_tau_nm;
        let mut growth = 0.0;
        for &j in &opts.reward.joints {
            growth += (peaks[j - 1] - e.prev_peaks[j - 1]) / tau_max[j - 1];
        }
        e.prev_peaks = peaks;
        let quiet = !row.out.fine && row.out.force_peak < PULSE_THRESHOLD_N;
        e.quiet = if quiet { e.quiet + 1 } else { 0 };
        let settled = e.trial.impulse_final() && e.quiet >= self.options.settle_ticks;
        let at_end = e.trial.time() >= e.t_end - 0.5 * e.trial.period() || e.trial.is_done();
        let terminated = settled || at_end || e.steps >= self.max_steps;
        let mut reward = RewardTerms {
            tau: -opts.reward.w_tau * growth,
            target: 0.0,
        };
        let mut metrics = None;
        if terminated {
            e.done = true;
            let m = e.trial.metrics();
            let impulse_ns = e.trial.impulse();
            reward.target = self
                .setup
                .final_terms(&m.peak_tau_nm, m.peak_force_n, impulse_ns, &e.ep)
                .target;
            metrics = Some(TickMetrics {
                peak_tau_nm: m.peak_tau_nm,
                peak_force_n: m.peak_force_n,
                impulse_ns,
                contact_time_s: e.trial.contact_time(),
                t_switch_s: e.trial.controller_state().t_switch,
                steps: e.steps,
                counts: e.trial.sim().counts(),
            });
        }
        if !reward.total().is_finite() {
            return Err(Error::Diverged {
                time_s: e.trial.time(),
                detail: format!("non-finite reward terms {reward:?}"),
            });
        }
        self.observe(e, obs)?;
        Ok(TickStep {
            reward,
            terminated,
            metrics,
        })
    }

    /// The target's kind (force or impulse).
    pub fn target_kind(&self) -> TargetKind {
        self.setup.options().target_kind
    }

    /// Points to draw the scene of `e` (the true state): see [`scene_points`].
    pub fn render_points(&self, e: &TickEpisode) -> [[f64; 3]; 14] {
        let sim = e.trial.sim();
        scene_points(sim.config(), &sim.q())
    }
}
