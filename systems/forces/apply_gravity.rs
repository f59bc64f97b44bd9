//! Gravity with buoyancy: (ρ_p − ρ_f) ∀_p g = m (1 − ρ_f/ρ_p) g (PAPER.md Eq. 4, first term).

use super::{add_mass_times, no_resources, FluidNeeds, ForceDefinition, ForcePhase};
use crate::systems::components::{Force, Mass, Quiescent};
use crate::systems::resources::{ActiveRows, DemParameters};
use bevy_ecs::prelude::*;

/// A slot force; no fluid; no reaction on the flow.
pub const DEFINITION: ForceDefinition = ForceDefinition {
    phase: ForcePhase::Slot,
    fluid: FluidNeeds::None,
    reacts_on_flow: false,
    system: || apply_gravity.into_configs(),
    insert_resources: no_resources,
};

/// Adds the buoyant weight to every grain.
pub fn apply_gravity(
    parameters: Res<DemParameters>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Force, &Mass, Option<&Quiescent>)>,
) {
    let g = parameters.buoyant_gravity;
    for (mut f, m, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        add_mass_times(f.bypass_change_detection(), m, quiescent, &active, g);
    }
}
