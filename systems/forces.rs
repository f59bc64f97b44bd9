//! The force registry: which systems a scene's `forces` list adds, in which order.
//!
//! Every force adds into `Force`/`Torque`; to keep the sum independent of scheduling, each
//! listed force runs in its own `ForceSlot(k)`, and the slots are chained in scene order.
//!
//! To add a force: write `systems/<name>.rs` with one system that adds to `Force` (and
//! `Torque`), add a variant to `ForceSpec` in `src/scene.rs`, add one arm to each function
//! below (its systems, and the resources it reads), and add a test with an analytic answer.
//! The README walks through `BodyAcceleration` as the example.

use super::body_acceleration::{body_acceleration, BodyAcceleration};
use super::gravity::gravity;
use crate::scene::ForceSpec;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleConfigs;
use bevy_ecs::system::ScheduleSystem;
use glam::DVec3;

/// The systems that apply one force.
pub fn systems_for(force: ForceSpec) -> ScheduleConfigs<ScheduleSystem> {
    match force {
        ForceSpec::Gravity => gravity.into_configs(),
        ForceSpec::BodyAcceleration(_) => body_acceleration.into_configs(),
        ForceSpec::Drag => super::drag::drag.into_configs(),
        ForceSpec::Lift => super::lift::lift.into_configs(),
        // Scheduled in `DemSet::SolvedForces`, after the contacts: it needs every other force.
        ForceSpec::AddedMass => super::added_mass::added_mass_force_system.into_configs(),
    }
}

/// Insert the resources a force reads.
pub fn insert_resources(force: ForceSpec, world: &mut World) {
    match force {
        ForceSpec::Gravity => {}
        ForceSpec::BodyAcceleration(a) => world.insert_resource(BodyAcceleration(DVec3::new(a.0, a.1, a.2))),
        // FluidProperties come with the flow (the scene check makes fluid forces need one).
        ForceSpec::Drag | ForceSpec::Lift | ForceSpec::AddedMass => {}
    }
}
