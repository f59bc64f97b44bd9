//! `Measure` (coupled runs with `flow.trajectories`, once per flow step): the chosen grains'
//! unwrapped x, y, z and velocity, every `every` flow steps.

use super::components::{GrainIndex, Position, Velocity};
use super::resources::{Clock, ControlPlane, CouplingClock, TrajectoryRecord};
use bevy_ecs::prelude::*;

/// `Measure`: the chosen grains' positions and velocities every `every` flow steps.
pub fn record_trajectories(
    clock: Res<Clock>,
    coupling: Res<CouplingClock>,
    plane: Res<ControlPlane>,
    mut record: ResMut<TrajectoryRecord>,
    grains: Query<(&GrainIndex, &Position, &Velocity)>,
) {
    if !coupling.flow_steps.is_multiple_of(record.every) {
        return;
    }
    let record = &mut *record;
    let first = record.samples.len();
    record.samples.resize(first + record.slots.len(), [0.0; 6]);
    for (slot, x, v) in grains.iter() {
        let k = slot.0 as usize;
        if let Some(j) = record.slots.iter().position(|&s| s == k) {
            record.samples[first + j] = [plane.unwrapped[k], x.0.y, x.0.z, v.0.x, v.0.y, v.0.z];
        }
    }
    record.times.push(clock.time);
}
