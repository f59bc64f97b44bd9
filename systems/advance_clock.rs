//! One DEM step done.

use super::resources::{Clock, CouplingClock};
use bevy_ecs::prelude::*;

/// One DEM step done: the step count, the time from it, and the substeps left in the flow step.
pub fn advance_clock(mut clock: ResMut<Clock>, coupling: Option<ResMut<CouplingClock>>) {
    clock.step += 1;
    if let Some(mut coupling) = coupling {
        coupling.substeps_left -= 1;
    }
    // Time from the step count, so that it does not drift by accumulated round-off.
    clock.time = clock.step as f64 * clock.dem_step;
}
