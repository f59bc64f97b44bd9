//! Gravity with buoyancy: (ρ_p − ρ_f) ∀_p g = m (1 − ρ_f/ρ_p) g (PAPER.md Eq. 4, first term).

use super::{no_resources, FluidNeeds, ForceDefinition, ForcePhase};
use crate::systems::components::{Force, Mass};
use crate::systems::resources::DemParameters;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// A slot force; no fluid; no reaction on the flow.
pub const DEFINITION: ForceDefinition = ForceDefinition {
    phase: ForcePhase::Slot,
    fluid: FluidNeeds::None,
    reacts_on_flow: false,
    system: || apply_gravity.into_configs(),
    insert_resources: no_resources,
};

/// Adds the buoyant weight to every grain.
pub fn apply_gravity(parameters: Res<DemParameters>, mut grains: Query<(&mut Force, &Mass)>) {
    let g = parameters.buoyant_gravity;
    for (mut f, m) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        f.bypass_change_detection().par_iter_mut().zip(m.par_iter()).with_min_len(1024).for_each(|(f, m)| f.0 += m.mass * g);
    }
}
