//! A uniform force per unit mass on every grain, F = m a (scene: `BodyAcceleration((ax, ay, az))`).

use super::{FluidNeeds, ForceDefinition, ForcePhase};
use crate::scene::ForceSpec;
use crate::systems::components::{quiescent_rows, Force, Mass, Quiescent};
use crate::systems::resources::ActiveRows;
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
pub fn apply_body_acceleration(
    acceleration: Res<BodyAcceleration>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Force, &Mass, Option<&Quiescent>)>,
) {
    let a = acceleration.0;
    for (mut f, m, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let f = f.bypass_change_detection();
        if let Some(rows) = ActiveRows::of(&active, m.len()) {
            rows.iter().for_each(|&p| f[p as usize].0 += m[p as usize].mass * a);
            continue;
        }
        let idle = quiescent_rows(quiescent, m.len(), |q| q.idle);
        f.par_iter_mut().zip(m.par_iter().zip(idle)).with_min_len(1024).for_each(|(f, (m, idle))| {
            if !idle {
                f.0 += m.mass * a;
            }
        });
    }
}
