//! The physics behind the ticks (the reduced rigid or gripped world, or rapier with its
//! free-flight path), how it is built for a configuration, and its head-plate probe.

use std::sync::Arc;

use super::{Sim, SimConfig};
use crate::error::Result;
use crate::hammer::MountKind;
use crate::model::{JointVec, Kinematics, RobotModel};
use crate::reduced::{
    ContactGeometry, GripModel, GripWorld, PlateFlow, ReducedDynamics, ReducedWorld,
};
use crate::sim_params::{Integrator, Stepping};
use crate::world::{ContactProbe, World};

/// Flight steps per coarse step of world `W` while an impact rings: `stepping.ring_substeps`,
/// but never fewer than its own flight integrator's.
pub(super) fn ring_substeps<W: ReducedDynamics>(stepping: &Stepping) -> u32 {
    stepping.ring_substeps.max(W::FLIGHT_SUBSTEPS)
}

/// The physics behind the ticks. (One per simulator, built at reset and never moved in the hot
/// path, so the reduced world's few hundred bytes stay inline.)
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
pub(super) enum Physics {
    /// The rapier world. `flight` holds the arm's (q, qd) while the free-flight path integrates
    /// it (RK4 on the model, rigid mount, plate at rest); `None` while rapier does.
    Rapier {
        world: Box<World>,
        flight: Option<(JointVec, JointVec)>,
        /// The torque sensors are rapier's implicit joint springs ([`World::step_sensed`]; a
        /// compliant mount), not explicit torques.
        implicit_sensors: bool,
    },
    /// The rigid-mount world in reduced coordinates ([`crate::reduced`]), with the plate's
    /// flows for the coarse (flight), contact, fine and ringing-flight steps.
    Reduced {
        state: ReducedWorld,
        geometry: ContactGeometry,
        flows: [PlateFlow; 4],
    },
    /// The gripped hammer in reduced coordinates ([`crate::reduced::GripWorld`]): the arm plus the
    /// grip angle, with the plate's flows.
    Grip {
        state: GripWorld,
        model: Arc<GripModel>,
        geometry: ContactGeometry,
        flows: [PlateFlow; 4],
    },
}

impl Sim {
    /// The physics for `cfg` at (`q`, `qd`), plate at rest: the reduced world (rigid or gripped
    /// hammer) unless `sim.toml` asks for rapier.
    pub(super) fn build_physics(
        cfg: &SimConfig,
        loaded: &RobotModel,
        q: &JointVec,
        qd: &JointVec,
    ) -> Result<Physics> {
        let rigid = cfg.hammer.mount.kind == MountKind::Rigid;
        if cfg.sim.stepping.integrator == Integrator::Reduced {
            let geometry = ContactGeometry::new(&cfg.hammer, &cfg.loadcell, &loaded.gravity);
            let s = &cfg.sim.stepping;
            let flows = |flight: u32, ring: u32| {
                [
                    s.coarse_dt / f64::from(flight),
                    s.contact_dt,
                    s.fine_dt,
                    s.coarse_dt / f64::from(ring),
                ]
                .map(|dt| geometry.flow(dt))
            };
            if rigid {
                return Ok(Physics::Reduced {
                    state: ReducedWorld::new(&geometry, q, qd),
                    flows: flows(ReducedWorld::FLIGHT_SUBSTEPS, ReducedWorld::FLIGHT_SUBSTEPS),
                    geometry,
                });
            }
            let model = Arc::new(GripModel {
                flight_scheme: s.grip_flight,
                ..GripModel::new(&cfg.robot, &cfg.hammer, &cfg.transmissions())
            });
            return Ok(Physics::Grip {
                state: GripWorld::new(&model, &geometry, q, qd),
                model,
                flows: flows(GripWorld::FLIGHT_SUBSTEPS, ring_substeps::<GripWorld>(s)),
                geometry,
            });
        }
        let mut world = World::new(&cfg.robot, Some(&cfg.hammer), Some(&cfg.loadcell))?;
        let implicit_sensors = !rigid;
        if implicit_sensors {
            // With the grip, link 7 alone rings between its sensor spring and the grip far above
            // any explicit step: the sensors are implicit, as in the reduced grip world.
            let (k, d) = cfg.transmissions().sensor_springs();
            world.set_sensor_springs(&k, &d);
        }
        world.set_arm_state(q, qd);
        Ok(Physics::Rapier {
            world: Box::new(world),
            flight: None,
            implicit_sensors,
        })
    }

    /// The head-plate probe: from the reduced world; from the rapier world or, in its free
    /// flight, from the analytic kinematics of the rigidly mounted hammer.
    pub(super) fn probe(&self) -> Option<ContactProbe> {
        match &self.physics {
            Physics::Reduced {
                state, geometry, ..
            } => Some(state.probe(&self.loaded, geometry)),
            Physics::Grip {
                state,
                model,
                geometry,
                ..
            } => Some(state.probe(model, geometry)),
            Physics::Rapier { world, flight, .. } => match flight {
                None => world.contact_probe(),
                Some((q, qd)) => {
                    let k = Kinematics::new(&self.loaded, q);
                    let crown = k
                        .flange
                        .transform_point(&self.cfg.hammer.crown_center().into())
                        .coords;
                    let lowest =
                        crown - world.loadcell_normal()? * self.cfg.hammer.head.face_crown_radius;
                    let v = k.point_jacobian(&lowest).fixed_rows::<3>(0) * qd;
                    world.probe_point(&crown, &v)
                }
            },
        }
    }
}
