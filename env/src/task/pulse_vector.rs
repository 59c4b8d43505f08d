//! [`VecPulseTask`]: N one-decision strikes of one [`PulseTask`] run in parallel (rayon), the
//! native batch behind `FR3HammerPulse`'s vector environments.
//!
//! Every episode is one step, so the batch has no autoreset of its own: the caller passes the
//! next episodes' seeds with the actions (drawn as its single environments draw them), and each
//! strike is a function of its episode and action only, so a batch reproduces N single
//! environments bit for bit, whatever the thread count.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::DOF;

use super::options::Episode;
use super::pulse::{ACTION_DIM, PulseTask};
use super::vector::check_len;

/// The caller's output buffers of one batched strike (N environments, D = the observation's
/// length).
pub struct PulseVecOutput<'a> {
    /// The next episodes' observations (N x D, row-major); with no next seeds, the struck
    /// episodes' (the same as at their reset: the pulse task observes only the plan).
    pub obs: &'a mut [f32],
    /// Rewards (N).
    pub reward: &'a mut [f64],
    /// The torque term of the reward (N).
    pub reward_tau: &'a mut [f64],
    /// The target term of the reward (N).
    pub reward_target: &'a mut [f64],
    /// Peak `|tau_J - g|` per joint over M2 and M3 (N x 7, N m).
    pub peak_tau_nm: &'a mut [f64],
    /// Peak force (N, in N).
    pub peak_force_n: &'a mut [f64],
    /// Delivered impulse over 5 ms from the first contact tick (N, in N s).
    pub impulse_ns: &'a mut [f64],
    /// The first contact's time from the trial's start (N, in s; NaN without contact).
    pub contact_time_s: &'a mut [f64],
    /// The decision variables that were run, in SI units (N x 5: alpha, gamma, t_margin, beta,
    /// zeta).
    pub params: &'a mut [f64],
    /// The struck episodes' seeds (N).
    pub seeds: &'a mut [u64],
}

/// One environment's strike result, before it is copied out.
struct Strike {
    reward_tau: f64,
    reward_target: f64,
    peak_tau: [f64; DOF],
    peak_force: f64,
    impulse: f64,
    contact_time: f64,
    params: [f64; ACTION_DIM],
    seed: u64,
}

/// N one-decision environments of one task.
pub struct VecPulseTask {
    task: PulseTask,
    episodes: Vec<Option<Episode>>,
    obs: Vec<Vec<f64>>,
}

impl VecPulseTask {
    /// `n` environments of `task` (n >= 1); start them with [`VecPulseTask::reset`].
    pub fn new(task: PulseTask, n: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::InvalidArgument {
                what: "num_envs".into(),
                message: "expected at least one environment, found 0".into(),
            });
        }
        Ok(Self {
            task,
            episodes: vec![None; n],
            obs: vec![Vec::new(); n],
        })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.episodes.len()
    }

    /// The task.
    pub fn task(&self) -> &PulseTask {
        &self.task
    }

    /// Starts environment `i`'s episode with `seeds[i]` and writes the observations (N x D).
    pub fn reset(&mut self, seeds: &[u64], obs: &mut [f32]) -> Result<()> {
        let (n, d) = (self.num_envs(), self.task.obs_dim());
        check_len("seeds", seeds, n)?;
        check_len("observation buffer", obs, n * d)?;
        for (i, &seed) in seeds.iter().enumerate() {
            let (ep, o) = self.task.reset(seed);
            self.episodes[i] = Some(ep);
            self.obs[i] = o;
        }
        self.write_obs(obs);
        Ok(())
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let d = self.task.obs_dim();
        for (o, src) in obs.chunks_exact_mut(d).zip(&self.obs) {
            for (x, &v) in o.iter_mut().zip(src) {
                *x = v as f32;
            }
        }
    }

    /// Strikes every environment's episode with its action (`actions`, N x 5 row-major,
    /// finite) in parallel and writes the figures into `out`; with `next_seeds` (N), starts the
    /// next episodes (whose observations `out.obs` then holds), else the environments need a
    /// [`VecPulseTask::reset`] before they strike again.
    pub fn step(
        &mut self,
        actions: &[f64],
        next_seeds: Option<&[u64]>,
        out: PulseVecOutput<'_>,
    ) -> Result<()> {
        check_len("actions", actions, self.num_envs() * ACTION_DIM)?;
        self.run(actions, None, next_seeds, out)
    }

    /// As [`Self::step`] with physical values (N x 5 row-major: alpha N m, gamma 1/s, t_margin
    /// s, beta N, zeta 1/s) in place of actions and, with `speeds` (N, m/s), each strike
    /// replanned at its face speed ([`PulseTask::strike`]).
    pub fn strike(
        &mut self,
        values: &[f64],
        speeds: Option<&[f64]>,
        next_seeds: Option<&[u64]>,
        out: PulseVecOutput<'_>,
    ) -> Result<()> {
        let n = self.num_envs();
        check_len("values", values, n * ACTION_DIM)?;
        if let Some(v) = speeds {
            check_len("speeds", v, n)?;
            crate::error::check_finite("speeds", v)?;
        }
        self.run(values, Some(speeds), next_seeds, out)
    }

    /// `physical`: None, `input` holds actions; Some(speeds), physical values and speeds.
    fn run(
        &mut self,
        actions: &[f64],
        physical: Option<Option<&[f64]>>,
        next_seeds: Option<&[u64]>,
        out: PulseVecOutput<'_>,
    ) -> Result<()> {
        let (n, d) = (self.num_envs(), self.task.obs_dim());
        crate::error::check_finite("actions", actions)?;
        check_len("obs buffer", out.obs, n * d)?;
        check_len("peak_tau buffer", out.peak_tau_nm, n * DOF)?;
        check_len("params buffer", out.params, n * ACTION_DIM)?;
        check_len("seeds buffer", out.seeds, n)?;
        for (what, b) in [
            ("reward buffer", &*out.reward),
            ("reward_tau buffer", &*out.reward_tau),
            ("reward_target buffer", &*out.reward_target),
            ("peak_force buffer", &*out.peak_force_n),
            ("impulse buffer", &*out.impulse_ns),
            ("contact time buffer", &*out.contact_time_s),
        ] {
            check_len(what, b, n)?;
        }
        if let Some(s) = next_seeds {
            check_len("next_seeds", s, n)?;
        }
        let episodes: Vec<Episode> = self
            .episodes
            .iter()
            .map(|e| {
                e.ok_or_else(|| Error::InvalidArgument {
                    what: "step".into(),
                    message: "expected reset() before striking (or next seeds with the last \
                              step)"
                        .into(),
                })
            })
            .collect::<Result<_>>()?;
        let task = &self.task;
        let strike = |(i, (ep, a)): (usize, (&Episode, &[f64]))| -> Result<Strike> {
            let s = match physical {
                None => task.step(ep, a)?,
                Some(speeds) => {
                    let v: [f64; ACTION_DIM] = std::array::from_fn(|k| a[k]);
                    task.strike(ep, &v, speeds.map(|s| s[i]))?
                }
            };
            Ok(Strike {
                reward_tau: s.reward.tau,
                reward_target: s.reward.target,
                peak_tau: s.metrics.peak_tau_nm,
                peak_force: s.metrics.peak_force_n,
                impulse: s.metrics.impulse_ns,
                contact_time: s.metrics.contact_time_s.unwrap_or(f64::NAN),
                params: [
                    s.params.alpha,
                    s.params.gamma,
                    s.params.t_margin,
                    s.params.beta,
                    s.params.zeta,
                ],
                seed: ep.seed,
            })
        };
        let pairs: Vec<(usize, (&Episode, &[f64]))> = episodes
            .iter()
            .zip(actions.chunks_exact(ACTION_DIM))
            .enumerate()
            .collect();
        let strikes: Vec<Strike> = if n == 1 {
            pairs.into_iter().map(strike).collect::<Result<_>>()?
        } else {
            pairs.into_par_iter().map(strike).collect::<Result<_>>()?
        };
        for (i, s) in strikes.iter().enumerate() {
            out.reward[i] = s.reward_tau + s.reward_target;
            out.reward_tau[i] = s.reward_tau;
            out.reward_target[i] = s.reward_target;
            out.peak_tau_nm[i * DOF..(i + 1) * DOF].copy_from_slice(&s.peak_tau);
            out.peak_force_n[i] = s.peak_force;
            out.impulse_ns[i] = s.impulse;
            out.contact_time_s[i] = s.contact_time;
            out.params[i * ACTION_DIM..(i + 1) * ACTION_DIM].copy_from_slice(&s.params);
            out.seeds[i] = s.seed;
        }
        match next_seeds {
            Some(seeds) => {
                for (i, &seed) in seeds.iter().enumerate() {
                    let (ep, o) = self.task.reset(seed);
                    self.episodes[i] = Some(ep);
                    self.obs[i] = o;
                }
            }
            None => self.episodes.iter_mut().for_each(|e| *e = None),
        }
        self.write_obs(out.obs);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::PulseOptions;

    struct Buffers {
        obs: Vec<f32>,
        reward: Vec<f64>,
        tau: Vec<f64>,
        target: Vec<f64>,
        peak: Vec<f64>,
        force: Vec<f64>,
        impulse: Vec<f64>,
        contact: Vec<f64>,
        params: Vec<f64>,
        seeds: Vec<u64>,
    }

    impl Buffers {
        fn new(n: usize, d: usize) -> Self {
            Self {
                obs: vec![0.0; n * d],
                reward: vec![0.0; n],
                tau: vec![0.0; n],
                target: vec![0.0; n],
                peak: vec![0.0; n * DOF],
                force: vec![0.0; n],
                impulse: vec![0.0; n],
                contact: vec![0.0; n],
                params: vec![0.0; n * ACTION_DIM],
                seeds: vec![0; n],
            }
        }

        fn out(&mut self) -> PulseVecOutput<'_> {
            PulseVecOutput {
                obs: &mut self.obs,
                reward: &mut self.reward,
                reward_tau: &mut self.tau,
                reward_target: &mut self.target,
                peak_tau_nm: &mut self.peak,
                peak_force_n: &mut self.force,
                impulse_ns: &mut self.impulse,
                contact_time_s: &mut self.contact,
                params: &mut self.params,
                seeds: &mut self.seeds,
            }
        }
    }

    /// Three randomized environments struck twice equal three single tasks stepped alone, bit
    /// for bit, on one thread or two; bad input is an error, never a panic.
    #[test]
    fn a_batch_reproduces_single_environments_on_any_thread_count() {
        let options = PulseOptions {
            task: crate::task::TaskOptions {
                randomize: true,
                ..Default::default()
            },
            ..Default::default()
        };
        let task = PulseTask::new(options).unwrap();
        let d = task.obs_dim();
        let actions: Vec<f64> = (0..3 * ACTION_DIM)
            .map(|k| ((k as f64) * 0.37).sin())
            .collect();
        type Round = (Vec<f64>, Vec<f64>, Vec<f32>, Vec<f64>);
        let run = |threads: usize| -> Vec<Round> {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut v = VecPulseTask::new(task.clone(), 3).unwrap();
                let mut b = Buffers::new(3, d);
                v.reset(&[1, 2, 3], &mut b.obs).unwrap();
                let mut got = Vec::new();
                for next in [[4u64, 5, 6], [7, 8, 9]] {
                    v.step(&actions, Some(&next), b.out()).unwrap();
                    got.push((
                        b.reward.clone(),
                        b.peak.clone(),
                        b.obs.clone(),
                        b.contact.clone(),
                    ));
                }
                got
            })
        };
        let one = run(1);
        assert_eq!(one, run(2));
        for (round, seeds) in [[1u64, 2, 3], [4, 5, 6]].iter().enumerate() {
            for (i, &seed) in seeds.iter().enumerate() {
                let (ep, _) = task.reset(seed);
                let s = task
                    .step(&ep, &actions[i * ACTION_DIM..(i + 1) * ACTION_DIM])
                    .unwrap();
                assert_eq!(one[round].0[i], s.reward.total());
                assert_eq!(
                    &one[round].1[i * DOF..(i + 1) * DOF],
                    &s.metrics.peak_tau_nm
                );
                assert_eq!(Some(one[round].3[i]), s.metrics.contact_time_s);
            }
        }
        let mut v = VecPulseTask::new(task.clone(), 3).unwrap();
        let mut b = Buffers::new(3, d);
        assert!(v.step(&actions, None, b.out()).is_err(), "before reset");
        v.reset(&[1, 2, 3], &mut b.obs).unwrap();
        assert!(
            v.step(&actions[..5], None, b.out()).is_err(),
            "short actions"
        );
        let mut nan = actions.clone();
        nan[4] = f64::NAN;
        assert!(v.step(&nan, None, b.out()).is_err(), "NaN action");
        assert!(VecPulseTask::new(task, 0).is_err());
    }
}
