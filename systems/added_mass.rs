//! `SolvedForces` (scene force `AddedMass`): the added-mass force, solved against every other
//! force on the grain (`coupling::added_mass`), so it runs after the contacts. Its impulse joins
//! the drag's for the feedback on the flow.

use super::components::{DragForce, FluidDerivativesAtParticle, Force, Mass};
use super::resources::{Clock, FluidProperties};
use crate::coupling::added_mass::{added_mass, added_mass_force};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

pub fn added_mass_force_system(
    clock: Res<Clock>,
    fluid: Res<FluidProperties>,
    mut grains: Query<(&mut Force, &mut DragForce, &Mass, &FluidDerivativesAtParticle)>,
) {
    let (added, dt) = (added_mass(fluid.diameter, fluid.density), clock.dem_step);
    for (mut force, mut hydro, m, d) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        force
            .bypass_change_detection()
            .par_iter_mut()
            .zip(hydro.bypass_change_detection().par_iter_mut())
            .zip(m.par_iter().zip(d.par_iter()))
            .with_min_len(512)
            .for_each(|((force, hydro), (m, d))| {
                let extra = added_mass_force(m.mass, added, d.acceleration, force.0);
                hydro.impulse += extra * dt;
                force.0 += extra;
            });
    }
}
