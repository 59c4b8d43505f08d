//! The side channel: what the robot cannot report (the load cell's force), logged per motion as
//! the project's trace (`hammer_env::trace`, the columns of `hammer simulate --trace`) with a
//! summary like `hammer simulate`'s. The rows are kept in memory during the motion and written
//! by the loop when it ends (no I/O per tick).

use std::path::Path;

use hammer_env::metrics::{MetricsAccumulator, StrikeMetrics};
use hammer_env::model::JointVec;
use hammer_env::sim::{StepCounts, TickOutput};
use hammer_env::strike::TraceRow;
use hammer_env::trace;

use crate::error::Result;

/// Rows reserved at a motion's start (one per tick: 10 s).
const RESERVE: usize = 10_000;

/// A motion being recorded.
pub struct Recorder {
    rows: Vec<TraceRow>,
    acc: MetricsAccumulator,
    counts0: StepCounts,
    period: f64,
}

/// One finished motion.
pub struct MotionRecord {
    /// Motions recorded before this one.
    pub index: u64,
    /// The final Move status (0 success, 2 preempted, 8 reflex aborted).
    pub status: u8,
    /// The names of the errors that ended it.
    pub errors: Vec<&'static str>,
    /// Commands in time and missed.
    pub fresh: u64,
    /// Ticks without a command in time.
    pub missed: u64,
    /// One row per tick.
    pub rows: Vec<TraceRow>,
    /// The strike's figures (peak force, impulses, peak torques).
    pub metrics: StrikeMetrics,
}

impl Recorder {
    /// Starts recording with the plant's physics counters now; `period` is its control period
    /// (s).
    pub fn new(counts0: StepCounts, period: f64) -> Self {
        Self {
            rows: Vec::with_capacity(RESERVE),
            acc: MetricsAccumulator::default(),
            counts0,
            period,
        }
    }

    /// Adds the tick that started at `t` from (`q`, `qd`) with the applied `tau_d`.
    pub fn push(&mut self, t: f64, q: JointVec, qd: JointVec, tau_d: JointVec, out: &TickOutput) {
        self.acc.add(t, self.period, out, true);
        self.rows.push(TraceRow {
            t,
            q,
            qd,
            tau_d,
            out: *out,
        });
    }

    /// The finished record; `counts` are the plant's counters now.
    #[allow(clippy::too_many_arguments)]
    pub fn finish(
        self,
        index: u64,
        status: u8,
        errors: Vec<&'static str>,
        fresh: u64,
        missed: u64,
        counts: StepCounts,
    ) -> MotionRecord {
        let c0 = self.counts0;
        let delta = StepCounts {
            coarse: counts.coarse - c0.coarse,
            fine: counts.fine - c0.fine,
            fine_ticks: counts.fine_ticks - c0.fine_ticks,
            contact: counts.contact - c0.contact,
            flight: counts.flight - c0.flight,
        };
        MotionRecord {
            index,
            status,
            errors,
            fresh,
            missed,
            rows: self.rows,
            metrics: self.acc.finish(delta),
        }
    }
}

impl MotionRecord {
    /// The summary: `hammer simulate`'s keys plus the motion's status, errors and command counts.
    pub fn summary(&self) -> serde_json::Value {
        let mut v = trace::summary_json(&self.metrics, 0.0);
        if let Some(o) = v.as_object_mut() {
            o.remove("wall_s");
        }
        v["motion"] = self.index.into();
        v["move_status"] = self.status.into();
        v["errors"] = self.errors.clone().into();
        v["ticks"] = self.rows.len().into();
        v["commands_in_time"] = self.fresh.into();
        v["commands_missed"] = self.missed.into();
        v
    }

    /// Writes `motion_NNNN.csv` (the trace) and `motion_NNNN.json` (the summary) into `dir`,
    /// each atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let stem = format!("motion_{:04}", self.index);
        trace::write_trace(
            &dir.join(format!("{stem}.csv")),
            self.rows.iter().map(Into::into),
        )?;
        trace::write_json(&dir.join(format!("{stem}.json")), &self.summary())?;
        Ok(())
    }
}
