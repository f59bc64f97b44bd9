//! A uniform force per unit mass on every grain, F = m a (scene: `BodyAcceleration((ax, ay, az))`).

use super::{add_mass_times, FluidNeeds, ForceDefinition, ForcePhase};
use crate::scene::ForceSpec;
use crate::systems::components::{Force, Mass, Quiescent};
use crate::systems::resources::ActiveRows;
use bevy_ecs::prelude::*;
use glam::DVec3;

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
pub fn apply_body_acceleration(
    acceleration: Res<BodyAcceleration>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Force, &Mass, Option<&Quiescent>)>,
) {
    let a = acceleration.0;
    for (mut f, m, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        add_mass_times(f.bypass_change_detection(), m, quiescent, &active, a);
    }
}
