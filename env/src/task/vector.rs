//! [`VecTickTask`]: N episodes of one [`TickTask`] stepped in parallel (rayon), with the
//! autoreset of Gymnasium's vector API ([`Autoreset::NextStep`]) or of Stable-Baselines3
//! ([`Autoreset::SameStep`]).
//!
//! Sub-environment `i` seeded with `s` draws the same episodes as a single environment seeded
//! with `s` ([`EpisodeSeeds`]), and each episode is a function of its seed and actions only, so a
//! batch reproduces N single environments bit for bit, whatever the thread count.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::DOF;

use super::seeds::EpisodeSeeds;
use super::tick::{TickEpisode, TickMetrics, TickTask};

/// When a finished sub-environment starts its next episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Autoreset {
    /// In the step after the one that ended it (Gymnasium 1.x's default): that step ignores the
    /// action and returns the reset observation with reward 0, not terminated.
    NextStep,
    /// In the step that ended it (SB3): the step returns the new episode's first observation,
    /// the ended episode's last one goes to the final-observation buffer.
    SameStep,
}

/// The caller's output buffers of one batched step (N = number of environments, D = the
/// observation's length). Entries of the `final_*` buffers are written only where `terminated`.
pub struct VecOutput<'a> {
    /// Observations (N x D, row-major).
    pub obs: &'a mut [f32],
    /// Rewards (N).
    pub reward: &'a mut [f64],
    /// The torque term of the reward (N).
    pub reward_tau: &'a mut [f64],
    /// The target term of the reward (N).
    pub reward_target: &'a mut [f64],
    /// Whether the step ended the episode (N).
    pub terminated: &'a mut [bool],
    /// Whether the step was a next-step autoreset (N; [`Autoreset::NextStep`] only).
    pub reset: &'a mut [bool],
    /// The ended episode's last observation (N x D; [`Autoreset::SameStep`] only).
    pub final_obs: &'a mut [f32],
    /// The ended episode's peak `|tau_J - g|` per joint (N x 7, N m).
    pub peak_tau_nm: &'a mut [f64],
    /// The ended episode's peak force (N, in N).
    pub peak_force_n: &'a mut [f64],
    /// The ended episode's delivered impulse (N, in N s).
    pub impulse_ns: &'a mut [f64],
    /// The ended episode's length in steps (N).
    pub episode_steps: &'a mut [u64],
}

/// A shape error unless `buf` holds `n` entries (the batches' buffer and argument check).
pub(super) fn check_len<T>(what: &str, buf: &[T], n: usize) -> Result<()> {
    if buf.len() == n {
        Ok(())
    } else {
        Err(Error::Shape {
            what: what.into(),
            expected: format!("({n},)"),
            found: format!("({},)", buf.len()),
        })
    }
}

/// What a sub-environment's continuation depends on ([`VecTickTask::state`]): its seed stream
/// and its episode, as the episode's seed and the actions taken since its reset (replayed by
/// [`VecTickTask::restore`], bit for bit).
#[derive(Clone, Debug, PartialEq)]
pub struct SlotState {
    /// The seed stream, past the episode's seed.
    pub seeds: EpisodeSeeds,
    /// The episode's seed: the stream's last ([`EpisodeSeeds::drawn`] - 1-th) seed.
    pub episode_seed: u64,
    /// The episode's actions so far, flat ([`TickTask::action_dim`] per step; its last one
    /// ended it if the slot waits for its next-step reset).
    pub actions: Vec<f64>,
}

/// One sub-environment: its seed stream, its episode and its scratch buffers.
struct Slot {
    seeds: EpisodeSeeds,
    episode: Option<TickEpisode>,
    needs_reset: bool,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    reward_tau: f64,
    reward_target: f64,
    terminated: bool,
    reset: bool,
    metrics: Option<TickMetrics>,
}

impl Slot {
    fn start(&mut self, task: &TickTask) -> Result<()> {
        let e = task.reset(self.seeds.next_seed())?;
        task.observe(&e, &mut self.obs)?;
        self.episode = Some(e);
        self.needs_reset = false;
        Ok(())
    }

    fn step(&mut self, task: &TickTask, action: &[f64], mode: Autoreset) -> Result<()> {
        self.reset = false;
        self.terminated = false;
        self.reward_tau = 0.0;
        self.reward_target = 0.0;
        self.metrics = None;
        if self.needs_reset {
            self.start(task)?;
            self.reset = true;
            return Ok(());
        }
        let e = self
            .episode
            .as_mut()
            .ok_or_else(|| Error::InvalidArgument {
                what: "step".into(),
                message: "expected reset() before the first step".into(),
            })?;
        let s = task.step_actions(e, action, &mut self.obs)?;
        self.reward_tau = s.reward.tau;
        self.reward_target = s.reward.target;
        self.terminated = s.terminated;
        self.metrics = s.metrics;
        if s.terminated {
            match mode {
                Autoreset::NextStep => self.needs_reset = true,
                Autoreset::SameStep => {
                    self.final_obs.copy_from_slice(&self.obs);
                    self.start(task)?;
                }
            }
        }
        Ok(())
    }
}

/// N tick episodes of one task.
pub struct VecTickTask {
    task: TickTask,
    mode: Autoreset,
    slots: Vec<Slot>,
    /// Whether [`VecTickTask::reset`] has run (since construction or [`VecTickTask::set_seeds`]).
    started: bool,
}

impl VecTickTask {
    /// `n` environments of `task` (n >= 1) with autoreset `mode`; seed them with
    /// [`VecTickTask::reset`].
    pub fn new(task: TickTask, n: usize, mode: Autoreset) -> Result<Self> {
        if n == 0 {
            return Err(Error::InvalidArgument {
                what: "num_envs".into(),
                message: "expected at least one environment, found 0".into(),
            });
        }
        let d = task.obs_dim();
        let slots = (0..n)
            .map(|_| Slot {
                seeds: EpisodeSeeds::default(),
                episode: None,
                needs_reset: true,
                obs: vec![0.0; d],
                final_obs: vec![0.0; d],
                reward_tau: 0.0,
                reward_target: 0.0,
                terminated: false,
                reset: false,
                metrics: None,
            })
            .collect();
        Ok(Self {
            task,
            mode,
            slots,
            started: false,
        })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// The task.
    pub fn task(&self) -> &TickTask {
        &self.task
    }

    /// The autoreset mode.
    pub fn mode(&self) -> Autoreset {
        self.mode
    }

    /// The seed streams (for pickling).
    pub fn seeds(&self) -> Vec<EpisodeSeeds> {
        self.slots.iter().map(|s| s.seeds).collect()
    }

    /// Resets every environment (in parallel) and writes the observations into `obs` (N x D).
    /// With `seeds`, environment `i` is seeded with `seeds[i]` first; without, each takes the
    /// next seed of its stream.
    pub fn reset(&mut self, seeds: Option<&[u64]>, obs: &mut [f32]) -> Result<()> {
        let (n, d) = (self.slots.len(), self.task.obs_dim());
        check_len("observation buffer", obs, n * d)?;
        if let Some(s) = seeds {
            check_len("seeds", s, n)?;
            for (slot, &seed) in self.slots.iter_mut().zip(s) {
                slot.seeds = EpisodeSeeds::new(seed);
            }
        }
        let task = &self.task;
        if self.slots.len() == 1 {
            // One environment: on the calling thread (no hand-over to the pool).
            self.slots[0].start(task)?;
        } else {
            self.slots
                .par_iter_mut()
                .map(|s| s.start(task))
                .collect::<Result<()>>()?;
        }
        for (slot, o) in self.slots.iter().zip(obs.chunks_exact_mut(d)) {
            o.copy_from_slice(&slot.obs);
        }
        self.started = true;
        Ok(())
    }

    /// Whether the environments have been reset (stepping needs it).
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Restores the seed streams (pickling) without resetting; call [`VecTickTask::reset`]
    /// before stepping again.
    pub fn set_seeds(&mut self, seeds: &[EpisodeSeeds]) -> Result<()> {
        check_len("seeds", seeds, self.slots.len())?;
        for (slot, s) in self.slots.iter_mut().zip(seeds) {
            slot.seeds = *s;
            slot.episode = None;
            slot.needs_reset = true;
        }
        self.started = false;
        Ok(())
    }

    /// Every environment's state (after [`VecTickTask::reset`]): with
    /// [`VecTickTask::restore`], a batch that continues bit for bit as this one does.
    pub fn state(&self) -> Result<Vec<SlotState>> {
        if !self.started {
            return Err(Error::InvalidArgument {
                what: "state".into(),
                message: "expected reset() before state()".into(),
            });
        }
        self.slots
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let e = s.episode.as_ref().ok_or_else(|| Error::InvalidArgument {
                    what: format!("state[{i}]"),
                    message: "expected an episode after reset(), found none".into(),
                })?;
                Ok(SlotState {
                    seeds: s.seeds,
                    episode_seed: e.episode().seed,
                    actions: e.actions().to_vec(),
                })
            })
            .collect()
    }

    /// Restores [`VecTickTask::state`]'s `states` (N) and writes the observations into `obs`
    /// (N x D): each episode is replayed from its seed through its actions (in parallel), so
    /// the batch steps on as the one whose state it was, bit for bit. Errors, naming the
    /// entry, if an episode's seed is not its stream's last, if its actions end it early (or
    /// at all, in [`Autoreset::SameStep`], which restarts an ended episode in its last step),
    /// or if the shapes differ; the batch is then as it was.
    pub fn restore(&mut self, states: &[SlotState], obs: &mut [f32]) -> Result<()> {
        let (n, d) = (self.slots.len(), self.task.obs_dim());
        check_len("state", states, n)?;
        check_len("observation buffer", obs, n * d)?;
        for (i, st) in states.iter().enumerate() {
            let last = st.seeds.drawn.checked_sub(1).map(|k| {
                EpisodeSeeds {
                    base: st.seeds.base,
                    drawn: k,
                }
                .next_seed()
            });
            if last != Some(st.episode_seed) {
                return Err(Error::InvalidArgument {
                    what: format!("state[{i}]"),
                    message: format!(
                        "expected the episode seed drawn last from its stream (base {}, {} \
                         drawn), found {}",
                        st.seeds.base, st.seeds.drawn, st.episode_seed
                    ),
                });
            }
        }
        let (task, mode) = (&self.task, self.mode);
        let replay = |(i, st): (usize, &SlotState)| -> Result<(TickEpisode, Vec<f32>)> {
            let what = format!("state[{i}]");
            let mut o = vec![0.0; d];
            let e = task.replay(&what, st.episode_seed, &st.actions, &mut o)?;
            if e.is_done() && mode == Autoreset::SameStep {
                return Err(Error::InvalidArgument {
                    what,
                    message: format!(
                        "expected an episode in progress (a same-step batch restarts an ended \
                         one), found episode seed {} ended by its {} actions",
                        st.episode_seed,
                        st.actions.len()
                    ),
                });
            }
            Ok((e, o))
        };
        let replayed: Vec<(TickEpisode, Vec<f32>)> = if n == 1 {
            states
                .iter()
                .enumerate()
                .map(replay)
                .collect::<Result<_>>()?
        } else {
            states
                .par_iter()
                .enumerate()
                .map(replay)
                .collect::<Result<_>>()?
        };
        // Every episode replayed: only now the batch changes (an error leaves it as it was).
        for ((slot, st), (e, o)) in self.slots.iter_mut().zip(states).zip(replayed) {
            slot.seeds = st.seeds;
            slot.needs_reset = e.is_done();
            slot.episode = Some(e);
            slot.obs.copy_from_slice(&o);
        }
        for (slot, o) in self.slots.iter().zip(obs.chunks_exact_mut(d)) {
            o.copy_from_slice(&slot.obs);
        }
        self.started = true;
        Ok(())
    }

    /// Steps every environment with its action (`actions`, N x A row-major, A =
    /// [`TickTask::action_dim`], finite) in parallel and writes the results into `out`.
    /// Allocation-free except for the episode resets.
    pub fn step(&mut self, actions: &[f64], out: VecOutput<'_>) -> Result<()> {
        let (n, d) = (self.slots.len(), self.task.obs_dim());
        if !self.started {
            return Err(Error::InvalidArgument {
                what: "step".into(),
                message: "expected reset() before the first step".into(),
            });
        }
        let a = self.task.action_dim();
        check_len("actions", actions, n * a)?;
        crate::error::check_finite("actions", actions)?;
        check_len("obs buffer", out.obs, n * d)?;
        check_len("final_obs buffer", out.final_obs, n * d)?;
        check_len("peak_tau buffer", out.peak_tau_nm, n * DOF)?;
        for (what, b) in [
            ("reward buffer", &*out.reward),
            ("reward_tau buffer", &*out.reward_tau),
            ("reward_target buffer", &*out.reward_target),
            ("peak_force buffer", &*out.peak_force_n),
            ("impulse buffer", &*out.impulse_ns),
        ] {
            check_len(what, b, n)?;
        }
        check_len("terminated buffer", out.terminated, n)?;
        check_len("reset buffer", out.reset, n)?;
        check_len("episode_steps buffer", out.episode_steps, n)?;
        let (task, mode) = (&self.task, self.mode);
        if n == 1 {
            // One environment: on the calling thread (a pool hand-over costs more than a tick).
            self.slots[0].step(task, actions, mode)?;
        } else {
            self.slots
                .par_iter_mut()
                .zip(actions.par_chunks_exact(a))
                .map(|(s, act)| s.step(task, act, mode))
                .collect::<Result<()>>()?;
        }
        for (i, s) in self.slots.iter().enumerate() {
            out.obs[i * d..(i + 1) * d].copy_from_slice(&s.obs);
            out.reward_tau[i] = s.reward_tau;
            out.reward_target[i] = s.reward_target;
            out.reward[i] = s.reward_tau + s.reward_target;
            out.terminated[i] = s.terminated;
            out.reset[i] = s.reset;
            if let Some(m) = s.metrics {
                if mode == Autoreset::SameStep {
                    out.final_obs[i * d..(i + 1) * d].copy_from_slice(&s.final_obs);
                }
                out.peak_tau_nm[i * DOF..(i + 1) * DOF].copy_from_slice(&m.peak_tau_nm);
                out.peak_force_n[i] = m.peak_force_n;
                out.impulse_ns[i] = m.impulse_ns;
                out.episode_steps[i] = m.steps as u64;
            }
        }
        Ok(())
    }
}
