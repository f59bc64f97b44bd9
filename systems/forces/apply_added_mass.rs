//! `SolvedForces` (scene force `AddedMass`): the added-mass force, solved against every other
//! force on the grain (`coupling::added_mass`), so it runs after the contacts. Its impulse joins
//! the drag's for the feedback on the flow.

use super::{add_hydrodynamic, no_resources, FluidNeeds, ForceDefinition, ForcePhase};
use crate::coupling::added_mass::{added_mass, added_mass_force};
use crate::systems::components::{FluidDerivativesAtParticle, Force, HydrodynamicImpulse, Mass, Quiescent};
use crate::systems::resources::{ActiveRows, Clock, HydrodynamicConstants};
use bevy_ecs::prelude::*;

/// Solved after the contacts; needs Du/Dt; reacts on the flow.
pub const DEFINITION: ForceDefinition = ForceDefinition {
    phase: ForcePhase::Solved,
    fluid: FluidNeeds::Derivatives,
    reacts_on_flow: true,
    system: || apply_added_mass.into_configs(),
    insert_resources: no_resources,
};

/// Adds the added-mass force, solved against the force on the grain so far.
pub fn apply_added_mass(
    clock: Res<Clock>,
    fluid: Res<HydrodynamicConstants>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Force, &mut HydrodynamicImpulse, &Mass, &FluidDerivativesAtParticle, Option<&Quiescent>)>,
) {
    let added = added_mass(fluid.grain_diameter, fluid.density);
    for (mut force, mut hydro, m, d, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let (force, hydro) = (force.bypass_change_detection(), hydro.bypass_change_detection());
        let mut nothing_kept = vec![(); m.len()];
        add_hydrodynamic(force, hydro, &mut nothing_kept, &active, quiescent, clock.dem_step, |k, _, total| {
            added_mass_force(m[k].mass, added, d[k].acceleration, total)
        });
    }
}
