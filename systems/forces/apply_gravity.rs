//! Gravity with buoyancy: (ρ_p − ρ_f) ∀_p g = m (1 − ρ_f/ρ_p) g (PAPER.md Eq. 4, first term).

use super::{no_resources, FluidNeeds, ForceDefinition, ForcePhase};
use crate::systems::components::{quiescent_rows, Force, Mass, Quiescent};
use crate::systems::resources::{ActiveRows, DemParameters};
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
pub fn apply_gravity(
    parameters: Res<DemParameters>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Force, &Mass, Option<&Quiescent>)>,
) {
    let g = parameters.buoyant_gravity;
    for (mut f, m, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let f = f.bypass_change_detection();
        if let Some(rows) = ActiveRows::of(&active, m.len()) {
            rows.iter().for_each(|&p| f[p as usize].0 += m[p as usize].mass * g);
            continue;
        }
        let idle = quiescent_rows(quiescent, m.len(), |q| q.idle);
        f.par_iter_mut().zip(m.par_iter().zip(idle)).with_min_len(1024).for_each(|(f, (m, idle))| {
            if !idle {
                f.0 += m.mass * g;
            }
        });
    }
}
