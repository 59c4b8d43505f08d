//! The thin real-time loop: std::net sockets and the wall clock around a [`Connection`].
//! One thread: accept and read TCP (non-blocking), wait on the UDP socket until the next tick is
//! due (so a lockstep command wakes it at once), tick, send the state. Tick cost and jitter go to
//! fixed histograms (no allocation per tick).

use std::collections::HashMap;
use std::io::{ErrorKind, Read, Write};
use std::net::{IpAddr, SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::connection::{ClientId, Connection, Transmit};
use crate::error::{Error, Result};

/// Histogram bins (1 us each, the last one catches everything above).
const BINS: usize = 20_000;

/// A fixed histogram of durations in microseconds.
pub struct Histogram {
    bins: Vec<u64>,
    n: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            bins: vec![0; BINS],
            n: 0,
        }
    }
}

impl Histogram {
    /// Records `d`.
    pub fn push(&mut self, d: Duration) {
        let us = (d.as_micros() as usize).min(BINS - 1);
        self.bins[us] += 1;
        self.n += 1;
    }

    /// Samples recorded.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The `p` quantile (0..=1) in microseconds (bin resolution).
    pub fn quantile(&self, p: f64) -> u64 {
        let target = ((self.n as f64) * p).ceil().max(1.0) as u64;
        let mut acc = 0;
        for (i, c) in self.bins.iter().enumerate() {
            acc += c;
            if acc >= target {
                return i as u64;
            }
        }
        (BINS - 1) as u64
    }
}

/// What the loop measured.
#[derive(Default)]
pub struct Timing {
    /// Wall time of `handle_tick` (the simulator's step plus the state's encoding).
    pub cost: Histogram,
    /// How late each tick started against its due time.
    pub lateness: Histogram,
}

struct Client {
    stream: TcpStream,
    peer: IpAddr,
}

fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Error {
    let what = what.into();
    move |source| Error::Io { what, source }
}

/// The bound sockets of a server.
pub struct Server {
    listener: TcpListener,
    udp: UdpSocket,
}

impl Server {
    /// Binds TCP `addr` and a UDP socket on the same address, port chosen by the system.
    pub fn bind(addr: SocketAddr) -> Result<Self> {
        let listener = TcpListener::bind(addr).map_err(io(format!("bind TCP {addr}")))?;
        listener
            .set_nonblocking(true)
            .map_err(io("set TCP listener non-blocking"))?;
        let udp_addr = SocketAddr::new(addr.ip(), 0);
        let udp = UdpSocket::bind(udp_addr).map_err(io(format!("bind UDP {udp_addr}")))?;
        udp.set_nonblocking(true)
            .map_err(io("set UDP socket non-blocking"))?;
        Ok(Self { listener, udp })
    }

    /// The TCP address clients connect to.
    pub fn local_addr(&self) -> Result<SocketAddr> {
        self.listener.local_addr().map_err(io("TCP local address"))
    }

    /// Serves `conn` until `stop` is set (or `max_ticks` ticks, if given). With `log_dir`, each
    /// finished motion is written there (`motion_NNNN.csv` and `.json`) and summarized on stdout.
    /// Returns the timing.
    pub fn run(
        &self,
        conn: &mut Connection,
        stop: &AtomicBool,
        max_ticks: Option<u64>,
        log_dir: Option<&Path>,
    ) -> Result<Timing> {
        conn.set_recording(log_dir.is_some());
        let mut timing = Timing::default();
        let mut clients: HashMap<ClientId, Client> = HashMap::new();
        let mut next_id: ClientId = 0;
        let mut buf = vec![0u8; 64 * 1024];
        let mut dgram = [0u8; 4096];
        let start = Instant::now();
        let mut last_tick = Duration::ZERO;
        let mut ticks = 0u64;
        while !stop.load(Ordering::Relaxed) && max_ticks.is_none_or(|m| ticks < m) {
            // TCP: accept, read.
            loop {
                match self.listener.accept() {
                    Ok((stream, peer)) => {
                        let _ = stream.set_nodelay(true);
                        if stream.set_nonblocking(true).is_ok() {
                            next_id += 1;
                            clients.insert(
                                next_id,
                                Client {
                                    stream,
                                    peer: peer.ip(),
                                },
                            );
                            conn.handle_open(next_id);
                        }
                    }
                    Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                    Err(_) => break,
                }
            }
            let mut closed = Vec::new();
            for (id, c) in &mut clients {
                loop {
                    match c.stream.read(&mut buf) {
                        Ok(0) => {
                            closed.push(*id);
                            break;
                        }
                        Ok(n) => conn.handle_tcp(*id, &buf[..n]),
                        Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                        Err(e) if e.kind() == ErrorKind::Interrupted => {}
                        Err(_) => {
                            closed.push(*id);
                            break;
                        }
                    }
                }
            }
            for id in closed {
                clients.remove(&id);
                conn.handle_closed(id);
            }
            flush(conn, &mut clients);
            // UDP until the tick is due.
            let due = conn.next_tick(last_tick);
            let now = start.elapsed();
            if now < due {
                wait_readable(&self.udp, (due - now).min(Duration::from_millis(1)));
                while let Ok((n, _)) = self.udp.recv_from(&mut dgram) {
                    conn.handle_datagram(&dgram[..n]);
                }
                continue;
            }
            let t0 = start.elapsed();
            timing.lateness.push(t0.saturating_sub(due));
            conn.handle_tick()?;
            timing.cost.push(start.elapsed() - t0);
            ticks += 1;
            // Real time keeps the schedule (a late tick does not shift the next; ticks missed
            // while the process was descheduled are caught up, as robot time passes regardless)
            // unless more than 100 ticks behind. Lockstep in a motion restarts it from this tick:
            // each state gets the full timeout, so the server's own delays never count against
            // the client.
            last_tick =
                if conn.lockstep() && conn.in_motion() || due + Duration::from_millis(100) < t0 {
                    t0
                } else {
                    due
                };
            send_state(conn, &self.udp, &clients);
            flush(conn, &mut clients);
            while let Some(r) = conn.poll_record() {
                if let Some(dir) = log_dir {
                    match r.write(dir) {
                        Ok(()) => println!("hammer serve: motion {}: {}", r.index, r.summary()),
                        Err(e) => eprintln!("hammer serve: motion {}: {e}", r.index),
                    }
                }
            }
        }
        Ok(timing)
    }
}

/// Waits until `udp` is readable or `timeout` has passed. `ppoll` takes a nanosecond timeout on
/// the kernel's high-resolution timers; a socket's SO_RCVTIMEO is rounded to scheduler ticks
/// (4-10 ms), far too coarse for a 1 ms loop.
fn wait_readable(udp: &UdpSocket, timeout: Duration) {
    use std::os::fd::AsRawFd;
    let mut fd = libc::pollfd {
        fd: udp.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    let ts = libc::timespec {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_nsec: libc::c_long::from(timeout.subsec_nanos() as i32),
    };
    // SAFETY: one valid pollfd and a valid timespec; no signal mask change.
    unsafe {
        libc::ppoll(&mut fd, 1, &ts, std::ptr::null());
    }
}

fn send_state(conn: &mut Connection, udp: &UdpSocket, clients: &HashMap<ClientId, Client>) {
    if let Some((client, port, bytes)) = conn.poll_datagram() {
        if let Some(c) = clients.get(&client) {
            let _ = udp.send_to(bytes, SocketAddr::new(c.peer, port));
        }
    }
}

fn flush(conn: &mut Connection, clients: &mut HashMap<ClientId, Client>) {
    while let Some(t) = conn.poll_transmit() {
        match t {
            Transmit::Tcp { client, bytes } => {
                if let Some(c) = clients.get_mut(&client) {
                    if write_all(&mut c.stream, &bytes).is_err() {
                        clients.remove(&client);
                        conn.handle_closed(client);
                    }
                }
            }
            Transmit::Close(client) => {
                if let Some(c) = clients.remove(&client) {
                    let _ = c.stream.shutdown(std::net::Shutdown::Both);
                }
            }
        }
    }
}

/// Writes all of `b` to a non-blocking stream, waiting briefly when its buffer is full (bounded:
/// a client that reads nothing for 1 s is dropped).
fn write_all(s: &mut TcpStream, mut b: &[u8]) -> std::io::Result<()> {
    let deadline = Instant::now() + Duration::from_secs(1);
    while !b.is_empty() {
        match s.write(b) {
            Ok(0) => return Err(ErrorKind::WriteZero.into()),
            Ok(n) => b = &b[n..],
            Err(e) if e.kind() == ErrorKind::WouldBlock && Instant::now() < deadline => {
                std::thread::sleep(Duration::from_micros(50));
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}
