//! Writing traces (CSV) and summaries (JSON), atomically (write to a temporary file, rename).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::strike::{StrikeMetrics, TraceRow};

/// Writes `bytes` to `path` atomically, creating the parent directory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Writes pretty JSON atomically.
pub fn write_json(path: &Path, value: &Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("JSON values serialize");
    write_atomic(path, (text + "\n").as_bytes())
}

/// Per-tick trace: time, q, qd, tau_cmd (without gravity), tau_measured (tau_J, with gravity),
/// tau_ext_hat (filtered external-torque estimate), load-cell force (peak within the tick and at
/// its end), and whether the tick was fine.
pub fn write_trace_csv(path: &Path, rows: &[TraceRow]) -> Result<()> {
    let mut s = String::from("t_s");
    for name in ["q", "qd", "tau_cmd", "tau_measured", "tau_ext_hat"] {
        for i in 1..=7 {
            let _ = write!(s, ",{name}{i}");
        }
    }
    s.push_str(",force_peak_N,force_N,fine\n");
    for r in rows {
        let _ = write!(s, "{:.6}", r.t);
        for v in
            r.q.iter()
                .chain(r.qd.iter())
                .chain(r.out.tau_cmd.iter())
                .chain(r.out.tau_j.iter())
        {
            let _ = write!(s, ",{v:.9e}");
        }
        let _ = writeln!(
            s,
            ",{:.6e},{:.6e},{}",
            r.out.force_peak, r.out.force_end, r.out.fine as u8
        );
    }
    write_atomic(path, s.as_bytes())
}

/// `summary.json` of `hammer simulate` (keys of DESIGN.md, "Interfaces", plus more).
pub fn summary_json(m: &StrikeMetrics, wall_s: f64) -> Value {
    json!({
        "peak_force_N": m.peak_force_n,
        "impulse_Ns": m.impulse_ns,
        "impulse_total_Ns": m.impulse_total_ns,
        "peak_tau_Nm": m.peak_tau_nm,
        "contact_time_s": m.contact_time_s,
        "coarse_steps": m.coarse_steps,
        "fine_steps": m.fine_steps,
        "contact_steps": m.contact_steps,
        "flight_steps": m.flight_steps,
        "wall_s": wall_s,
    })
}
