//! The closed loop after contact: the tick task acting on joints 2, 4 and 7
//! ([`TickOptions::action_joints`]), its reaction-window reward and its batch.

use super::*;
use crate::Error;
use crate::controller::Mode;
use crate::experiment::Variant;
use crate::model::DOF;
use crate::trial::ExpRow;

fn closed_loop() -> TickOptions {
    TickOptions {
        action_joints: ActionJoints::new(vec![2, 4, 7]).unwrap(),
        ..Default::default()
    }
}

/// Runs episode `seed` with `policy(step) -> actions`; returns the observations, the rows of
/// the ticks, the reward terms and the final metrics.
fn run(
    t: &TickTask,
    seed: u64,
    policy: impl Fn(usize) -> Vec<f64>,
) -> (Vec<Vec<f32>>, Vec<ExpRow>, Vec<RewardTerms>, TickMetrics) {
    let mut e = t.reset(seed).unwrap();
    let mut obs = vec![0.0f32; t.obs_dim()];
    t.observe(&e, &mut obs).unwrap();
    let (mut all, mut rows, mut rewards) = (vec![obs.clone()], Vec::new(), Vec::new());
    loop {
        let a = policy(e.steps());
        let s = t.step_actions(&mut e, &a, &mut obs).unwrap();
        all.push(obs.clone());
        rows.push(*e.last_row());
        rewards.push(s.reward);
        if s.terminated {
            return (all, rows, rewards, s.metrics.unwrap());
        }
    }
}

fn row_bits(r: &ExpRow) -> Vec<u64> {
    let o = &r.out;
    let mut v = vec![r.t.to_bits(), o.force_peak.to_bits(), o.impulse.to_bits()];
    for i in 0..DOF {
        v.extend([
            r.tau_d[i].to_bits(),
            o.tau_cmd[i].to_bits(),
            o.tau_j[i].to_bits(),
            r.q[i].to_bits(),
        ]);
    }
    v
}

/// Acting on joints 2, 4 and 7 with zero actions is preset B's trial bit for bit (the same rows
/// as the experiment's trial, the same observation entries as `FR3Hammer-v0`'s, the same
/// figures); the observation appends joints 2 and 4's commands and extra torques.
#[test]
fn zero_actions_on_2_4_7_are_the_b_trial() {
    let (t, base) = (
        TickTask::new(closed_loop()).unwrap(),
        TickTask::new(TickOptions::default()).unwrap(),
    );
    assert_eq!((t.action_dim(), t.obs_dim()), (3, TICK_OBS_DIM + 4));
    let names = t.obs_names();
    assert_eq!(names.len(), t.obs_dim());
    assert_eq!(
        &names[TICK_OBS_DIM..],
        ["tau_cmd2", "extra_tau2", "tau_cmd4", "extra_tau4"]
    );
    let (obs, rows, rewards, m) = run(&t, 5, |_| vec![0.0; 3]);
    let (obs_b, rows_b, rewards_b, m_b) = run(&base, 5, |_| vec![0.0]);
    assert_eq!(rows.len(), rows_b.len());
    for (a, b) in rows.iter().zip(&rows_b) {
        assert_eq!(row_bits(a), row_bits(b));
    }
    for (a, b) in obs.iter().zip(&obs_b) {
        let bits = |o: &[f32]| o.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a[..TICK_OBS_DIM]), bits(b));
        assert_eq!(a[TICK_OBS_DIM + 1], 0.0);
        assert_eq!(a[TICK_OBS_DIM + 3], 0.0);
    }
    for (r, row) in obs[1..].iter().zip(&rows) {
        assert_eq!(r[TICK_OBS_DIM], row.out.tau_cmd[1] as f32);
        assert_eq!(r[TICK_OBS_DIM + 2], row.out.tau_cmd[3] as f32);
    }
    assert_eq!(rewards, rewards_b);
    assert_eq!(m, m_b);
    // The experiment's own trial of preset B, tick for tick.
    let ep = t.setup().new_episode(5);
    let exp = t.setup().episode_experiment(&ep);
    let trial = exp
        .run_trial(t.setup().base(), 0, 5, &Variant::nominal(), true)
        .unwrap();
    let k0 = trial
        .rows
        .iter()
        .position(|r| r.t.to_bits() == rows[0].t.to_bits())
        .unwrap();
    for (s, r) in rows.iter().enumerate() {
        assert_eq!(row_bits(r), row_bits(&trial.rows[k0 + s]));
    }
    assert_eq!(m.peak_tau_reaction_nm, trial.peak_tau_reaction_nm);
}

/// A joint-4 action changes nothing before the M2 -> M3 switch and joint 4's command from the
/// switch on, through the rate limiter (at most 1 N m per tick, though the extra is 8.7 N m);
/// the observation and `last_extra` show the extra only from the switch on.
#[test]
fn a_joint_4_action_acts_from_the_switch_through_the_rate_limiter() {
    let t = TickTask::new(closed_loop()).unwrap();
    let (_, rows0, _, _) = run(&t, 1, |_| vec![0.0; 3]);
    let (obs1, rows1, _, m1) = run(&t, 1, |_| vec![0.0, 1.0, 0.0]);
    let k_switch = rows1
        .iter()
        .position(|r| r.mode >= Mode::M3)
        .expect("the switch fired");
    assert!(
        k_switch > 5,
        "the switch at step {k_switch}: after the window's start"
    );
    assert!(m1.t_switch_s.is_some());
    for k in 0..k_switch {
        assert_eq!(
            row_bits(&rows0[k]),
            row_bits(&rows1[k]),
            "tick {k} before the switch"
        );
        assert_eq!(obs1[k + 1][TICK_OBS_DIM + 3], 0.0);
    }
    let post = t.options().post_tau_max_nm;
    assert_eq!(obs1[k_switch + 1][TICK_OBS_DIM + 3], post as f32);
    // The command before the interface has the whole extra at once ...
    let jump = rows1[k_switch].tau_d[3] - rows0[k_switch].tau_d[3];
    assert!((jump - post).abs() < 1e-9, "{jump}");
    // ... the command after it moves at most 1 N m per tick, and so ramps the extra in.
    for w in rows1.windows(2) {
        let step = (w[1].out.tau_cmd[3] - w[0].out.tau_cmd[3]).abs();
        assert!(
            step <= 1.0 + 1e-9,
            "joint 4's command moved {step} N m in a tick"
        );
    }
    let first = (rows1[k_switch].out.tau_cmd[3] - rows0[k_switch].out.tau_cmd[3]).abs();
    assert!(first < 2.0 + 1e-9, "{first}");
    let most = rows1[k_switch..]
        .iter()
        .zip(&rows0[k_switch..])
        .map(|(a, b)| (a.out.tau_cmd[3] - b.out.tau_cmd[3]).abs())
        .fold(0.0, f64::max);
    assert!(most > 3.0, "the extra ramps in: {most} N m");
    let limit = t.experiment().sim.robot.tau_max()[3];
    assert!(rows1.iter().all(|r| r.out.tau_cmd[3].abs() <= limit));
    // A joint-7 action acts before the switch (the window's whole length).
    let (_, rows7, _, _) = run(&t, 1, |_| vec![0.0, 0.0, 0.5]);
    assert_ne!(row_bits(&rows7[0]), row_bits(&rows0[0]));
}

/// The reaction-window reward telescopes to the weighted reaction peaks.
#[test]
fn reaction_window_reward_telescopes_to_the_reaction_peaks() {
    let mut o = closed_loop();
    o.peak_window = PeakWindow::Reaction;
    o.task.reward.joints = vec![4, 7];
    o.joint_weights[3] = 87.0 / 12.0;
    let t = TickTask::new(o).unwrap();
    let (_, _, rewards, m) = run(&t, 2, |k| vec![0.3, -0.4, if k < 30 { 0.5 } else { 0.0 }]);
    let tau: f64 = rewards.iter().map(|r| r.tau).sum();
    let p = m.peak_tau_reaction_nm;
    let expect = -((87.0 / 12.0) * p[3] / 87.0 + p[6] / 12.0);
    assert!(p[6] > 1.0 && p[3] > 0.1, "{p:?}");
    assert!((tau - expect).abs() < 1e-12, "{tau} vs {expect}");
}

/// With a target band the target term is free within it and exact outside it.
#[test]
fn the_target_band_is_free_within_and_exact_outside() {
    for band in [0.0, 0.001, 0.5] {
        let mut o = closed_loop();
        o.target_band = band;
        o.task.target = 1250.0;
        o.task.reward.w_target = 10.0;
        let t = TickTask::new(o).unwrap();
        let (_, _, rewards, m) = run(&t, 0, |_| vec![0.0; 3]);
        let error = (m.peak_force_n - 1250.0).abs() / 1250.0;
        let want = if band == 0.0 {
            -10.0 * (m.peak_force_n - 1250.0).abs() / 1250.0
        } else {
            -10.0 * (error - band).max(0.0)
        };
        assert!(error > 0.001 && error < 0.5, "{error}");
        assert_eq!(rewards.last().unwrap().target, want, "band {band}");
    }
    let mut o = closed_loop();
    o.target_band = 0.6;
    let e = TickTask::new(o).unwrap_err();
    assert!(matches!(&e, Error::InvalidArgument { what, .. } if what == "target_band"));
}

/// Bad options and actions are errors naming what is wrong.
#[test]
fn bad_closed_loop_options_and_actions_are_errors() {
    for joints in [vec![], vec![7, 4], vec![4, 4], vec![0], vec![8]] {
        let e = ActionJoints::new(joints.clone()).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidArgument { what, .. } if what == "action_joints"),
            "{joints:?}: {e}"
        );
        assert!(e.to_string().contains(&format!("{joints:?}")), "{e}");
    }
    let mut o = closed_loop();
    o.post_tau_max_nm = 90.0;
    let e = TickTask::new(o).unwrap_err();
    assert!(matches!(&e, Error::InvalidArgument { what, .. } if what == "post_tau_max_nm"));
    let mut o = closed_loop();
    o.joint_weights[3] = f64::NAN;
    let e = TickTask::new(o).unwrap_err();
    assert!(matches!(&e, Error::InvalidArgument { what, .. } if what == "joint_weights"));
    assert!(PeakWindow::from_name("reactions").is_err());
    let t = TickTask::new(closed_loop()).unwrap();
    let mut e = t.reset(0).unwrap();
    let mut obs = vec![0.0; t.obs_dim()];
    let err = t.step(&mut e, 0.0, &mut obs).unwrap_err();
    assert!(
        matches!(&err, Error::Shape { expected, found, .. } if expected == "(3,)" && found == "(1,)")
    );
    let err = t
        .step_actions(&mut e, &[0.0, f64::NAN, 0.0], &mut obs)
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { index: 1, .. }));
    // No open-loop export of a closed loop.
    t.step_actions(&mut e, &[0.0; 3], &mut obs).unwrap();
    assert!(t.pulse_preset(&e, "learned").is_err());
    // Replayed actions come in whole steps.
    assert!(t.replay("state", 0, &[0.0; 4], &mut obs).is_err());
}

/// The batch acting on 2, 4, 7 equals single environments, bit for bit, across episode ends;
/// a restored batch steps on as the original.
#[test]
fn closed_loop_batch_equals_single_environments_and_restores() {
    let mut o = closed_loop();
    o.task.randomize = true;
    o.task.sensor_noise = true;
    o.max_after_s = 0.02;
    let t = TickTask::new(o).unwrap();
    let (n, d, a) = (2, t.obs_dim(), t.action_dim());
    let action = |i: usize, k: usize, j: usize| ((i * 7 + k * 3 + j) as f64 * 0.37).sin();
    let mut v = VecTickTask::new(t.clone(), n, Autoreset::SameStep).unwrap();
    let mut w = VecTickTask::new(t.clone(), n, Autoreset::SameStep).unwrap();
    let mut bufs = super::tick_tests::Bufs::new(n, d);
    let mut bufs_w = super::tick_tests::Bufs::new(n, d);
    v.reset(Some(&[7, 8]), &mut bufs.obs).unwrap();
    let mut seeds: Vec<EpisodeSeeds> = (7..9).map(EpisodeSeeds::new).collect();
    let mut eps: Vec<TickEpisode> = seeds
        .iter_mut()
        .map(|s| t.reset(s.next_seed()).unwrap())
        .collect();
    let mut single = vec![0.0f32; d];
    let mut ended = 0;
    assert!(
        v.step(&vec![0.0; n], bufs.out()).is_err(),
        "N entries for N x 3 actions"
    );
    for k in 0..90 {
        let acts: Vec<f64> = (0..n * a).map(|x| action(x / a, k, x % a)).collect();
        if k == 40 {
            let obs_w = &mut bufs_w.obs;
            w.restore(&v.state().unwrap(), obs_w).unwrap();
            assert_eq!(bufs_w.obs, bufs.obs);
        }
        v.step(&acts, bufs.out()).unwrap();
        if k >= 40 {
            w.step(&acts, bufs_w.out()).unwrap();
            assert_eq!(bufs_w.obs, bufs.obs, "restored batch, step {k}");
            assert_eq!(bufs_w.reward, bufs.reward);
        }
        for i in 0..n {
            let s = t
                .step_actions(&mut eps[i], &acts[i * a..(i + 1) * a], &mut single)
                .unwrap();
            assert_eq!(bufs.reward[i].to_bits(), s.reward.total().to_bits());
            if s.terminated {
                ended += 1;
                assert_eq!(bufs.final_obs[i * d..(i + 1) * d], single[..]);
                eps[i] = t.reset(seeds[i].next_seed()).unwrap();
                t.observe(&eps[i], &mut single).unwrap();
            }
            assert_eq!(
                bufs.obs[i * d..(i + 1) * d],
                single[..],
                "env {i}, step {k}"
            );
        }
    }
    assert!(ended >= 2, "{ended} episodes ended");
}
