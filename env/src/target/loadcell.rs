//! The load cell as a [`Target`]: the plate on its spring-damper along the normal, its free
//! velocity and apparent mass over a step ([`ContactGeometry::plate_free`]), the speculative
//! impulse that closes the step with a non-negative gap, and the plate's exact flow otherwise.

use nalgebra::Vector3;

use super::Target;
use crate::reduced::{ContactGeometry, PlateFlow};

/// The plate's flows precomputed by step length: the simulator uses a handful of fixed steps.
pub const FLOWS: usize = 4;

/// The load cell and its plate's state.
#[derive(Clone, Copy, Debug)]
pub struct LoadCellTarget {
    /// The constant geometry and spring.
    pub geometry: ContactGeometry,
    /// Plate coordinate along the normal (m; `x_rest` at rest).
    pub x: f64,
    /// Plate velocity along the normal (m/s).
    pub v: f64,
    flows: [(f64, PlateFlow); FLOWS],
}

impl LoadCellTarget {
    /// The plate at rest, its flows for up to [`FLOWS`] step lengths `steps` (s) precomputed
    /// (others are computed when used).
    pub fn new(geometry: ContactGeometry, steps: &[f64]) -> Self {
        let mut flows = [(f64::NAN, geometry.flow(0.0)); FLOWS];
        for (slot, &dt) in flows.iter_mut().zip(steps) {
            *slot = (dt, geometry.flow(dt));
        }
        Self {
            x: geometry.x_rest,
            v: 0.0,
            geometry,
            flows,
        }
    }

    /// The flow over `dt`: precomputed, or computed now.
    fn flow(&self, dt: f64) -> PlateFlow {
        match self.flows.iter().find(|(d, _)| *d == dt) {
            Some((_, f)) => *f,
            None => self.geometry.flow(dt),
        }
    }
}

impl Target for LoadCellTarget {
    fn normal(&self) -> Vector3<f64> {
        self.geometry.normal
    }

    fn gap(&self, crown: &Vector3<f64>) -> f64 {
        self.geometry.gap(crown, self.x)
    }

    /// As `ReducedWorld::step_impulse_held`, expression for expression.
    fn contact(&self, gap: f64, u_arm: f64, w_arm: f64, _tan_theta: f64, dt: f64) -> (f64, Self) {
        let g = self.geometry;
        let flow = self.flow(dt);
        let plate = g.plate_free(self.x, self.v, dt);
        let u_free = u_arm - plate.v;
        let delassus = w_arm + 1.0 / plate.mass;
        let impulse = if gap.is_finite() {
            ((-gap / dt - u_free) / delassus).max(0.0)
        } else {
            0.0
        };
        let mut next = *self;
        (next.x, next.v) = g.plate_end(&flow, (self.x, self.v), plate, impulse, dt);
        (impulse, next)
    }

    fn flight(&mut self, dt: f64) {
        let flow = self.flow(dt);
        let (y, v) = flow.apply(self.x - self.geometry.x_rest, self.v);
        (self.x, self.v) = (y + self.geometry.x_rest, v);
    }

    fn force(&self) -> f64 {
        self.geometry.reading(self.x, self.v)
    }

    fn surface_speed(&self) -> f64 {
        self.v
    }
}
