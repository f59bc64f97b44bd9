//! Write a particle snapshot to the run file every `Output::snapshot_every` steps.

use super::components::*;
use super::resources::{Clock, Output};
use bevy_ecs::prelude::*;

/// `Record`: a snapshot at the scene's interval.
pub fn write_snapshots(clock: Res<Clock>, mut output: ResMut<Output>, grains: Query<(&GrainId, &Position, &Velocity, &AngularVelocity)>) {
    if output.snapshot_every == 0 || !clock.step.is_multiple_of(output.snapshot_every) {
        return;
    }
    write_snapshot_now(&clock, &mut output, &grains);
}

/// Gather the current state in scene order (by `GrainId`) and write it.
pub fn write_snapshot_now(clock: &Clock, output: &mut Output, grains: &Query<(&GrainId, &Position, &Velocity, &AngularVelocity)>) {
    let output = &mut *output;
    let Some(file) = output.file.as_mut() else {
        return;
    };
    for (index, x, v, w) in grains {
        let i = index.0 as usize;
        output.positions[i] = x.0;
        output.velocities[i] = v.0;
        output.angular_velocities[i] = w.0;
    }
    match file.write_snapshot(clock.step, clock.time, &output.positions, &output.velocities, &output.angular_velocities) {
        Ok(()) => output.records_due = true,
        Err(e) => output.error = Some(e.to_string()),
    }
}
