//! `Deposit` (at the end of each flow step): each grain's hydrodynamic impulse over the
//! substeps, reversed, spread onto the flow grid around the grain (PAPER.md Eq. 3) and zeroed.
//! Spreading the summed impulse once from the grain's final position rather than at every
//! substep keeps the exchange of momentum exact (the weights sum to one) and moves it by at
//! most the grain's displacement in one flow step. Grains are visited in slot order, one at a
//! time, so the sums have the same bits for any thread count.

use super::components::{HydrodynamicImpulse, Position};
use super::resources::{Feedback, HydrodynamicConstants};
use bevy_ecs::prelude::*;

/// `Deposit`: the grains' hydrodynamic impulses onto the flow grid, in slot order.
pub fn deposit_feedback(
    fluid: Res<HydrodynamicConstants>,
    mut feedback: ResMut<Feedback>,
    mut grains: Query<(&Position, &mut HydrodynamicImpulse)>,
) {
    let scale = 1.0 / fluid.density;
    let Feedback { grid, fx, fy, fz, .. } = &mut *feedback;
    for (x, mut hydro) in grains.iter_mut() {
        grid.deposit(x.0.to_array(), hydro.impulse.to_array(), scale, fx, fy, fz);
        hydro.impulse = glam::DVec3::ZERO;
    }
}
