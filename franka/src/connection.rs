//! The robot's protocol state machine, sans-I/O (quinn-proto's shape): events in
//! (`handle_open`, `handle_tcp`, `handle_closed`, `handle_datagram`, `handle_tick`), bytes out
//! (`poll_transmit`, `poll_datagram`), and the next tick's due time (`next_tick`). It opens no
//! socket and reads no clock; the loop in [`crate::server`] only moves bytes and time.
//!
//! Rules (the FCI's, as libfranka 0.21.2 expects them; see `docs/franka.md`):
//! - One controlling client: the first whose Connect (version 10) succeeds. Connect with another
//!   version gets `kIncompatibleLibraryVersion` and our version. A second client's Connect while
//!   one controls is refused by closing its TCP connection (the client reports "TCP connection
//!   got interrupted"); the first keeps the robot.
//! - States stream at every tick to the controller's UDP port, `message_id` +1 per tick.
//! - A command counts for a tick only if it echoes the id of the state last published and
//!   arrives before the tick. A missed tick reuses the last command; 20 missed in a row end the
//!   motion with `communication_constraints_violation`.
//! - A reflex latches the error bits, switches to Reflex (the arm held where it was), and sends
//!   the final Move reply `kReflexAborted`; AutomaticErrorRecovery clears it.

use std::collections::{HashMap, VecDeque};
use std::time::Duration;

use hammer_env::model::{DOF, JointVec};

use crate::codec::service::{
    self, MoveController, MoveGenerator, Request, id, move_status, status,
};
use crate::codec::{
    ERROR_COUNT, HEADER_SIZE, Header, ROBOT_STATE_SIZE, RobotCommand, RobotState, VERSION,
};
use crate::error::Result;
use crate::motion::{
    self, CollisionThresholds, JointImpedance, MAX_LOST_IN_ROW, SuccessWindow, bit,
};
use crate::plant::Plant;
use crate::record::{MotionRecord, Recorder};

/// A TCP client, numbered by the I/O loop.
pub type ClientId = u64;

/// Largest TCP frame accepted (bytes); a bigger `size` is garbage and closes the connection.
pub const MAX_FRAME: usize = 64 * 1024;

/// Something for the I/O loop to do on TCP.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Transmit {
    /// Send these bytes to the client.
    Tcp {
        /// To whom.
        client: ClientId,
        /// One whole reply frame.
        bytes: Vec<u8>,
    },
    /// Close the client's connection.
    Close(ClientId),
}

/// How ticks are paced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pacing {
    /// One tick per period of wall clock, as the robot.
    RealTime,
    /// During a motion each tick waits for its command, up to `timeout`; a command that comes
    /// in time starts the next tick at once. Outside motions, real time.
    Lockstep {
        /// Longest wait for a command before the tick counts it as missed.
        timeout: Duration,
    },
}

/// The motion a Move started.
#[derive(Clone, Copy, Debug)]
struct Motion {
    client: ClientId,
    command_id: u32,
    controller: MoveController,
    generator: MoveGenerator,
    lost_in_row: u32,
    /// The generator's target (rad, rad/s); torque motions do not use it.
    q_d: JointVec,
    dq_d: JointVec,
}

#[derive(Clone, Copy, Debug)]
enum Mode {
    Idle,
    Move(Motion),
    Reflex,
}

/// Counters a test or the summary can read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Ticks done.
    pub ticks: u64,
    /// Motion ticks whose command came in time.
    pub fresh: u64,
    /// Motion ticks without one.
    pub missed: u64,
    /// Datagrams of the wrong size, or for a state not last published.
    pub dropped: u64,
    /// Ticks the simulator refused (each an `instability_detection` reflex).
    pub diverged: u64,
}

/// The robot as a protocol endpoint.
pub struct Connection {
    plant: Plant,
    pacing: Pacing,
    state: RobotState,
    datagram: [u8; ROBOT_STATE_SIZE],
    datagram_ready: bool,
    /// Receive buffers of the open TCP clients.
    clients: HashMap<ClientId, Vec<u8>>,
    controller: Option<(ClientId, u16)>,
    mode: Mode,
    /// The command for the state last published, if it came.
    fresh: Option<RobotCommand>,
    /// The torque applied (N m, without gravity): the echo `tau_J_d`.
    tau_d: JointVec,
    hold: JointVec,
    success: SuccessWindow,
    thresholds: CollisionThresholds,
    impedance: JointImpedance,
    transmits: VecDeque<Transmit>,
    counters: Counters,
    /// Whether motions are recorded ([`Connection::set_recording`]).
    recording: bool,
    recorder: Option<(Recorder, Counters)>,
    last_status: u8,
    records: VecDeque<MotionRecord>,
    motions: u64,
}

impl Connection {
    /// The robot around `plant`, idle and holding its pose.
    pub fn new(plant: Plant, pacing: Pacing) -> Self {
        let hold = plant.q();
        let mut c = Self {
            plant,
            pacing,
            state: RobotState::default(),
            datagram: [0; ROBOT_STATE_SIZE],
            datagram_ready: false,
            clients: HashMap::new(),
            controller: None,
            mode: Mode::Idle,
            fresh: None,
            tau_d: JointVec::zeros(),
            hold,
            success: SuccessWindow::default(),
            thresholds: CollisionThresholds::default(),
            impedance: JointImpedance::default(),
            transmits: VecDeque::new(),
            counters: Counters::default(),
            recording: false,
            recorder: None,
            last_status: 0,
            records: VecDeque::new(),
            motions: 0,
        };
        c.publish();
        c.datagram_ready = false;
        c
    }

    /// The state last published.
    pub fn state(&self) -> &RobotState {
        &self.state
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Counters so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Records every motion from now on: one trace row per tick and its figures, for
    /// [`Connection::poll_record`].
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    /// A finished motion's record, if any (with recording on).
    pub fn poll_record(&mut self) -> Option<MotionRecord> {
        self.records.pop_front()
    }

    /// Whether ticks are paced by the commands in a motion.
    pub fn lockstep(&self) -> bool {
        matches!(self.pacing, Pacing::Lockstep { .. })
    }

    /// Whether a motion is running.
    pub fn in_motion(&self) -> bool {
        matches!(self.mode, Mode::Move(_))
    }

    /// When the next tick is due, given when the last one ran (the caller's clock).
    pub fn next_tick(&self, last_tick: Duration) -> Duration {
        let period = Duration::from_secs_f64(self.plant.period());
        match self.pacing {
            Pacing::Lockstep { timeout } if self.in_motion() => {
                if self.fresh.is_some() {
                    last_tick
                } else {
                    last_tick + timeout
                }
            }
            _ => last_tick + period,
        }
    }

    /// A client opened a TCP connection.
    pub fn handle_open(&mut self, client: ClientId) {
        self.clients.insert(client, Vec::new());
    }

    /// A client's TCP connection closed (EOF or error). A motion it ran keeps running without
    /// commands until the missed-command rule ends it, as on the robot.
    pub fn handle_closed(&mut self, client: ClientId) {
        self.clients.remove(&client);
        if self.controller.is_some_and(|(c, _)| c == client) {
            self.controller = None;
        }
    }

    /// Bytes arrived from a client's TCP stream.
    pub fn handle_tcp(&mut self, client: ClientId, bytes: &[u8]) {
        let Some(buf) = self.clients.get_mut(&client) else {
            return;
        };
        buf.extend_from_slice(bytes);
        loop {
            let buf = &self.clients[&client];
            let Some(h) = Header::decode(buf) else {
                return;
            };
            let size = h.size as usize;
            if !(HEADER_SIZE..=MAX_FRAME).contains(&size) {
                self.close(client);
                return;
            }
            if buf.len() < size {
                return;
            }
            let frame: Vec<u8> = buf[..size].to_vec();
            self.clients
                .get_mut(&client)
                .expect("present")
                .drain(..size);
            match Request::decode(&h, &frame) {
                Ok(r) => self.request(client, &h, r),
                Err(_) => {
                    self.close(client);
                    return;
                }
            }
            if !self.clients.contains_key(&client) {
                return;
            }
        }
    }

    fn close(&mut self, client: ClientId) {
        self.handle_closed(client);
        self.transmits.push_back(Transmit::Close(client));
    }

    fn send(&mut self, client: ClientId, bytes: Vec<u8>) {
        self.transmits.push_back(Transmit::Tcp { client, bytes });
    }

    fn request(&mut self, client: ClientId, h: &Header, r: Request) {
        let is_controller = self.controller.is_some_and(|(c, _)| c == client);
        if let Request::Connect { version, udp_port } = r {
            if version != VERSION {
                let reply = service::connect_reply(h.command_id, status::INCOMPATIBLE_VERSION);
                self.send(client, reply);
                return;
            }
            if self.controller.is_some() && !is_controller {
                self.close(client);
                return;
            }
            self.controller = Some((client, udp_port));
            self.send(
                client,
                service::connect_reply(h.command_id, status::SUCCESS),
            );
            // The client blocks on a first state right after Connect.
            self.datagram_ready = true;
            return;
        }
        if !is_controller {
            // Services before a successful Connect: not a libfranka client.
            self.close(client);
            return;
        }
        let ok = status::SUCCESS;
        let reply = |s: u8| service::reply(h.command, h.command_id, s, &[]);
        match r {
            Request::Connect { .. } => unreachable!("handled above"),
            Request::Move {
                controller,
                generator,
                ..
            } => self.start_move(client, h.command_id, controller, generator),
            Request::StopMove => {
                self.send(client, reply(ok));
                if let Mode::Move(m) = self.mode {
                    self.end_motion(&m, move_status::PREEMPTED);
                }
            }
            Request::SetCollisionBehavior { torque, .. } => {
                let s = if self.in_motion() {
                    status::COMMAND_NOT_POSSIBLE
                } else if torque.iter().flatten().any(|t| !t.is_finite() || *t < 0.0) {
                    status::INVALID_ARGUMENT
                } else {
                    self.thresholds = CollisionThresholds {
                        lower: torque[2],
                        upper: torque[3],
                    };
                    ok
                };
                self.send(client, reply(s));
            }
            Request::SetJointImpedance { k_theta } => {
                let s = if self.in_motion() {
                    status::COMMAND_NOT_POSSIBLE
                } else if k_theta.iter().any(|k| !k.is_finite() || *k < 0.0) {
                    status::INVALID_ARGUMENT
                } else {
                    self.impedance = JointImpedance { k: k_theta };
                    ok
                };
                self.send(client, reply(s));
            }
            Request::SetEEToK { ee_t_k } => {
                self.state.EE_T_K = ee_t_k;
                self.send(client, reply(ok));
            }
            Request::SetNEToEE { ne_t_ee } => {
                self.state.NE_T_EE = ne_t_ee;
                let f_t_ne = nalgebra::Matrix4::from_column_slice(&self.state.F_T_NE);
                let ne = nalgebra::Matrix4::from_column_slice(&ne_t_ee);
                self.state.F_T_EE.copy_from_slice((f_t_ne * ne).as_slice());
                self.send(client, reply(ok));
            }
            Request::SetLoad { mass, com, inertia } => {
                // Reported to the client's model; the plant's load is the configured hammer.
                self.state.m_load = mass;
                self.state.F_x_Cload = com;
                self.state.I_load = inertia;
                self.send(client, reply(ok));
            }
            Request::SetCartesianImpedance { .. } | Request::SetGuidingMode { .. } => {
                // Accepted and stored by the robot; no Cartesian controller or guiding here.
                self.send(client, reply(ok));
            }
            Request::AutomaticErrorRecovery => {
                if !self.in_motion() {
                    self.state.errors = [false; ERROR_COUNT];
                    self.mode = Mode::Idle;
                    self.hold = self.plant.q();
                }
                self.send(client, reply(ok));
            }
            Request::GetRobotModel => {
                let urdf = self.plant.urdf().as_bytes().to_vec();
                self.send(client, service::reply(h.command, h.command_id, ok, &urdf));
            }
        }
    }

    fn start_move(
        &mut self,
        client: ClientId,
        command_id: u32,
        controller: MoveController,
        generator: MoveGenerator,
    ) {
        let supported = matches!(
            (controller, generator),
            (MoveController::External, MoveGenerator::None)
                | (
                    MoveController::JointImpedance | MoveController::External,
                    MoveGenerator::JointPosition | MoveGenerator::JointVelocity
                )
        );
        if !matches!(self.mode, Mode::Idle) || !supported {
            let r = service::reply(id::MOVE, command_id, move_status::COMMAND_NOT_POSSIBLE, &[]);
            self.send(client, r);
            return;
        }
        self.send(
            client,
            service::reply(id::MOVE, command_id, move_status::MOTION_STARTED, &[]),
        );
        self.mode = Mode::Move(Motion {
            client,
            command_id,
            controller,
            generator,
            lost_in_row: 0,
            q_d: self.plant.q(),
            dq_d: JointVec::zeros(),
        });
        self.tau_d = JointVec::zeros();
        self.success = SuccessWindow::default();
        self.fresh = None;
        self.state.reflex_reason = [false; ERROR_COUNT];
        if self.recording {
            self.recorder = Some((
                Recorder::new(self.plant.counts(), self.plant.period()),
                self.counters,
            ));
        }
    }

    /// Ends the motion `m` with the final Move reply `status`.
    fn end_motion(&mut self, m: &Motion, status: u8) {
        self.last_status = status;
        self.send(
            m.client,
            service::reply(id::MOVE, m.command_id, status, &[]),
        );
        self.hold = self.plant.q();
        self.tau_d = JointVec::zeros();
        self.fresh = None;
        self.mode = if status == move_status::REFLEX_ABORTED {
            Mode::Reflex
        } else {
            Mode::Idle
        };
    }

    fn reflex(&mut self, m: &Motion, errors: &[bool; ERROR_COUNT]) {
        for (i, e) in errors.iter().enumerate() {
            if *e {
                self.state.errors[i] = true;
                self.state.reflex_reason[i] = true;
            }
        }
        self.end_motion(m, move_status::REFLEX_ABORTED);
    }

    /// A UDP datagram arrived: kept if it is a command for the state last published.
    pub fn handle_datagram(&mut self, bytes: &[u8]) {
        match RobotCommand::decode(bytes) {
            Some(c) if self.in_motion() && c.message_id == self.state.message_id => {
                self.fresh = Some(c);
            }
            _ => self.counters.dropped += 1,
        }
    }

    /// One 1 ms tick: apply the command (or the last one), step the plant, check the limits,
    /// publish the next state.
    pub fn handle_tick(&mut self) -> Result<()> {
        self.counters.ticks += 1;
        let mut errors = [false; ERROR_COUNT];
        let fresh = self.fresh.take();
        let was_moving = self.in_motion();
        // The joint impedance acts on the motor side (K_theta), collocated with its torque.
        let q = self.plant.theta();
        let dq = self.plant.dtheta();
        let hold = self.plant.theta_for(&self.hold);
        let tau = match self.mode {
            Mode::Move(mut m) => {
                self.success.push(fresh.is_some());
                let mut finished = false;
                match fresh {
                    Some(c) => {
                        self.counters.fresh += 1;
                        m.lost_in_row = 0;
                        finished = self.command(&mut m, &c, &mut errors);
                    }
                    None => {
                        self.counters.missed += 1;
                        m.lost_in_row += 1;
                        if m.lost_in_row >= MAX_LOST_IN_ROW {
                            errors[bit::COMMUNICATION_CONSTRAINTS] = true;
                        }
                    }
                }
                let failed = errors.iter().any(|e| *e);
                if finished || failed {
                    if failed {
                        self.reflex(&m, &errors);
                    }
                    // The motion ended: the robot's hold takes over from this tick.
                    self.impedance.torque(
                        self.plant.loaded(),
                        &q,
                        &dq,
                        &self.plant.theta_for(&self.hold),
                        &JointVec::zeros(),
                    )
                } else {
                    self.mode = Mode::Move(m);
                    match m.controller {
                        MoveController::External => self.tau_d,
                        _ => {
                            let theta_d = self.plant.theta_for(&m.q_d);
                            self.impedance
                                .torque(self.plant.loaded(), &q, &dq, &theta_d, &m.dq_d)
                        }
                    }
                }
            }
            Mode::Idle | Mode::Reflex => {
                self.impedance
                    .torque(self.plant.loaded(), &q, &dq, &hold, &JointVec::zeros())
            }
        };
        let (t, q0, dq0) = (self.plant.time(), self.plant.q(), self.plant.dq());
        let moving = was_moving; // recorded: the ticks that ran in the motion
        if self.plant.step(&tau).is_err() {
            // The simulator diverged (e.g. a wild command on a stiff contact): the robot's
            // instability detection. The arm restarts at rest where it was last held.
            let mut e = [false; ERROR_COUNT];
            e[bit::INSTABILITY] = true;
            if let Mode::Move(m) = self.mode {
                self.reflex(&m, &e);
            } else {
                self.state.errors[bit::INSTABILITY] = true;
                self.mode = Mode::Reflex;
            }
            self.plant.reset(&self.hold)?;
            self.counters.diverged += 1;
        }
        if let (true, Some((r, _))) = (moving, self.recorder.as_mut()) {
            r.push(t, q0, dq0, tau, self.plant.last());
        }
        if let Mode::Move(m) = self.mode {
            let out = *self.plant.last();
            let (q, dq) = (self.plant.q(), self.plant.dq());
            let (hit, (contact, collision)) = motion::state_errors(
                self.plant.robot(),
                &q,
                &dq,
                &out.tau_j,
                &out.tau_ext,
                &self.thresholds,
                &mut errors,
            );
            self.state.joint_contact = contact;
            self.state.joint_collision = collision;
            if hit {
                self.reflex(&m, &errors);
            }
        }
        if !self.in_motion() {
            if let Some((r, c0)) = self.recorder.take() {
                let errors = (0..ERROR_COUNT)
                    .filter(|&b| {
                        self.last_status == move_status::REFLEX_ABORTED
                            && self.state.reflex_reason[b]
                    })
                    .map(motion::error_name)
                    .collect();
                let (fresh, missed) = (
                    self.counters.fresh - c0.fresh,
                    self.counters.missed - c0.missed,
                );
                let rec = r.finish(
                    self.motions,
                    self.last_status,
                    errors,
                    fresh,
                    missed,
                    self.plant.counts(),
                );
                self.records.push_back(rec);
                self.motions += 1;
            }
        }
        self.publish();
        Ok(())
    }

    /// Applies a fresh command to the motion `m`; true if it finished the motion (the tick then
    /// steps the robot's hold, published as idle).
    fn command(
        &mut self,
        m: &mut Motion,
        c: &RobotCommand,
        errors: &mut [bool; ERROR_COUNT],
    ) -> bool {
        let finished = match m.generator {
            MoveGenerator::None => c.torque_command_finished,
            _ => c.motion_generation_finished,
        };
        if finished {
            self.end_motion(m, move_status::SUCCESS);
            return true;
        }
        if m.controller == MoveController::External {
            let period = self.plant.period();
            if let Some(b) =
                motion::torque_command_errors(self.plant.robot(), period, &self.tau_d, &c.tau_J_d)
            {
                errors[b] = true;
                return false;
            }
            self.tau_d = JointVec::from(c.tau_J_d);
        }
        match m.generator {
            MoveGenerator::JointPosition => {
                if c.q_c.iter().all(|x| x.is_finite()) {
                    let q_c = JointVec::from(c.q_c);
                    m.dq_d = (q_c - m.q_d) / self.plant.period();
                    m.q_d = q_c;
                } else {
                    errors[bit::JOINT_POSITION_LIMITS] = true;
                }
            }
            MoveGenerator::JointVelocity => {
                if c.dq_c.iter().all(|x| x.is_finite()) {
                    m.dq_d = JointVec::from(c.dq_c);
                    m.q_d += m.dq_d * self.plant.period();
                } else {
                    errors[bit::JOINT_VELOCITY] = true;
                }
            }
            _ => {}
        }
        false
    }

    /// Fills and encodes the next state.
    fn publish(&mut self) {
        self.state.message_id += 1;
        self.plant.fill(&mut self.state);
        let s = &mut self.state;
        let (robot_mode, generator, controller) = match self.mode {
            Mode::Idle => (1, 0, 0),
            Mode::Reflex => (4, 0, 0),
            Mode::Move(m) => (
                2,
                match m.generator {
                    MoveGenerator::JointPosition => 1,
                    MoveGenerator::JointVelocity => 2,
                    MoveGenerator::CartesianPosition => 3,
                    MoveGenerator::CartesianVelocity => 4,
                    MoveGenerator::None => 5,
                },
                match m.controller {
                    MoveController::JointImpedance => 0,
                    MoveController::CartesianImpedance => 1,
                    MoveController::External => 2,
                },
            ),
        };
        s.robot_mode = robot_mode;
        s.motion_generator_mode = generator;
        s.controller_mode = controller;
        s.tau_J_d = self.tau_d.into();
        match self.mode {
            Mode::Move(m) if m.generator != MoveGenerator::None => {
                s.q_d = m.q_d.into();
                s.dq_d = m.dq_d.into();
            }
            Mode::Move(_) => {
                s.q_d = s.q;
                s.dq_d = s.dq;
            }
            _ => {
                s.q_d = self.hold.into();
                s.dq_d = [0.0; DOF];
            }
        }
        s.control_command_success_rate = if matches!(self.mode, Mode::Move(_)) {
            self.success.rate()
        } else {
            0.0
        };
        self.state.encode(&mut self.datagram);
        self.datagram_ready = true;
    }

    /// The next TCP action, if any.
    pub fn poll_transmit(&mut self) -> Option<Transmit> {
        self.transmits.pop_front()
    }

    /// The state datagram to send, the controlling client and its UDP port, once per tick (and once right
    /// after Connect); `None` with no controlling client.
    pub fn poll_datagram(&mut self) -> Option<(ClientId, u16, &[u8; ROBOT_STATE_SIZE])> {
        if !self.datagram_ready {
            return None;
        }
        self.datagram_ready = false;
        let (client, port) = self.controller?;
        Some((client, port, &self.datagram))
    }
}

#[cfg(test)]
#[path = "connection_tests.rs"]
mod tests;
