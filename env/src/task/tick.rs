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
use crate::controller::Mode;
use crate::controller::{ControllerParams, PulseTable};
use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::model::DOF;
use crate::sim::{PULSE_THRESHOLD_N, StepCounts};
use crate::trial::{ExpRow, Trial};

use super::action::PeakWindow;
use super::options::{Episode, TargetKind, TaskSetup};
use super::reward::RewardTerms;
use super::scene::scene_points;
use super::tick_options::TickOptions;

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

/// The figures of an episode, in the final step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TickMetrics {
    /// Peak `|tau_J - g(q)|` per joint over M2 and M3 (N m; includes M2 before the window).
    pub peak_tau_nm: [f64; DOF],
    /// Peak `|tau_J - g(q)|` per joint over the reaction window, the first contact tick + 50 ms
    /// (N m; zero without contact): the summaries' `peak_tau_Nm`.
    pub peak_tau_reaction_nm: [f64; DOF],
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
    /// The agent's last extra torques per joint as applied (N m; zero on a post-contact joint
    /// before the switch).
    last_extra: [f64; DOF],
    /// The running peaks the reward counts ([`TickOptions::peak_window`]) at the previous step
    /// (N m).
    prev_peaks: [f64; DOF],
    /// Hard end of the episode (s).
    t_end: f64,
    quiet: usize,
    steps: usize,
    done: bool,
    /// The actions so far, step after step, one entry per acting joint (capacity for the whole
    /// window: no reallocation), so that the episode can be replayed from its seed (pickling).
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

    /// The actions taken so far, in order (flat: [`TickTask::action_dim`] entries per step).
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
        let setup = TaskSetup::new(source, options.task.clone())?;
        let exp = setup.experiment();
        let tm = &exp.plan.timing;
        let period = exp.sim.sim.control.period;
        options.validate(exp)?;
        let (before, after) = (options.window_before_s, options.max_after_s);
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

    /// Length of the action: one entry per acting joint ([`TickOptions::action_joints`]).
    pub fn action_dim(&self) -> usize {
        self.options.action_joints.len()
    }

    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        TICK_OBS_DIM
            + self.options.action_joints.extra_obs_dim()
            + if self.setup.options().privileged_obs {
                TICK_PRIVILEGED_DIM
            } else {
                0
            }
    }

    /// Names of the observation entries, in order: [`TICK_OBS_NAMES`], the entries of the joints
    /// acting after the switch ([`ActionJoints::extra_obs_names`]), then with privileged entries
    /// [`TICK_PRIVILEGED_NAMES`].
    pub fn obs_names(&self) -> Vec<&'static str> {
        let mut v = TICK_OBS_NAMES.to_vec();
        v.extend(self.options.action_joints.extra_obs_names());
        if self.setup.options().privileged_obs {
            v.extend(TICK_PRIVILEGED_NAMES);
        }
        v
    }

    /// The running peaks the reward counts in `trial` ([`TickOptions::peak_window`], N m).
    fn counted_peaks(&self, trial: &Trial) -> [f64; DOF] {
        match self.options.peak_window {
            PeakWindow::M2M3 => trial.metrics().peak_tau_nm,
            PeakWindow::Reaction => *trial.reaction_peaks(),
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
                e.actions = Vec::with_capacity(self.max_steps * self.action_dim());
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
            prev_peaks: self.counted_peaks(&trial),
            trial,
            last,
            last_extra: [0.0; DOF],
            t_end,
            quiet: 0,
            steps: 0,
            done: false,
            actions: Vec::with_capacity(self.max_steps * self.action_dim()),
        })
    }

    /// Episode `seed` replayed through `actions` (the actions taken since its reset, as
    /// [`TickEpisode::actions`] records them, [`TickTask::action_dim`] entries per step): bit
    /// for bit the episode that took them, since an episode is a function of its seed and its
    /// actions. Writes its observation into `obs` (length [`TickTask::obs_dim`]). Errors, naming
    /// `what`, if the episode ends before its last action (the actions are not one episode's),
    /// if their count is not a multiple of the action's length, or if an action is not finite.
    pub fn replay(
        &self,
        what: &str,
        seed: u64,
        actions: &[f64],
        obs: &mut [f32],
    ) -> Result<TickEpisode> {
        let n = self.action_dim();
        if actions.len() % n != 0 {
            return Err(Error::InvalidArgument {
                what: what.into(),
                message: format!(
                    "expected {n} action entries per step (action_joints {:?}), found {} in all",
                    self.options.action_joints.joints(),
                    actions.len()
                ),
            });
        }
        let mut e = self.reset(seed)?;
        self.observe(&e, obs)?;
        for (k, a) in actions.chunks_exact(n).enumerate() {
            if e.done {
                return Err(Error::InvalidArgument {
                    what: what.into(),
                    message: format!(
                        "expected the actions of one episode, found {} where episode seed \
                         {seed} ends after {k}",
                        actions.len() / n
                    ),
                });
            }
            self.step_actions(&mut e, a, obs)?;
        }
        Ok(e)
    }

    /// Writes the observation of `e` into `out` (length [`TickTask::obs_dim`]); see
    /// [`TICK_OBS_NAMES`]: the measured `q` (rad), `qd` (rad/s) the next command reads, the
    /// measured `tau_J - g(q)` and `tau_ext_hat_filtered` of the last tick (N m), the last
    /// joint-7 command after the torque interface (N m), the time to the planned impact
    /// `T_h - t` (s), the target (N or N s) and the agent's last extra joint-7 torque (N m);
    /// then, per joint acting after the switch, its last command after the torque interface and
    /// the agent's last extra torque on it as applied (N m; zero before the switch); with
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
        out[4 * DOF + 3] = e.last_extra[6] as f32;
        let mut k = TICK_OBS_DIM;
        for j in self.options.action_joints.post_contact() {
            out[k] = o.tau_cmd[j - 1] as f32;
            out[k + 1] = e.last_extra[j - 1] as f32;
            k += 2;
        }
        if self.setup.options().privileged_obs {
            let p = &mut out[k..];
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

    /// The extra torque on joint `j` (1-based) of `action` (clipped to [-1, 1], N m): scaled
    /// by `tau7_max_nm` on joint 7, by `post_tau_max_nm` on the others.
    pub fn joint_action_to_torque(&self, j: usize, action: f64) -> f64 {
        if j == DOF {
            self.action_to_torque(action)
        } else {
            action.clamp(-1.0, 1.0) * self.options.post_tau_max_nm
        }
    }

    /// The extra torques applied in `e`'s last step, per joint (N m; zero on a joint acting
    /// after the switch before it).
    pub fn last_extra(&self, e: &TickEpisode) -> [f64; DOF] {
        e.last_extra
    }

    /// The episode's extra joint-7 torques as a controller preset named `name`: the task's base
    /// preset with a table pulse (`t0` the window's start, one value per tick taken) holding
    /// them, and the task's strike speed if the options set one. Run by `hammer compare` or
    /// `hammer experiment --controller`, it applies the same torques open loop; on the
    /// episode's own experiment and seed it replays the episode bit for bit (a test), and on an
    /// experiment's trials it shows how the learned pulse does against the analytic ones.
    ///
    /// Errors if the episode has taken no step, if the agent acts on more than joint 7 (a
    /// closed loop after contact is no open-loop pulse), or if the base preset has a table
    /// pulse of its own (one table per preset: the export would drop it).
    pub fn pulse_preset(&self, e: &TickEpisode, name: &str) -> Result<ControllerParams> {
        if !self.options.action_joints.is_joint_7_only() {
            return Err(Error::InvalidArgument {
                what: "pulse_preset".into(),
                message: format!(
                    "expected an episode acting on joint 7 alone (action_joints [7]), found \
                     action_joints {:?}: a closed loop after contact is no open-loop pulse",
                    self.options.action_joints.joints()
                ),
            });
        }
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
    /// and scaled by `tau7_max_nm`); writes the next observation into `obs`. For a task acting
    /// on joint 7 alone: [`TickTask::step_actions`] with `[action]`.
    pub fn step(&self, e: &mut TickEpisode, action: f64, obs: &mut [f32]) -> Result<TickStep> {
        self.step_actions(e, &[action], obs)
    }

    /// One control tick with the extra torques of `actions` (one finite entry per acting joint,
    /// [`TickOptions::action_joints`]; each clipped to [-1, 1] and scaled by
    /// [`TickTask::joint_action_to_torque`]): joint 7's over the whole window, the others' once
    /// the controller is in M3; writes the next observation into `obs`.
    ///
    /// The reward: `reward_tau = -w_tau * sum_j w_j (P_j - P_j,prev) / tau_max_j`, the growth of
    /// the running peaks `P_j` of `|tau_J - g|` of the counted joints in this tick (over M2 and
    /// M3, or over the reaction window: [`TickOptions::peak_window`]; `w_j` the
    /// [`TickOptions::joint_weights`]; over an episode the terms sum to the peaks' growth over
    /// the window), and in the last step the target term
    /// `-w_target * |achieved - target| / target` (with [`TickOptions::target_band`]
    /// `-w_target * max(0, |achieved - target| / target - band)`). Allocation-free.
    pub fn step_actions(
        &self,
        e: &mut TickEpisode,
        actions: &[f64],
        obs: &mut [f32],
    ) -> Result<TickStep> {
        let n = self.action_dim();
        if actions.len() != n {
            return Err(Error::Shape {
                what: "action".into(),
                expected: format!("({n},)"),
                found: format!("({},)", actions.len()),
            });
        }
        if e.done {
            return Err(Error::InvalidArgument {
                what: "step".into(),
                message: "expected an episode in progress, found a finished one: call reset()"
                    .into(),
            });
        }
        if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
            return Err(Error::NonFinite {
                what: "action".into(),
                index: i,
                value: actions[i],
            });
        }
        let (mut always, mut after) = ([0.0; DOF], [0.0; DOF]);
        for (&j, &a) in self.options.action_joints.joints().iter().zip(actions) {
            let x = self.joint_action_to_torque(j, a);
            if j == DOF {
                always[j - 1] = x;
            } else {
                after[j - 1] = x;
            }
        }
        let row = e.trial.step_with(&always, &after)?;
        e.actions.extend_from_slice(actions);
        e.last = row;
        let switched = row.mode >= Mode::M3;
        // Each joint is in one of the two (joint 7 in `always`, the others in `after`).
        e.last_extra = always;
        if switched {
            for j in self.options.action_joints.post_contact() {
                e.last_extra[j - 1] = after[j - 1];
            }
        }
        e.steps += 1;
        let opts = self.setup.options();
        let tau_max = self.setup.tau_max();
        let peaks = self.counted_peaks(&e.trial);
        let w = &self.options.joint_weights;
        let mut growth = 0.0;
        for &j in &opts.reward.joints {
            growth += w[j - 1] * ((peaks[j - 1] - e.prev_peaks[j - 1]) / tau_max[j - 1]);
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
                .final_terms(
                    &m.peak_tau_nm,
                    m.peak_force_n,
                    impulse_ns,
                    &e.ep,
                    self.options.target_band,
                )
                .target;
            metrics = Some(TickMetrics {
                peak_tau_nm: m.peak_tau_nm,
                peak_tau_reaction_nm: *e.trial.reaction_peaks(),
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
