//! `Measure` (coupled runs, once per flow step, from `flow.statistics_from` on): every grain's
//! velocity and unwrapped x into the online transport statistics (ANALYSIS.md §3, §4, §6), in
//! slot order.

use super::components::{GrainId, GrainIndex, Velocity};
use super::resources::{Clock, ControlPlane, TransportStatistics};
use bevy_ecs::prelude::*;

/// `Measure`: every grain's sample into the online statistics.
pub fn online_statistics(
    clock: Res<Clock>,
    plane: Res<ControlPlane>,
    mut statistics: ResMut<TransportStatistics>,
    grains: Query<(&GrainIndex, &GrainId, &Velocity)>,
) {
    if clock.time < statistics.from {
        return;
    }
    let s = &mut statistics.statistics;
    for (slot, id, v) in grains.iter() {
        let k = slot.0 as usize;
        s.sample(k, id.0, clock.time, v.0.to_array(), plane.unwrapped[k]);
    }
    s.end_sample(clock.time);
}
