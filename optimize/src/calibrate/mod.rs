//! `hammer calibrate`: system identification of any config keys against target figures of the
//! experiments (per-controller peaks of chosen joints over a named window, the peak force, ratios
//! between controllers), by the project's CMA-ES.
//!
//! A calibration file (`configs/calibration/paper.toml` is the paper's) declares
//! - `[[parameter]]`s: one or more config keys (`FILE:dotted.key[index]`, any file of a config
//!   directory, the experiment files included) set to, or offset by, one value within bounds,
//!   searched in `[0, 1]` (log-scaled between the bounds if `log = true`);
//! - `[[target]]`s: an experiment, a controller, a quantity (`tau` of a joint over a window, or
//!   `force`), the paper's value, optionally as a ratio to another controller's, a weight, and
//!   whether it is fitted (`fit = false`: predicted and reported beside the fit);
//! - `[[log]]`s: logged strikes (the CSV a libfranka user records at 1 kHz,
//!   [`hammer_env::franka_log`]), each with the experiment and controller that struck it, the
//!   compared signals and joints and a window about the first contact: fitted by a trace error;
//! - `[search]`: seed, evaluation budget, trials per controller, initial step size.
//!
//! The objective is the weighted sum of squared relative errors of the fitted targets, plus per
//! log its weight times the mean squared error of the compared samples, each normalized by the
//! largest logged magnitude of its signal and joint in the window. A log is compared with the
//! experiment's trial simulated without trial variation (no sensor noise, the plate where
//! planned), aligned at the first contact: the first tick whose logged force exceeds 0.5 N, or,
//! without a force column, the first whose joint-7 `tau_ext_hat_filtered` passes the
//! controller's trigger (as M3's switch sees it); the simulation is aligned by the same rule. After the
//! search, the sensitivities of the relative errors to each parameter (central differences in the
//! normalized coordinates) give each parameter's standard error for an assumed 5 % uncertainty of
//! the target figures; a parameter whose error exceeds a tenth of its range, or that ends on a
//! bound, is reported as **not identified** by the data. With an output directory, every
//! generation writes the best-so-far report (`report.json`, `"partial": true`), the fitted
//! config files (`config/`) and the optimizer state (`cmaes_state.json`) atomically; `resume`
//! continues from the state if it was started from the same calibration file.
//!
//! The files: `spec.rs` (the calibration file and its checks), `keys.rs` (the config keys a
//! parameter sets), `targets.rs` (the target figures and their errors), `logs.rs` (the logged
//! strikes), `objective.rs` (the objective at one point), `search.rs` (the CMA-ES search, its
//! files and resume) and `report.rs` (the report and its table).

mod keys;
mod logs;
mod objective;
mod report;
mod search;
mod spec;
mod targets;

pub use keys::{edited_files, source_at};
pub use logs::{load_logs, simulate_log};
pub use report::{report, table};
pub use search::{CalibrateOutcome, CalibrateRequest, calibrate};
pub use spec::{
    CalibrationSpec, LogTarget, Mode, Parameter, Quantity, Search, TargetFigure, Window,
};
pub use targets::figures;

/// Assumed relative uncertainty of a target figure, for the standard errors.
pub const TARGET_UNCERTAINTY: f64 = 0.05;
/// A parameter is identified if its standard error is below this fraction of its range.
pub const IDENTIFIED_FRACTION: f64 = 0.1;
