//! One blow of a free head on the nail: the 1-DOF reference of the nail's contact (the head a
//! free mass moving along the nail's axis, no gravity), against which the closed forms are
//! checked (`env/tests/nail.rs`) and with which docs/nail.md counts blows.

use super::{NailParams, NailState};

/// What one blow did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Blow {
    /// Permanent set (m).
    pub set: f64,
    /// Head kinetic energy before the blow (J).
    pub energy_in: f64,
    /// Head kinetic energy after it, the rebound (J).
    pub energy_out: f64,
    /// Work of the slider's resistance (J): the penetration work `integral R_f dx`.
    pub penetration_work: f64,
    /// Peak contact force (N).
    pub peak_force: f64,
    /// Contact duration (s).
    pub contact_time: f64,
    /// Rebound speed of the head (m/s, away from the nail).
    pub rebound_speed: f64,
}

/// A head of mass `mass` (kg) arriving at `speed` (m/s) along the nail's axis onto its head,
/// stepped by [`NailState::step`] with steps of `dt` (s) until it leaves (at most 1 s).
pub fn free_head_blow(
    p: &NailParams,
    nail: &mut NailState,
    mass: f64,
    speed: f64,
    dt: f64,
) -> Blow {
    let depth0 = nail.depth;
    // Separation speed (> 0 opening) and gap to the head's unloaded position; the first step
    // starts at contact.
    let (mut u, mut gap) = (-speed, 0.0);
    let mut out = Blow {
        energy_in: 0.5 * mass * speed * speed,
        ..Blow::default()
    };
    let steps = (1.0 / dt).ceil() as usize;
    for _ in 0..steps {
        let step = nail.step(p, gap, u, 1.0 / mass, 0.0, dt);
        u += step.force * dt / mass;
        gap += u * dt + step.slip;
        out.penetration_work += step.slip_work;
        out.peak_force = out.peak_force.max(step.force);
        if step.force > 0.0 {
            out.contact_time += dt;
        } else if u > 0.0 && gap > 0.0 {
            break;
        }
    }
    out.set = nail.depth - depth0;
    out.rebound_speed = u;
    out.energy_out = 0.5 * mass * u * u;
    out
}
