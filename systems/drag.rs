//! Drag (PAPER.md Eqs. 4–5): F += ½ ρ_f C_D A |u_f − v_p| (u_f − v_p), u_f from `FluidAtParticle`;
//! its impulse is summed for the feedback on the flow.

use super::components::{DragForce, FluidAtParticle, Force, Velocity};
use super::resources::{Clock, FluidProperties};
use crate::coupling::drag::drag_force;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

pub fn drag(clock: Res<Clock>, fluid: Res<FluidProperties>, mut grains: Query<(&mut Force, &mut DragForce, &Velocity, &FluidAtParticle)>) {
    let (f, dt) = (*fluid, clock.dem_step);
    for (mut force, mut drag, v, u) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        force
            .bypass_change_detection()
            .par_iter_mut()
            .zip(drag.bypass_change_detection().par_iter_mut())
            .zip(v.par_iter().zip(u.par_iter()))
            .with_min_len(512)
            .for_each(|((force, drag), (v, u))| {
                drag.force = drag_force(f.diameter, f.density, f.viscosity, u.velocity, v.0);
                drag.impulse += drag.force * dt;
                force.0 += drag.force;
            });
    }
}
