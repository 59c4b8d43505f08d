//! `hammer_gym._core`: the compiled part of the `hammer_gym` Python package.
//!
//! Thin bindings over `hammer-env`: input checking and numpy conversion ([`convert`]), the one
//! error mapping ([`errors`]), the FR3 model functions ([`fr3`]), the MuJoCo scene and the
//! strike plan ([`mjcf`]), the PD strike ([`simulate`]), the pulse task's single and batched
//! cores ([`pulse`], [`pulse_vec`]), the robot's force loop on N targets ([`force_loop`]), the draws of a task distribution ([`draws`]), the tick task's single and batched cores
//! ([`tick`], [`tick_vec`]), their options dict ([`options`]), the experiments ([`experiment`]), the tuner
//! ([`tune`]) and the calibrator ([`calibrate`]). The public Python API
//! is `hammer_gym` and `hammer_gym.fr3`; the hand-written
//! stubs are `python/hammer_gym/_core.pyi`.
#![warn(missing_docs)]

pub mod calibrate;
pub mod convert;
pub mod draws;
pub mod errors;
pub mod experiment;
pub mod force_loop;
pub mod fr3;
pub mod mjcf;
pub mod options;
pub mod pulse;
pub mod pulse_vec;
pub mod simulate;
pub mod tick;
pub mod tick_vec;
pub mod tune;

use pyo3::prelude::*;

/// The extension module `hammer_gym._core`.
#[pymodule(gil_used = false)]
mod _core {
    #[pymodule_export]
    use crate::calibrate::calibrate;
    #[pymodule_export]
    use crate::draws::DrawsCore;
    #[pymodule_export]
    use crate::experiment::experiment;
    #[pymodule_export]
    use crate::force_loop::PyForceLoop;
    #[pymodule_export]
    use crate::fr3::{
        coriolis, forward_dynamics, forward_kinematics, gravity, inverse_dynamics, jacobian,
        mass_matrix,
    };
    #[pymodule_export]
    use crate::mjcf::{export_mjcf, strike_plan};
    #[pymodule_export]
    use crate::pulse::PulseEnvCore;
    #[pymodule_export]
    use crate::pulse_vec::PulseVecCore;
    #[pymodule_export]
    use crate::simulate::simulate;
    #[pymodule_export]
    use crate::tick::TickEnvCore;
    #[pymodule_export]
    use crate::tick_vec::TickVecCore;
    #[pymodule_export]
    use crate::tune::{TuneObjective, tune};
    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("DOF", hammer_env::model::DOF)?;
        // The tick environments' own keyword arguments (the one list, `hammer_gym.envs`' too).
        m.add(
            "TICK_KEYS",
            pyo3::types::PyTuple::new(m.py(), crate::options::TICK_KEYS)?,
        )?;
        crate::errors::register(m)
    }
}
