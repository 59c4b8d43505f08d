//! `hammer serve`: the simulated FR3 as a robot speaking libfranka's protocol (server version
//! 10) on 127.0.0.1, so unmodified libfranka, pylibfranka and franky programs run against it.

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hammer_franka::connection::{Connection, Pacing};
use hammer_franka::plant::{Plant, READY};
use hammer_franka::server::Server;

use crate::common::config_source;

/// Arguments of `hammer serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory of config files overriding the embedded defaults (file by file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Address to bind (TCP service port and the UDP state stream).
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// TCP service port (libfranka connects to 1337); 0 lets the system choose (printed).
    #[arg(long, default_value_t = 1337)]
    port: u16,
    /// Each tick of a motion waits for its command (deterministic; for CI and slow controllers).
    #[arg(long)]
    lockstep: bool,
    /// In --lockstep, the longest wait for a command before the tick counts it as missed (ms).
    #[arg(long, default_value_t = 1.0)]
    lockstep_timeout: f64,
    /// Stop after this many seconds of wall clock (default: until Ctrl-C).
    #[arg(long)]
    duration: Option<f64>,
    /// Write each motion's trace (`motion_NNNN.csv`: the load cell's force beside q, tau_J, ...)
    /// and summary (`motion_NNNN.json`) into this directory (created if missing).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Print the tick's cost and lateness (p50, p99, max) when stopping.
    #[arg(long)]
    bench: bool,
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

/// Runs the server.
pub fn run(a: Args) -> Result<(), Box<dyn std::error::Error>> {
    if !(a.lockstep_timeout.is_finite() && a.lockstep_timeout > 0.0) {
        return Err(format!(
            "--lockstep-timeout: expected a positive number of ms, found {}",
            a.lockstep_timeout
        )
        .into());
    }
    let source = config_source(a.config.as_deref())?;
    let plant = Plant::new(&source, &READY)?;
    let pacing = if a.lockstep {
        Pacing::Lockstep {
            timeout: Duration::from_secs_f64(a.lockstep_timeout * 1e-3),
        }
    } else {
        Pacing::RealTime
    };
    let mut conn = Connection::new(plant, pacing);
    let server = Server::bind(SocketAddr::new(a.bind, a.port))?;
    // SAFETY: installs an async-signal-safe handler (one atomic store) before the loop starts.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    println!(
        "hammer serve: listening on {} ({})",
        server.local_addr()?,
        if a.lockstep { "lockstep" } else { "real time" }
    );
    let max_ticks = a.duration.map(|d| (d * 1000.0).max(0.0) as u64);
    if let Some(dir) = &a.log {
        std::fs::create_dir_all(dir).map_err(|e| format!("--log {}: {e}", dir.display()))?;
    }
    let timing = server.run(&mut conn, &STOP, max_ticks, a.log.as_deref())?;
    let c = conn.counters();
    println!(
        "hammer serve: {} ticks, {} commands in time, {} missed, {} datagrams dropped",
        c.ticks, c.fresh, c.missed, c.dropped
    );
    if a.bench && !timing.cost.is_empty() {
        println!(
            "tick cost (us): p50 {} p99 {} max {}; lateness (us): p50 {} p99 {} max {}",
            timing.cost.quantile(0.5),
            timing.cost.quantile(0.99),
            timing.cost.quantile(1.0),
            timing.lateness.quantile(0.5),
            timing.lateness.quantile(0.99),
            timing.lateness.quantile(1.0)
        );
    }
    Ok(())
}
