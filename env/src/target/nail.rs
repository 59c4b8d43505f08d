//! The nail as a [`Target`]: the face on the nail head ([`NailContact`]), the ratcheting slider
//! behind the quake spring ([`NailState::step`]). Its surface is the head's unloaded position;
//! massless, it has no motion of its own between contacts.

use nalgebra::Vector3;

use super::Target;
use crate::nail::{NailContact, NailState, NailStep};

/// The nail and its state in the episode.
#[derive(Clone, Copy, Debug)]
pub struct NailTarget {
    /// The constant geometry and parameters.
    pub contact: NailContact,
    /// The nail's state.
    pub state: NailState,
    /// The last contact step.
    pub last: NailStep,
}

impl NailTarget {
    /// The nail of `contact`, set to its start depth.
    pub fn new(contact: NailContact) -> Self {
        Self {
            state: NailState::new(&contact.params),
            contact,
            last: NailStep::default(),
        }
    }
}

impl Target for NailTarget {
    fn normal(&self) -> Vector3<f64> {
        self.contact.params.axis
    }

    fn gap(&self, crown: &Vector3<f64>) -> f64 {
        self.contact.gap(crown, self.state.depth)
    }

    fn contact(&self, gap: f64, u_arm: f64, w_arm: f64, tan_theta: f64, dt: f64) -> (f64, Self) {
        let mut next = *self;
        next.last = next
            .state
            .step(&self.contact.params, gap, u_arm, w_arm, tan_theta, dt);
        (next.last.force * dt, next)
    }

    fn flight(&mut self, _dt: f64) {
        self.state.release();
        self.last = NailStep::default();
    }

    fn force(&self) -> f64 {
        self.last.force
    }

    fn surface_speed(&self) -> f64 {
        0.0
    }
}
