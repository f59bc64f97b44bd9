//! One DEM step done.

use super::resources::Clock;
use bevy_ecs::prelude::*;

pub fn advance_clock(mut clock: ResMut<Clock>) {
    clock.step += 1;
    // Time from the step count, so that it does not drift by accumulated round-off.
    clock.time = clock.step as f64 * clock.dem_step;
}
