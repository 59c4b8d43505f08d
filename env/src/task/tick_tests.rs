use super::*;
use crate::Error;
use crate::experiment::Variant;
use crate::model::DOF;

fn task(options: TickOptions) -> TickTask {
    TickTask::new(options).expect("task")
}

/// Runs episode `seed` with `policy(step) -> action`; returns the observations, the reward
/// terms and the final metrics.
fn run(
    t: &TickTask,
    seed: u64,
    policy: impl Fn(usize) -> f64,
) -> (Vec<Vec<f32>>, Vec<RewardTerms>, TickMetrics) {
    let mut e = t.reset(seed).unwrap();
    let mut obs = vec![0.0f32; t.obs_dim()];
    t.observe(&e, &mut obs).unwrap();
    let mut all = vec![obs.clone()];
    let mut rewards = Vec::new();
    loop {
        let a = policy(e.steps());
        let s = t.step(&mut e, a, &mut obs).unwrap();
        all.push(obs.clone());
        rewards.push(s.reward);
        if s.terminated {
            return (all, rewards, s.metrics.expect("metrics in the last step"));
        }
        assert!(s.metrics.is_none());
    }
}

fn bits(v: &[Vec<f32>]) -> Vec<Vec<u32>> {
    v.iter()
        .map(|o| o.iter().map(|x| x.to_bits()).collect())
        .collect()
}

/// With zero actions the episode is the experiment's trial of the base preset, tick for tick.
#[test]
fn zero_actions_reproduce_the_trial() {
    let t = task(TickOptions::default());
    let (obs, _, m) = run(&t, 5, |_| 0.0);
    let ep = t.setup().new_episode(5);
    let exp = t.setup().episode_experiment(&ep);
    let trial = exp
        .run_trial(t.setup().base(), 0, 5, &Variant::nominal(), true)
        .unwrap();
    let k0 = trial
        .rows
        .iter()
        .position(|r| r.t >= exp.plan.timing.t_h - 0.04 - 1e-9)
        .unwrap();
    for (s, o) in obs.iter().enumerate().skip(1) {
        let r = &trial.rows[k0 + s - 1];
        for i in 0..DOF {
            assert_eq!(o[2 * DOF + i], (r.out.tau_j[i] - r.out.gravity[i]) as f32);
        }
        assert_eq!(o[4 * DOF], r.out.tau_cmd[6] as f32);
    }
    assert!(m.peak_force_n > 100.0, "{m:?}");
    assert_eq!(m.peak_force_n, trial.metrics.peak_force_n);
    // On the fitted default the head stays on the plate after the impact until the window's
    // end (the damped grip does not rebound; docs/calibration.md, "The second strike").
    assert!(
        m.contact_time_s.is_some() && m.steps == t.max_steps(),
        "{m:?}"
    );
}

/// An episode ends once the contact has settled, before the window's end, where the head
/// leaves the plate: on the rigid hammer (`model = "stiff"`).
#[test]
fn an_episode_ends_when_the_contact_settles() {
    let source = crate::config::ConfigSource::embedded()
        .with_model("stiff")
        .unwrap();
    let t = TickTask::with_source(&source, TickOptions::default()).unwrap();
    let (_, _, m) = run(&t, 5, |_| 0.0);
    assert!(
        m.contact_time_s.is_some() && m.steps < t.max_steps(),
        "{m:?}"
    );
}

#[test]
fn episodes_are_seeded_and_deterministic() {
    let t = task(TickOptions {
        task: TaskOptions {
            randomize: true,
            sensor_noise: true,
            privileged_obs: true,
            preset: "B".into(),
            ..Default::default()
        },
        ..Default::default()
    });
    let policy = |k: usize| ((k as f64) * 0.37).sin();
    let (oa, ra, ma) = run(&t, 9, policy);
    let (ob, rb, mb) = run(&t, 9, policy);
    assert_eq!(bits(&oa), bits(&ob));
    assert_eq!(ra, rb);
    assert_eq!(ma, mb);
    assert_eq!(oa[0].len(), TICK_OBS_DIM + TICK_PRIVILEGED_DIM);
    let (oc, ..) = run(&t, 10, policy);
    assert_ne!(bits(&oa[..1]), bits(&oc[..1]));
}

#[test]
fn reward_terms_telescope_to_the_peaks() {
    let t = task(TickOptions {
        task: TaskOptions {
            preset: "B".into(),
            reward: RewardWeights {
                w_tau: 0.5,
                w_target: 2.0,
                joints: vec![4, 7],
            },
            ..Default::default()
        },
        ..Default::default()
    });
    let e = t.reset(3).unwrap();
    let start = e.trial().metrics().peak_tau_nm;
    let (_, rewards, m) = run(&t, 3, |k| if k < 30 { 0.5 } else { 0.0 });
    let tau: f64 = rewards.iter().map(|r| r.tau).sum();
    let expect =
        -0.5 * ((m.peak_tau_nm[3] - start[3]) / 87.0 + (m.peak_tau_nm[6] - start[6]) / 12.0);
    assert!((tau - expect).abs() < 1e-12, "{tau} vs {expect}");
    let last = rewards.last().unwrap();
    assert_eq!(last.target, -2.0 * (m.peak_force_n - 1200.0).abs() / 1200.0);
    assert!(rewards[..rewards.len() - 1].iter().all(|r| r.target == 0.0));
}

#[test]
fn impulse_target_and_strike_speed() {
    let t = task(TickOptions {
        task: TaskOptions {
            preset: "B".into(),
            target_kind: TargetKind::Impulse,
            target: 1.5,
            strike_speed_m_s: Some(0.5),
            ..Default::default()
        },
        ..Default::default()
    });
    let v = t.experiment().spec.plan.v_t;
    assert!((v[2] + 0.5).abs() < 1e-12, "{v:?}");
    let (_, rewards, m) = run(&t, 1, |_| 0.0);
    let last = rewards.last().unwrap();
    assert_eq!(last.target, -(m.impulse_ns - 1.5).abs() / 1.5);
    let fast = task(TickOptions::default());
    let (.., m_fast) = run(&fast, 1, |_| 0.0);
    assert!(m.peak_force_n < m_fast.peak_force_n, "{m:?} {m_fast:?}");
}

#[test]
fn bad_input_is_an_error() {
    for o in [
        TickOptions {
            window_before_s: 0.5,
            ..Default::default()
        },
        TickOptions {
            tau7_max_nm: 13.0,
            ..Default::default()
        },
        TickOptions {
            max_after_s: 0.0,
            ..Default::default()
        },
    ] {
        assert!(TickTask::new(o).is_err());
    }
    let t = task(TickOptions::default());
    let mut e = t.reset(0).unwrap();
    let mut obs = vec![0.0; t.obs_dim()];
    assert!(matches!(
        t.step(&mut e, f64::NAN, &mut obs),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        t.step(&mut e, 0.0, &mut [0.0; 3]),
        Err(Error::Shape { .. })
    ));
    while !e.is_done() {
        t.step(&mut e, 0.0, &mut obs).unwrap();
    }
    let err = t.step(&mut e, 0.0, &mut obs).unwrap_err();
    assert!(err.to_string().contains("call reset()"), "{err}");
}

/// Output buffers of a batched step.
pub(super) struct Bufs {
    pub(super) obs: Vec<f32>,
    pub(super) reward: Vec<f64>,
    pub(super) reward_tau: Vec<f64>,
    pub(super) reward_target: Vec<f64>,
    pub(super) terminated: Vec<bool>,
    pub(super) reset: Vec<bool>,
    pub(super) final_obs: Vec<f32>,
    pub(super) peak_tau: Vec<f64>,
    pub(super) peak_force: Vec<f64>,
    pub(super) impulse: Vec<f64>,
    pub(super) steps: Vec<u64>,
}

impl Bufs {
    pub(super) fn new(n: usize, d: usize) -> Self {
        Self {
            obs: vec![0.0; n * d],
            reward: vec![0.0; n],
            reward_tau: vec![0.0; n],
            reward_target: vec![0.0; n],
            terminated: vec![false; n],
            reset: vec![false; n],
            final_obs: vec![0.0; n * d],
            peak_tau: vec![0.0; n * DOF],
            peak_force: vec![0.0; n],
            impulse: vec![0.0; n],
            steps: vec![0; n],
        }
    }

    pub(super) fn out(&mut self) -> VecOutput<'_> {
        VecOutput {
            obs: &mut self.obs,
            reward: &mut self.reward,
            reward_tau: &mut self.reward_tau,
            reward_target: &mut self.reward_target,
            terminated: &mut self.terminated,
            reset: &mut self.reset,
            final_obs: &mut self.final_obs,
            peak_tau_nm: &mut self.peak_tau,
            peak_force_n: &mut self.peak_force,
            impulse_ns: &mut self.impulse,
            episode_steps: &mut self.steps,
        }
    }
}

/// Preset B with randomized setups and sensor noise (no cached start), episodes of at most 20 ms
/// after `T_h`: the batch tests' task.
fn randomized_short() -> TickOptions {
    TickOptions {
        task: TaskOptions {
            randomize: true,
            sensor_noise: true,
            preset: "B".into(),
            ..Default::default()
        },
        max_after_s: 0.02,
        ..Default::default()
    }
}

/// A batch equals N single environments with the same seeds, bit for bit, across episode
/// boundaries, in both autoreset modes.
#[test]
fn batch_equals_single_environments() {
    let t = task(randomized_short());
    let (n, d) = (3, t.obs_dim());
    let action = |i: usize, k: usize| ((i * 7 + k) as f64 * 0.21).sin();
    for mode in [Autoreset::NextStep, Autoreset::SameStep] {
        let mut v = VecTickTask::new(t.clone(), n, mode).unwrap();
        let mut b = Bufs::new(n, d);
        v.reset(Some(&[20, 21, 22]), &mut b.obs).unwrap();
        // The singles: a seed stream each, reset by hand.
        let mut seeds: Vec<EpisodeSeeds> = (20..23).map(EpisodeSeeds::new).collect();
        let mut eps: Vec<TickEpisode> = seeds
            .iter_mut()
            .map(|s| t.reset(s.next_seed()).unwrap())
            .collect();
        let mut pending = [false; 3];
        let mut o = vec![0.0f32; d];
        for (e, want) in eps.iter().zip(b.obs.chunks_exact(d)) {
            t.observe(e, &mut o).unwrap();
            assert_eq!(o, want);
        }
        let mut ended = 0;
        for k in 0..150 {
            let acts: Vec<f64> = (0..n).map(|i| action(i, k)).collect();
            v.step(&acts, b.out()).unwrap();
            for i in 0..n {
                if pending[i] {
                    pending[i] = false;
                    eps[i] = t.reset(seeds[i].next_seed()).unwrap();
                    t.observe(&eps[i], &mut o).unwrap();
                    assert!(b.reset[i] && !b.terminated[i] && b.reward[i] == 0.0);
                } else {
                    let s = t.step(&mut eps[i], acts[i], &mut o).unwrap();
                    assert_eq!(b.reward_tau[i].to_bits(), s.reward.tau.to_bits());
                    assert_eq!(b.reward_target[i].to_bits(), s.reward.target.to_bits());
                    assert_eq!(b.reward[i], s.reward.total());
                    assert_eq!(b.terminated[i], s.terminated);
                    if s.terminated {
                        ended += 1;
                        let m = s.metrics.unwrap();
                        assert_eq!(b.peak_tau[i * DOF..(i + 1) * DOF], m.peak_tau_nm);
                        assert_eq!(b.peak_force[i], m.peak_force_n);
                        assert_eq!(b.steps[i], m.steps as u64);
                        match mode {
                            Autoreset::NextStep => pending[i] = true,
                            Autoreset::SameStep => {
                                assert_eq!(b.final_obs[i * d..(i + 1) * d], o[..]);
                                eps[i] = t.reset(seeds[i].next_seed()).unwrap();
                                t.observe(&eps[i], &mut o).unwrap();
                            }
                        }
                    }
                }
                let got: Vec<u32> = b.obs[i * d..(i + 1) * d]
                    .iter()
                    .map(|x| x.to_bits())
                    .collect();
                let want: Vec<u32> = o.iter().map(|x| x.to_bits()).collect();
                assert_eq!(got, want, "env {i}, step {k}, {mode:?}");
            }
        }
        assert!(ended >= 3, "{ended} episodes ended");
    }
}

/// A batch restored from another's state mid-episode (both autoreset modes, one of them at a
/// next-step reset) steps on as the other, bit for bit; a state that is not the batch's is an
/// error naming its entry, and leaves the batch as it was.
#[test]
fn a_restored_batch_steps_on_bit_for_bit() {
    let t = task(randomized_short());
    let (n, d) = (3, t.obs_dim());
    let action = |i: usize, k: usize| ((i * 5 + k) as f64 * 0.33).cos();
    for mode in [Autoreset::NextStep, Autoreset::SameStep] {
        let mut a = VecTickTask::new(t.clone(), n, mode).unwrap();
        let mut b = VecTickTask::new(t.clone(), n, mode).unwrap();
        let (mut ba, mut bb) = (Bufs::new(n, d), Bufs::new(n, d));
        assert!(a.state().is_err(), "before reset");
        a.reset(Some(&[40, 41, 42]), &mut ba.obs).unwrap();
        let mut waiting = false;
        let mut k = 0;
        // Past an episode's end, stopped where a sub-environment waits for its next-step reset
        // (next step) or anywhere after the first restart (same step).
        loop {
            let acts: Vec<f64> = (0..n).map(|i| action(i, k)).collect();
            a.step(&acts, ba.out()).unwrap();
            k += 1;
            waiting |= ba.terminated.iter().any(|&x| x);
            if waiting && (mode == Autoreset::SameStep || ba.terminated.iter().any(|&x| x)) {
                break;
            }
        }
        let state = a.state().unwrap();
        if mode == Autoreset::SameStep {
            assert!(
                state.iter().any(|s| s.seeds.drawn == 2),
                "an episode restarted"
            );
        }
        b.restore(&state, &mut bb.obs).unwrap();
        assert_eq!(bits(&[ba.obs.clone()]), bits(&[bb.obs.clone()]));
        assert_eq!(b.state().unwrap(), state);
        for j in 0..60 {
            let acts: Vec<f64> = (0..n).map(|i| action(i, k + j)).collect();
            a.step(&acts, ba.out()).unwrap();
            b.step(&acts, bb.out()).unwrap();
            assert_eq!(
                bits(&[ba.obs.clone()]),
                bits(&[bb.obs.clone()]),
                "{mode:?} {j}"
            );
            assert_eq!(ba.reward, bb.reward);
            assert_eq!(ba.terminated, bb.terminated);
            assert_eq!(ba.reset, bb.reset);
            for i in (0..n).filter(|&i| ba.terminated[i]) {
                // The ended episode's figures (the buffers hold them only there).
                assert_eq!(
                    ba.peak_tau[i * DOF..(i + 1) * DOF],
                    bb.peak_tau[i * DOF..(i + 1) * DOF]
                );
                assert_eq!(ba.peak_force[i], bb.peak_force[i]);
                assert_eq!(ba.steps[i], bb.steps[i]);
            }
        }
        // Not this batch's state: refused, naming the entry, the batch unchanged.
        let before = b.state().unwrap();
        let mut bad = before.clone();
        bad[1].episode_seed ^= 1;
        let e = b.restore(&bad, &mut bb.obs).unwrap_err().to_string();
        assert!(e.contains("state[1]") && e.contains("drawn last"), "{e}");
        let mut long = before.clone();
        long[2]
            .actions
            .extend(std::iter::repeat_n(0.0, t.max_steps() + 1));
        let e = b.restore(&long, &mut bb.obs).unwrap_err().to_string();
        assert!(e.contains("state[2]") && e.contains("one episode"), "{e}");
        assert!(b.restore(&before[..2], &mut bb.obs).is_err(), "short");
        assert_eq!(b.state().unwrap(), before);
    }
}

/// A reset from the cached window start is the simulated approach, bit for bit, through the
/// whole episode; the cache is used only when every episode starts alike.
#[test]
fn cached_start_equals_the_simulated_approach() {
    let t = task(TickOptions::default());
    assert!(t.caches_approach());
    for seed in [0, 17] {
        let (mut a, mut b) = (t.reset(seed).unwrap(), t.simulate_approach(seed).unwrap());
        let (mut oa, mut ob) = (vec![0.0f32; t.obs_dim()], vec![0.0f32; t.obs_dim()]);
        t.observe(&a, &mut oa).unwrap();
        t.observe(&b, &mut ob).unwrap();
        assert_eq!(bits(&[oa.clone()]), bits(&[ob.clone()]));
        assert_eq!(a.episode(), b.episode());
        loop {
            let act = (a.steps() as f64 * 0.4).cos();
            let sa = t.step(&mut a, act, &mut oa).unwrap();
            let sb = t.step(&mut b, act, &mut ob).unwrap();
            assert_eq!(bits(&[oa.clone()]), bits(&[ob.clone()]));
            assert_eq!(sa, sb);
            if sa.terminated {
                break;
            }
        }
        assert_eq!(a.trial().sim().counts(), b.trial().sim().counts());
    }
    for o in [
        TaskOptions {
            randomize: true,
            preset: "B".into(),
            ..Default::default()
        },
        TaskOptions {
            sensor_noise: true,
            preset: "B".into(),
            ..Default::default()
        },
        TaskOptions {
            target_range: Some([1000.0, 1400.0]),
            preset: "B".into(),
            ..Default::default()
        },
    ] {
        let t = task(TickOptions {
            task: o,
            ..Default::default()
        });
        assert!(!t.caches_approach());
    }
}

/// The exported preset replays the episode bit for bit: the same rows on the episode's
/// experiment and seed, with the learned torques as a table pulse on top of the base preset
/// (here P1, whose Eq. 14 pulse stays), also with a strike speed and randomization.
#[test]
fn the_pulse_preset_replays_the_episode() {
    let policy = |k: usize| 0.6 * ((k as f64) * 0.37).sin() - 0.2;
    for options in [
        TickOptions::default(),
        TickOptions {
            task: TaskOptions {
                strike_speed_m_s: Some(0.6),
                randomize: true,
                sensor_noise: true,
                ..TaskOptions::default()
            },
            ..TickOptions::default()
        },
    ] {
        let t = task(options);
        let seed = 9;
        let mut e = t.reset(seed).unwrap();
        let mut obs = vec![0.0f32; t.obs_dim()];
        let mut rows = Vec::new();
        while !e.is_done() {
            let a = policy(e.steps());
            t.step(&mut e, a, &mut obs).unwrap();
            rows.push(*e.last_row());
        }
        let p = t.pulse_preset(&e, "learned").unwrap();
        assert_eq!(p.alpha, t.setup().base().alpha);
        assert_eq!(p.pulse_table.as_ref().unwrap().values.len(), e.steps());
        // Through the preset file and back, as `hammer compare` reads it.
        let text = p.preset_file("learned", "exported");
        let p = crate::controller::parse_presets(std::path::Path::new("learned.toml"), &text)
            .unwrap()
            .remove("learned")
            .unwrap();
        let exp = t.setup().episode_experiment(&t.setup().new_episode(seed));
        let exp = exp.for_preset(&p).unwrap();
        let replay = exp
            .run_trial(&p, 0, seed, &Variant::nominal(), true)
            .unwrap();
        let k0 = replay
            .rows
            .iter()
            .position(|r| r.t >= rows[0].t - 1e-9)
            .unwrap();
        for (a, b) in rows.iter().zip(&replay.rows[k0..]) {
            assert_eq!(a.t.to_bits(), b.t.to_bits());
            for i in 0..DOF {
                assert_eq!(
                    a.out.tau_cmd[i].to_bits(),
                    b.out.tau_cmd[i].to_bits(),
                    "t {}",
                    a.t
                );
                assert_eq!(
                    a.out.tau_j[i].to_bits(),
                    b.out.tau_j[i].to_bits(),
                    "t {}",
                    a.t
                );
            }
            assert_eq!(a.out.force_peak.to_bits(), b.out.force_peak.to_bits());
        }
    }
    let t = task(TickOptions::default());
    let e = t.reset(0).unwrap();
    assert!(t.pulse_preset(&e, "x").is_err());

    // A base preset with a table of its own is refused (the export would drop it).
    let dir = std::env::temp_dir().join(format!("hammer_pulse_preset_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (_, text) = crate::config::ConfigSource::embedded()
        .read("controllers.toml")
        .unwrap();
    let table = "\n[T]\nalpha = 0.0\nbeta = 60.0\ngamma = 0.0\nzeta = 100.0\n\
                 pulse = { kind = \"table\", t0 = 0.82, values = [1.0] }\n";
    std::fs::write(dir.join("controllers.toml"), text + table).unwrap();
    let options = TickOptions {
        task: TaskOptions {
            preset: "T".into(),
            ..TaskOptions::default()
        },
        ..TickOptions::default()
    };
    let t = TickTask::with_source(&crate::config::ConfigSource::dir(&dir), options).unwrap();
    let mut e = t.reset(0).unwrap();
    let mut obs = vec![0.0f32; t.obs_dim()];
    t.step(&mut e, 0.5, &mut obs).unwrap();
    let err = t.pulse_preset(&e, "x").unwrap_err().to_string();
    assert!(err.contains("without a table pulse"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
