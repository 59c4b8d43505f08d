//! The load cell as a [`Target`]: the plate on its spring-damper along the normal, its free
//! velocity and apparent mass over a step ([`ContactGeometry::plate_free`]), the speculative
//! impulse that closes the step with a non-negative gap, and the plate's exact flow otherwise.

use nalgebra::Vector3;

use super::Target;
use crate::reduced::{ContactGeometry, PlateFlow};

/// The plate's flows cached by step length: the simulator uses a handful of fixed steps.
const FLOWS: usize = 4;

/// The load cell and its plate's state.
#[derive(Clone, Debug)]
pub struct LoadCellTarget {
    /// The constant geometry and spring.
    pub geometry: ContactGeometry,
    /// Plate coordinate along the normal (m; `x_rest` at rest).
    pub x: f64,
    /// Plate velocity along the normal (m/s).
    pub v: f64,
    flows: Vec<(f64, PlateFlow)>,
}

impl LoadCellTarget {
    /// The plate at rest, its flows for the step lengths `steps` (s) precomputed.
    pub fn new(geometry: ContactGeometry, steps: &[f64]) -> Self {
        let flows = steps.iter().map(|&dt| (dt, geometry.flow(dt))).collect();
        Self {
            x: geometry.x_rest,
            v: 0.0,
            geometry,
            flows,
        }
    }

    /// The flow over `dt`: cached, or computed (and cached while there is room).
    fn flow(&mut self, dt: f64) -> PlateFlow {
        if let Some((_, f)) = self.flows.iter().find(|(d, _)| *d == dt) {
            return *f;
        }
        let f = self.geometry.flow(dt);
        if self.flows.len() < FLOWS {
            self.flows.push((dt, f));
        }
        f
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
    fn contact(&mut self, gap: f64, u_arm: f64, w_arm: f64, _tan_theta: f64, dt: f64) -> f64 {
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
        (self.x, self.v) = g.plate_end(&flow, (self.x, self.v), plate, impulse, dt);
        impulse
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
