//! `Deposit`: each grain's drag reaction spread onto the flow grid (PAPER.md Eq. 3), summed
//! over the substeps as an impulse. Grains are visited in slot order, one at a time, so the
//! sums have the same bits for any thread count.

use super::components::{DragForce, Position};
use super::resources::{Clock, Feedback, FluidProperties};
use bevy_ecs::prelude::*;

pub fn deposit_feedback(
    clock: Res<Clock>,
    fluid: Res<FluidProperties>,
    mut feedback: ResMut<Feedback>,
    grains: Query<(&Position, &DragForce)>,
) {
    let scale = clock.dem_step / fluid.density;
    let Feedback { grid, fx, fy, fz, .. } = &mut *feedback;
    for (x, f) in grains.iter() {
        grid.deposit(x.0.to_array(), f.0.to_array(), scale, fx, fy, fz);
    }
}
