//! Drag (PAPER.md Eqs. 4–5): F += ½ ρ_f C_D A |u_f − v_p| (u_f − v_p), u_f from `FluidAtParticle`;
//! its impulse is summed for the feedback on the flow.

use super::{add_hydrodynamic, no_resources, FluidNeeds, ForceDefinition, ForcePhase};
use crate::coupling::drag::drag_force;
use crate::systems::components::{FluidAtParticle, Force, HydrodynamicImpulse, Velocity};
use crate::systems::resources::{Clock, HydrodynamicConstants};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// A slot force; needs the fluid velocity; reacts on the flow.
pub const DEFINITION: ForceDefinition = ForceDefinition {
    phase: ForcePhase::Slot,
    fluid: FluidNeeds::Velocity,
    reacts_on_flow: true,
    system: || apply_drag.into_configs(),
    insert_resources: no_resources,
};

/// Adds the drag of Eqs. 4–5 to every grain.
pub fn apply_drag(
    clock: Res<Clock>,
    fluid: Res<HydrodynamicConstants>,
    mut grains: Query<(&mut Force, &mut HydrodynamicImpulse, &Velocity, &FluidAtParticle)>,
) {
    let f = *fluid;
    for (mut force, mut hydro, v, u) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let inputs = v.par_iter().zip(u.par_iter());
        add_hydrodynamic(force.bypass_change_detection(), hydro.bypass_change_detection(), clock.dem_step, inputs, |(v, u), _| {
            drag_force(f.grain_diameter, f.density, f.kinematic_viscosity, u.velocity, v.0)
        });
    }
}
