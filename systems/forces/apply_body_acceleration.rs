//! A uniform force per unit mass on every grain, F = m a (scene: `BodyAcceleration((ax, ay, az))`).

use super::{FluidNeeds, ForceDefinition, ForcePhase};
use crate::scene::ForceSpec;
use crate::systems::components::{Force, Mass};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// A slot force; no fluid; no reaction on the flow.
pub const DEFINITION: ForceDefinition = ForceDefinition {
    phase: ForcePhase::Slot,
    fluid: FluidNeeds::None,
    reacts_on_flow: false,
    system: || apply_body_acceleration.into_configs(),
    insert_resources,
};

/// The acceleration of `ForceSpec::BodyAcceleration`.
#[derive(Resource, Clone, Copy, Debug)]
pub struct BodyAcceleration(pub DVec3);

fn insert_resources(force: &ForceSpec, world: &mut World) {
    if let ForceSpec::BodyAcceleration(a) = force {
        world.insert_resource(BodyAcceleration(DVec3::new(a.0, a.1, a.2)));
    }
}

/// Adds m a to every grain.
pub fn apply_body_acceleration(acceleration: Res<BodyAcceleration>, mut grains: Query<(&mut Force, &Mass)>) {
    let a = acceleration.0;
    for (mut f, m) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        f.bypass_change_detection().par_iter_mut().zip(m.par_iter()).with_min_len(1024).for_each(|(f, m)| f.0 += m.mass * a);
    }
}
