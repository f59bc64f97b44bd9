//! Lift (scene force `Lift`): the Saffman–Mei shear lift (`coupling::lift`) from the slip and
//! the fluid vorticity at the grain; its impulse joins the drag's for the feedback on the flow.

use super::{add_hydrodynamic, no_resources, FluidNeeds, ForceDefinition, ForcePhase};
use crate::coupling::lift::{lift_force, vorticity};
use crate::systems::components::{FluidAtParticle, FluidDerivativesAtParticle, Force, HydrodynamicImpulse, Quiescent, Velocity};
use crate::systems::resources::{ActiveRows, Clock, HydrodynamicConstants};
use bevy_ecs::prelude::*;

/// A slot force; needs the velocity gradient; reacts on the flow.
pub const DEFINITION: ForceDefinition = ForceDefinition {
    phase: ForcePhase::Slot,
    fluid: FluidNeeds::Derivatives,
    reacts_on_flow: true,
    system: || apply_lift.into_configs(),
    insert_resources: no_resources,
};

#[allow(clippy::type_complexity)]
/// Adds the Saffman–Mei lift to every grain.
pub fn apply_lift(
    clock: Res<Clock>,
    fluid: Res<HydrodynamicConstants>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Force, &mut HydrodynamicImpulse, &Velocity, &FluidAtParticle, &FluidDerivativesAtParticle, Option<&Quiescent>)>,
) {
    let f = *fluid;
    for (mut force, mut hydro, v, u, d, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let (force, hydro) = (force.bypass_change_detection(), hydro.bypass_change_detection());
        let mut nothing_kept = vec![(); v.len()];
        add_hydrodynamic(force, hydro, &mut nothing_kept, &active, quiescent, clock.dem_step, |k, _, _| {
            lift_force(f.grain_diameter, f.density, f.kinematic_viscosity, u[k].velocity, v[k].0, vorticity(&d[k].gradient))
        });
    }
}
