//! Every protocol rule as a scripted exchange: events in, replies and states out, no sockets.

use std::time::Duration;

use hammer_env::config::ConfigSource;
use hammer_env::model::{self, JointVec, Kinematics};

use super::*;
use crate::codec::service::{id, move_status};
use crate::plant::READY;

const A: ClientId = 1;
const B: ClientId = 2;

fn robot(pacing: Pacing) -> Connection {
    let plant = Plant::new(&ConfigSource::embedded(), &READY).unwrap();
    Connection::new(plant, pacing)
}

fn frame(command: u32, command_id: u32, payload: &[u8]) -> Vec<u8> {
    let mut b = Vec::new();
    Header {
        command,
        command_id,
        size: (HEADER_SIZE + payload.len()) as u32,
    }
    .encode(&mut b);
    b.extend_from_slice(payload);
    b
}

fn connect_frame(version: u16) -> Vec<u8> {
    let mut p = version.to_le_bytes().to_vec();
    p.extend_from_slice(&4242u16.to_le_bytes());
    frame(id::CONNECT, 0, &p)
}

fn move_frame(command_id: u32, controller: u32, generator: u32) -> Vec<u8> {
    let mut p = Vec::new();
    p.extend_from_slice(&controller.to_le_bytes());
    p.extend_from_slice(&generator.to_le_bytes());
    let tau = std::f64::consts::TAU;
    for d in [10.0, 3.12, tau, 10.0, 3.12, tau] {
        p.extend_from_slice(&d.to_le_bytes());
    }
    p.push(0);
    p.extend_from_slice(&[0u8; 56]);
    frame(id::MOVE, command_id, &p)
}

/// The TCP replies so far as (command, command_id, status, payload length).
fn replies(c: &mut Connection) -> Vec<(ClientId, u32, u32, u8, usize)> {
    let mut out = Vec::new();
    while let Some(t) = c.poll_transmit() {
        match t {
            Transmit::Tcp { client, bytes } => {
                let h = Header::decode(&bytes).unwrap();
                assert_eq!(h.size as usize, bytes.len());
                out.push((client, h.command, h.command_id, bytes[12], bytes.len() - 13));
            }
            Transmit::Close(client) => out.push((client, u32::MAX, 0, 0, 0)),
        }
    }
    out
}

fn connected() -> Connection {
    let mut c = robot(Pacing::RealTime);
    c.handle_open(A);
    c.handle_tcp(A, &connect_frame(10));
    replies(&mut c);
    c
}

/// Ticks once, answering the published state with `tau` (None: no answer).
fn tick(c: &mut Connection, tau: Option<[f64; 7]>, finished: bool) {
    if let Some(t) = tau {
        let id = c.state().message_id;
        c.handle_datagram(&RobotCommand::torque(id, t, finished).encode());
    }
    c.handle_tick().unwrap();
}

fn start_torque(c: &mut Connection, command_id: u32) {
    c.handle_tcp(A, &move_frame(command_id, 2, 4));
    assert_eq!(
        replies(c),
        [(A, id::MOVE, command_id, move_status::MOTION_STARTED, 0)]
    );
    tick(c, None, false);
    assert_eq!(
        (
            c.state().robot_mode,
            c.state().controller_mode,
            c.state().motion_generator_mode
        ),
        (2, 2, 5)
    );
}

#[test]
fn connect_streams_states_and_serves_the_model() {
    let mut c = robot(Pacing::RealTime);
    c.handle_open(A);
    // A client may open and close TCP before Connect (the realtime check): nothing breaks.
    c.handle_open(9);
    c.handle_closed(9);
    assert!(c.poll_datagram().is_none());
    c.handle_tcp(A, &connect_frame(10));
    assert_eq!(replies(&mut c), [(A, id::CONNECT, 0, 0, 2)]);
    let (client, port, bytes) = c.poll_datagram().expect("a first state at once");
    assert_eq!((client, port), (A, 4242));
    assert_eq!(u64::from_le_bytes(bytes[..8].try_into().unwrap()), 1);
    // The header split across two reads is reassembled.
    let f = frame(id::GET_ROBOT_MODEL, 1, &[]);
    c.handle_tcp(A, &f[..5]);
    assert!(replies(&mut c).is_empty());
    c.handle_tcp(A, &f[5..]);
    let r = replies(&mut c);
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].1, id::GET_ROBOT_MODEL);
    assert_eq!(r[0].4, c.plant().urdf().len());
    for k in 0..3 {
        c.handle_tick().unwrap();
        let (_, _, b) = c.poll_datagram().unwrap();
        assert_eq!(u64::from_le_bytes(b[..8].try_into().unwrap()), 2 + k);
    }
}

#[test]
fn a_wrong_version_is_refused_with_ours() {
    let mut c = robot(Pacing::RealTime);
    c.handle_open(A);
    c.handle_tcp(A, &connect_frame(9));
    let mut t = c.poll_transmit().unwrap();
    let Transmit::Tcp { bytes, .. } = &mut t else {
        panic!("a reply")
    };
    assert_eq!(
        bytes.as_slice(),
        [0, 0, 0, 0, 0, 0, 0, 0, 15, 0, 0, 0, 1, 10, 0]
    );
    assert!(c.poll_datagram().is_none());
}

#[test]
fn a_second_client_is_closed_and_the_first_keeps_the_robot() {
    let mut c = connected();
    c.handle_open(B);
    c.handle_tcp(B, &connect_frame(10));
    assert_eq!(replies(&mut c), [(B, u32::MAX, 0, 0, 0)]);
    c.handle_tcp(A, &frame(id::STOP_MOVE, 1, &[]));
    assert_eq!(replies(&mut c), [(A, id::STOP_MOVE, 1, 0, 0)]);
    // After the first leaves, the next client is served.
    c.handle_closed(A);
    c.handle_open(B + 1);
    c.handle_tcp(B + 1, &connect_frame(10));
    assert_eq!(replies(&mut c), [(B + 1, id::CONNECT, 0, 0, 2)]);
}

#[test]
fn every_service_command_is_answered() {
    let mut c = connected();
    let sizes = [
        (id::STOP_MOVE, 0),
        (id::SET_COLLISION_BEHAVIOR, 416),
        (id::SET_JOINT_IMPEDANCE, 56),
        (id::SET_CARTESIAN_IMPEDANCE, 48),
        (id::SET_GUIDING_MODE, 7),
        (id::SET_EE_TO_K, 128),
        (id::SET_NE_TO_EE, 128),
        (id::SET_LOAD, 104),
        (id::AUTOMATIC_ERROR_RECOVERY, 0),
    ];
    for (k, (cmd, n)) in sizes.iter().enumerate() {
        let mut p = vec![0u8; *n];
        if *cmd == id::SET_NE_TO_EE || *cmd == id::SET_EE_TO_K {
            for (i, v) in crate::codec::RobotState::default()
                .F_T_EE
                .iter()
                .enumerate()
            {
                p[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
            }
        }
        c.handle_tcp(A, &frame(*cmd, k as u32 + 1, &p));
        assert_eq!(
            replies(&mut c),
            [(A, *cmd, k as u32 + 1, 0, 0)],
            "command {cmd}"
        );
    }
    // Cartesian motions are refused with "command not possible".
    c.handle_tcp(A, &move_frame(20, 1, 2));
    assert_eq!(
        replies(&mut c),
        [(A, id::MOVE, 20, move_status::COMMAND_NOT_POSSIBLE, 0)]
    );
    // Garbage on TCP closes the connection.
    c.handle_tcp(A, &frame(77, 21, &[]));
    assert_eq!(replies(&mut c), [(A, u32::MAX, 0, 0, 0)]);
}

#[test]
fn a_torque_motion_runs_echoes_and_finishes() {
    let mut c = connected();
    start_torque(&mut c, 1);
    let mut t = [0.0; 7];
    for k in 1..=5 {
        t[0] = 0.5 * f64::from(k);
        tick(&mut c, Some(t), false);
        assert_eq!(c.state().tau_J_d[0], t[0]);
    }
    assert_eq!(c.state().control_command_success_rate, 5.0 / 6.0);
    // A missing packet reuses the last command.
    tick(&mut c, None, false);
    assert_eq!(c.state().tau_J_d[0], 2.5);
    // A late packet (for an older state) does not count.
    let old = c.state().message_id - 1;
    c.handle_datagram(&RobotCommand::torque(old, [0.0; 7], false).encode());
    tick(&mut c, None, false);
    assert_eq!(c.state().tau_J_d[0], 2.5);
    assert_eq!(c.counters().dropped, 1);
    // Finish: the Move reply is success and the robot is idle.
    tick(&mut c, Some(t), true);
    assert_eq!(replies(&mut c), [(A, id::MOVE, 1, move_status::SUCCESS, 0)]);
    assert_eq!((c.state().robot_mode, c.state().controller_mode), (1, 0));
    assert_eq!(c.state().control_command_success_rate, 0.0);
    assert!(c.state().errors.iter().all(|e| !e));
}

#[test]
fn twenty_missed_end_the_motion_and_recovery_clears_it() {
    let mut c = connected();
    start_torque(&mut c, 1);
    tick(&mut c, Some([0.0; 7]), false);
    for _ in 0..19 {
        tick(&mut c, None, false);
    }
    assert_eq!(c.state().robot_mode, 2, "19 missed is still a motion");
    tick(&mut c, Some([0.0; 7]), false);
    for _ in 0..20 {
        tick(&mut c, None, false);
    }
    assert_eq!(
        replies(&mut c),
        [(A, id::MOVE, 1, move_status::REFLEX_ABORTED, 0)]
    );
    let s = c.state();
    assert_eq!(s.robot_mode, 4);
    assert!(
        s.errors[bit::COMMUNICATION_CONSTRAINTS] && s.reflex_reason[bit::COMMUNICATION_CONSTRAINTS]
    );
    assert_eq!(s.errors.iter().filter(|e| **e).count(), 1);
    // In Reflex a Move is refused; StopMove is answered.
    c.handle_tcp(A, &move_frame(2, 2, 4));
    c.handle_tcp(A, &frame(id::STOP_MOVE, 3, &[]));
    assert_eq!(
        replies(&mut c),
        [
            (A, id::MOVE, 2, move_status::COMMAND_NOT_POSSIBLE, 0),
            (A, id::STOP_MOVE, 3, 0, 0)
        ]
    );
    c.handle_tcp(A, &frame(id::AUTOMATIC_ERROR_RECOVERY, 4, &[]));
    assert_eq!(
        replies(&mut c),
        [(A, id::AUTOMATIC_ERROR_RECOVERY, 4, 0, 0)]
    );
    tick(&mut c, None, false);
    assert_eq!(c.state().robot_mode, 1);
    assert!(c.state().errors.iter().all(|e| !e));
    assert!(
        c.state().reflex_reason[bit::COMMUNICATION_CONSTRAINTS],
        "last motion's errors stay"
    );
    // A second motion runs.
    start_torque(&mut c, 5);
    tick(&mut c, Some([0.0; 7]), true);
    assert_eq!(replies(&mut c), [(A, id::MOVE, 5, move_status::SUCCESS, 0)]);
}

#[test]
fn a_torque_step_or_nan_is_a_discontinuity_reflex() {
    for bad in [2.0, f64::NAN, f64::INFINITY] {
        let mut c = connected();
        start_torque(&mut c, 1);
        let mut t = [0.0; 7];
        t[3] = 0.9;
        tick(&mut c, Some(t), false);
        t[3] = 0.9 + bad;
        tick(&mut c, Some(t), false);
        assert_eq!(
            replies(&mut c),
            [(A, id::MOVE, 1, move_status::REFLEX_ABORTED, 0)]
        );
        assert!(c.state().errors[bit::TORQUE_DISCONTINUITY]);
        assert!(c.state().tau_J_d.iter().all(|x| x.is_finite()));
        assert!(c.plant().q().iter().all(|x| x.is_finite()));
    }
}

#[test]
fn a_collision_beyond_the_threshold_is_a_joint_reflex() {
    let mut c = connected();
    // Thresholds of 0.01 N m; a torque ramp on joint 1 drives the arm through its gears, whose
    // motor inertia the estimator's model lacks: the estimate rises above the threshold.
    let mut p = Vec::new();
    for _ in 0..4 {
        for _ in 0..7 {
            p.extend_from_slice(&0.01f64.to_le_bytes());
        }
    }
    p.extend_from_slice(&[0u8; 4 * 48]);
    c.handle_tcp(A, &frame(id::SET_COLLISION_BEHAVIOR, 1, &p));
    assert_eq!(replies(&mut c), [(A, id::SET_COLLISION_BEHAVIOR, 1, 0, 0)]);
    start_torque(&mut c, 2);
    let mut t = [0.0; 7];
    for _ in 0..50 {
        t[0] += 0.9;
        tick(&mut c, Some(t), false);
        if c.state().robot_mode != 2 {
            break;
        }
    }
    assert_eq!(
        replies(&mut c),
        [(A, id::MOVE, 2, move_status::REFLEX_ABORTED, 0)]
    );
    assert!(c.state().errors[bit::JOINT_REFLEX]);
}

#[test]
fn bad_datagrams_are_dropped() {
    let mut c = connected();
    start_torque(&mut c, 1);
    tick(&mut c, Some([0.0; 7]), false);
    let id = c.state().message_id;
    let good = RobotCommand::torque(id, [0.3; 7], false).encode();
    c.handle_datagram(&good[..100]);
    let mut long = good.to_vec();
    long.push(0);
    c.handle_datagram(&long);
    c.handle_datagram(&[0xFF; 2000]);
    c.handle_datagram(&[]);
    assert_eq!(c.counters().dropped, 4);
    tick(&mut c, None, false);
    assert_eq!(c.state().tau_J_d, [0.0; 7]);
    // A flood of good commands: the newest for the state counts.
    let id = c.state().message_id;
    for k in 0..1000 {
        let t = [f64::from(k % 2) * 0.5; 7];
        c.handle_datagram(&RobotCommand::torque(id, t, false).encode());
    }
    tick(&mut c, None, false);
    assert_eq!(c.state().tau_J_d, [0.5; 7]);
}

#[test]
fn stop_move_preempts_a_motion() {
    let mut c = connected();
    start_torque(&mut c, 1);
    c.handle_tcp(A, &frame(id::STOP_MOVE, 2, &[]));
    assert_eq!(
        replies(&mut c),
        [
            (A, id::STOP_MOVE, 2, 0, 0),
            (A, id::MOVE, 1, move_status::PREEMPTED, 0)
        ]
    );
    tick(&mut c, None, false);
    assert_eq!(c.state().robot_mode, 1);
}

#[test]
fn a_client_gone_mid_motion_ends_it_by_the_missed_rule() {
    let mut c = connected();
    start_torque(&mut c, 1);
    c.handle_closed(A);
    for _ in 0..25 {
        c.handle_tick().unwrap();
    }
    assert_eq!(c.state().robot_mode, 4);
    assert!(c.poll_datagram().is_none(), "no one to send to");
    c.handle_open(B);
    c.handle_tcp(B, &connect_frame(10));
    c.handle_tcp(B, &frame(id::AUTOMATIC_ERROR_RECOVERY, 1, &[]));
    assert_eq!(
        replies(&mut c)
            .iter()
            .map(|r| (r.1, r.3))
            .collect::<Vec<_>>(),
        [
            (id::MOVE, move_status::REFLEX_ABORTED),
            (id::CONNECT, 0),
            (id::AUTOMATIC_ERROR_RECOVERY, 0)
        ]
    );
}

#[test]
fn lockstep_ticks_when_the_command_comes_and_waits_otherwise() {
    let timeout = Duration::from_micros(1500);
    let mut c = robot(Pacing::Lockstep { timeout });
    c.handle_open(A);
    c.handle_tcp(A, &connect_frame(10));
    let t0 = Duration::from_millis(7);
    assert_eq!(
        c.next_tick(t0),
        t0 + Duration::from_millis(1),
        "idle: real time"
    );
    c.handle_tcp(A, &move_frame(1, 2, 4));
    c.handle_tick().unwrap();
    assert_eq!(c.next_tick(t0), t0 + timeout, "waits for the command");
    let id = c.state().message_id;
    c.handle_datagram(&RobotCommand::torque(id, [0.0; 7], false).encode());
    assert_eq!(c.next_tick(t0), t0, "ticks at once");
}

/// Held by the robot's impedance between motions, and by gravity compensation under zero
/// torque in a motion: the arm stays put, and the state reads as the robot's would at rest.
#[test]
fn the_arm_holds_still_and_the_state_is_the_model_at_rest() {
    let mut c = connected();
    for _ in 0..500 {
        c.handle_tick().unwrap();
    }
    let q0 = JointVec::from(READY);
    let drift = (c.plant().q() - q0).abs().max();
    assert!(drift < 1e-3, "idle drift {drift} rad");
    start_torque(&mut c, 1);
    for _ in 0..500 {
        tick(&mut c, Some([0.0; 7]), false);
    }
    let q = c.plant().q();
    let drift = (q - q0).abs().max();
    assert!(drift < 2e-3, "torque-mode drift {drift} rad");
    let s = c.state();
    let g = model::gravity(c.plant().loaded(), &q);
    for i in 0..7 {
        assert!(
            (s.tau_J[i] - g[i]).abs() < 0.05,
            "tau_J {i}: {} vs g {}",
            s.tau_J[i],
            g[i]
        );
        assert!(s.tau_ext_hat_filtered[i].abs() < 0.05, "tau_ext {i}");
        assert!((s.theta[i] - q[i]).abs() < 1e-2, "theta {i}");
    }
    let k = Kinematics::new(c.plant().robot(), &JointVec::from(s.q));
    let p = k.flange.translation.vector;
    assert!((s.O_T_EE[12] - p.x).abs() < 1e-12 && (s.O_T_EE[14] - p.z).abs() < 1e-12);
    assert_eq!(s.O_ddP_O, [0.0, 0.0, -9.81]);
    assert!(s.m_ee > 0.0);
}

/// The joint position generator on the joint impedance: a cosine ramp of 0.3 rad on every joint
/// in 1 s is tracked, ends at its target, and raises no error.
#[test]
fn a_joint_position_ramp_is_tracked() {
    let mut c = connected();
    c.handle_tcp(A, &move_frame(1, 0, 0));
    assert_eq!(
        replies(&mut c),
        [(A, id::MOVE, 1, move_status::MOTION_STARTED, 0)]
    );
    c.handle_tick().unwrap();
    assert_eq!(
        (c.state().controller_mode, c.state().motion_generator_mode),
        (0, 1)
    );
    let start = JointVec::from(c.state().q_d);
    let n = 1000;
    for k in 1..=n + 300 {
        let s = 0.5 - 0.5 * (std::f64::consts::PI * f64::from(k.min(n)) / f64::from(n)).cos();
        let mut cmd = RobotCommand::torque(c.state().message_id, [0.0; 7], false);
        cmd.q_c = (start + JointVec::repeat(0.3 * s)).into();
        cmd.motion_generation_finished = k == n + 300;
        c.handle_datagram(&cmd.encode());
        c.handle_tick().unwrap();
        assert!(
            c.state().errors.iter().all(|e| !e),
            "tick {k}: {:?}",
            c.state().errors
        );
    }
    assert_eq!(replies(&mut c), [(A, id::MOVE, 1, move_status::SUCCESS, 0)]);
    let err = (c.plant().q() - start - JointVec::repeat(0.3)).abs().max();
    assert!(err < 5e-3, "final error {err} rad");
}

/// With recording on, each motion gives a trace row per tick and a summary naming how it ended.
#[test]
fn each_motion_is_recorded_with_its_end() {
    let mut c = connected();
    c.set_recording(true);
    start_torque(&mut c, 1);
    for _ in 0..10 {
        tick(&mut c, Some([0.0; 7]), false);
    }
    tick(&mut c, Some([0.0; 7]), true);
    let r = c
        .poll_record()
        .expect("a record, at the motion's last tick");
    assert_eq!(
        (r.index, r.status, r.rows.len()),
        (0, move_status::SUCCESS, 12)
    );
    assert_eq!((r.fresh, r.missed), (11, 1));
    assert!(r.errors.is_empty());
    let s = r.summary();
    assert_eq!(s["ticks"], 12);
    assert_eq!(s["peak_force_N"], 0.0);
    replies(&mut c);
    start_torque(&mut c, 2);
    for _ in 0..25 {
        tick(&mut c, None, false);
    }
    let r = c.poll_record().expect("the reflex's record");
    assert_eq!((r.index, r.status), (1, move_status::REFLEX_ABORTED));
    assert_eq!(r.errors, ["communication_constraints_violation"]);
    // Written and read back.
    let dir = std::env::temp_dir().join(format!("hammer_franka_record_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    r.write(&dir).unwrap();
    let csv = std::fs::read_to_string(dir.join("motion_0001.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + r.rows.len());
    assert!(csv.lines().next().unwrap().contains("force_N"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("motion_0001.json")).unwrap())
            .unwrap();
    assert_eq!(json["errors"][0], "communication_constraints_violation");
    std::fs::remove_dir_all(&dir).unwrap();
}
