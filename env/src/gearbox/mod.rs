//! Gear transmission and torque-sensor model of each joint (the paper's Fig. 1, Eq. 1-4),
//! after Kikuuwe's two-cart model with asymmetric load-dependent friction (Mech. Mach. Theory
//! 179, 2023), as reconstructed in `docs/research/gear_model_and_franka.md`.
//!
//! # Model (output-referred, per joint)
//!
//! Link angle `q` (rad, simulated elsewhere), motor-side angle `theta` referred to the gear
//! output (rad), measured sensor torque `tau_J` (N m, acts on the link in `+q`):
//!
//! ```text
//! tau_J = k (theta - q) + d (dtheta - qd)                       sensor spring   (Eq. 4)
//! (N^2 M + m) ddtheta = tau_m - tau_J - F_f                     gear, reduced   (Eq. 2-3)
//! F_f ∈ |alpha_i tau_in + alpha_o tau_out| Sgn(dtheta)          mesh friction
//! tau_in  = tau_m - N^2 M ddtheta    (drive reaching the mesh)
//! tau_out = tau_J + m ddtheta        (load leaving the mesh),   F_f = tau_in - tau_out
//! ```
//! with `alpha_i = mu cot(theta_s)`, `alpha_o = mu cot(theta_m)`. The link then obeys
//! `J qdd = tau_J + tau_ext + ...` (the paper's hammer, Eq. 1, with `f_e` the external load).
//!
//! # Sign convention (how the printed Eq. 1-4 were made consistent)
//!
//! As printed, `M_h p'' = f_e - f_s` with `f_s = k (q - p)` pushes the hammer away from the
//! gear output (anti-restoring). We keep one positive direction for the link, the gear output
//! and the motor, and define the sensor torque as the torque **on the link**,
//! `tau_J = k (theta - q)`, equal and opposite on the gear output. In the paper's symbols:
//! `p -> q` (link/hammer), `q -> theta` (output cart), `f_s -> -tau_J` (force on the output cart;
//! the paper's measured `f_s` is our `-tau_J`), `f_m -> tau_m / N`. With this, zero friction
//! conserves energy (tested) and `tau_J = tau_m` at rest without load, as `tau_J` does on the
//! FR3 when it only holds its command. The efficiencies come out as
//! `(1 - alpha_i)/(1 + alpha_o)` forward and `(1 - alpha_o)/(1 + alpha_i)` backward.
//!
//! # Discretisation
//!
//! Backward Euler in `dtheta`; the set-valued friction is solved per step in closed form
//! ([`solve_mesh`]), so sticking is exact (`dtheta == 0.0`) and there is no chattering. Every
//! step dissipates: `F_f dtheta >= 0` and backward Euler's numerical damping is non-negative,
//! so without inputs the discrete energy never grows.
//!
//! # Coupling to the link simulation
//!
//! Staggered per physics substep: [`GearParams::step`] takes the link state at the substep's
//! start (advanced as `q + dt qd` inside the step) and returns `tau_J` to apply to the link over
//! the substep; [`GearboxSet::step_all`] does the seven joints. On the link side this is a
//! semi-implicit (symplectic) coupling: stable for `dt < 2 / sqrt(k / J_link)`
//! (3.5 ms for `k = 1e4`, `J = 0.03`). The fully implicit 1-DOF version is the research bench of
//! `hammer gearbox-demo`, outside the core: the `hammer-gearbox-bench` crate (`gearbox_bench/`).
//!
//! # Signals (as in libfranka's `RobotState`)
//!
//! [`GearState::tau_j`] (`tau_J`), [`GearState::theta`] and [`GearState::dtheta`] (`theta`,
//! `dtheta`, here output-referred), and [`ExtTorqueEstimator`] (`tau_ext_hat_filtered`).

mod config;
mod estimator;
mod params;
mod step;

pub use config::{DEFAULT_TOML, GearboxConfig, GearboxSet, JointEntry, N_JOINTS};
pub use estimator::{DEFAULT_CUTOFF_HZ, ExtTorqueEstimator};
pub use params::{GEARBOX_FILE, GearParams, Transmission};
pub use step::{GearState, solve_mesh};
