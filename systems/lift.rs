//! Lift (scene force `Lift`): the Saffman–Mei shear lift (`coupling::lift`) from the slip and
//! the fluid vorticity at the grain; its impulse joins the drag's for the feedback on the flow.

use super::components::{DragForce, FluidAtParticle, FluidDerivativesAtParticle, Force, Velocity};
use super::resources::{Clock, FluidProperties};
use crate::coupling::lift::{lift_force, vorticity};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

#[allow(clippy::type_complexity)]
pub fn lift(
    clock: Res<Clock>,
    fluid: Res<FluidProperties>,
    mut grains: Query<(&mut Force, &mut DragForce, &Velocity, &FluidAtParticle, &FluidDerivativesAtParticle)>,
) {
    let (f, dt) = (*fluid, clock.dem_step);
    for (mut force, mut hydro, v, u, d) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        force
            .bypass_change_detection()
            .par_iter_mut()
            .zip(hydro.bypass_change_detection().par_iter_mut())
            .zip(v.par_iter().zip(u.par_iter()).zip(d.par_iter()))
            .with_min_len(512)
            .for_each(|((force, hydro), ((v, u), d))| {
                let lift = lift_force(f.diameter, f.density, f.viscosity, u.velocity, v.0, vorticity(&d.gradient));
                hydro.impulse += lift * dt;
                force.0 += lift;
            });
    }
}
