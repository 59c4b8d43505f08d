//! The joint PD gains of the paper's Table I, `configs/gains.toml`: the controller's `K_p` and
//! `K_d` (Eq. 24 in positioning and M1, Eq. 14 in M2, Eq. 25's return in M3), also the gains of
//! `hammer simulate`'s PD strike.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::{Check, ConfigFile};
use crate::error::Result;
use crate::model::{DOF, JointVec};

/// `configs/gains.toml`: per joint (1..7), the proportional and derivative gains.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Proportional gains `K_p` (N m/rad; Table I: 1000, 1000, 1500, 2500, 750, 700, 600).
    pub kp: [f64; DOF],
    /// Derivative gains `K_d` (N m s/rad; Table I: 50, 50, 50, 60, 30, 25, 8).
    pub kd: [f64; DOF],
}

impl Gains {
    /// `K_p` as a joint vector (N m/rad).
    pub fn kp(&self) -> JointVec {
        JointVec::from_column_slice(&self.kp)
    }

    /// `K_d` as a joint vector (N m s/rad).
    pub fn kd(&self) -> JointVec {
        JointVec::from_column_slice(&self.kd)
    }
}

impl ConfigFile for Gains {
    const FILE: &'static str = "gains.toml";

    /// Every gain finite, `K_p` positive and `K_d` non-negative.
    fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        for (j, (&kp, &kd)) in self.kp.iter().zip(&self.kd).enumerate() {
            c.positive(&format!("kp[{j}]"), kp, "N m/rad")?;
            c.non_negative(&format!("kd[{j}]"), kd, "N m s/rad")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ConfigSource;

    #[test]
    fn the_embedded_gains_are_table_i() {
        let g = Gains::load(&ConfigSource::embedded()).unwrap();
        assert_eq!(g.kp, [1000.0, 1000.0, 1500.0, 2500.0, 750.0, 700.0, 600.0]);
        assert_eq!(g.kd, [50.0, 50.0, 50.0, 60.0, 30.0, 25.0, 8.0]);
    }

    #[test]
    fn a_negative_gain_is_refused_with_file_and_key() {
        let text = "kp = [1000.0, -1.0, 1500.0, 2500.0, 750.0, 700.0, 600.0]\n\
                    kd = [50.0, 50.0, 50.0, 60.0, 30.0, 25.0, 8.0]\n";
        let s = ConfigSource::embedded().with_text("gains.toml", text.into());
        let e = Gains::load(&s).unwrap_err().to_string();
        assert!(e.contains("gains.toml") && e.contains("kp[1]"), "{e}");
    }
}
