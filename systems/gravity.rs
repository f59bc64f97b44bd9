//! Gravity with buoyancy: (ρ_p − ρ_f) ∀_p g = m (1 − ρ_f/ρ_p) g (PAPER.md Eq. 4, first term).

use super::components::{Force, Mass};
use super::resources::DemParameters;
use bevy_ecs::prelude::*;

pub fn gravity(parameters: Res<DemParameters>, mut grains: Query<(&mut Force, &Mass)>) {
    let g = parameters.buoyant_gravity;
    for (mut f, m) in &mut grains {
        f.0 += m.mass * g;
    }
}
