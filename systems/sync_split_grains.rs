//! `Record`, first, in a run split over ranks (`SplitGrains`): before a series row or a snapshot,
//! every grain's state from the rank that owns it, so that the row's sums (in grain order) and
//! the snapshot are those of one rank. `sync_grains` also serves a list rebuild and a checkpoint.

use super::components::*;
use super::resources::{Clock, ContactState, Output, Series, SplitGrains};
use bevy_ecs::prelude::*;
use glam::DVec3;

/// Values per grain: position, velocity, angular velocity, force, torque.
const STATE_VALUES: usize = 15;

/// `Record`: the grains' state from their owners when a row or a snapshot is due.
pub fn sync_split_grains(world: &mut World) {
    if !world.contains_resource::<SplitGrains>() {
        return;
    }
    let step = world.resource::<Clock>().step;
    let row_due = step.is_multiple_of(world.resource::<Series>().every_steps);
    let snapshot_due = world.get_resource::<Output>().is_some_and(|o| o.snapshot_every != 0 && step.is_multiple_of(o.snapshot_every));
    if row_due || snapshot_due {
        sync_grains(world, false);
    }
}

/// Every grain's position, velocity, angular velocity, force and torque (and, with
/// `histories`, every contact history) from the rank that owns it to every rank; nothing
/// without a split. Every rank must call it at the same step.
pub fn sync_grains(world: &mut World, histories: bool) {
    let Some(mut split) = world.remove_resource::<SplitGrains>() else { return };
    let n = split.0.owner.len();
    let mut values = vec![0.0; STATE_VALUES * n];
    let mut grains = world.query::<(&GrainIndex, &Position, &Velocity, &AngularVelocity, &Force, &Torque)>();
    for (i, x, v, w, f, t) in grains.iter(world) {
        let i = i.0 as usize;
        for (k, vector) in [x.0, v.0, w.0, f.0, t.0].iter().enumerate() {
            values[STATE_VALUES * i + 3 * k..STATE_VALUES * i + 3 * k + 3].copy_from_slice(&vector.to_array());
        }
    }
    split.0.sync_per_grain(&mut values, STATE_VALUES);
    let mut grains = world.query::<(&GrainIndex, &mut Position, &mut Velocity, &mut AngularVelocity, &mut Force, &mut Torque)>();
    for (i, mut x, mut v, mut w, mut f, mut t) in grains.iter_mut(world) {
        let at = |k: usize| DVec3::from_slice(&values[STATE_VALUES * i.0 as usize + 3 * k..][..3]);
        (x.0, v.0, w.0, f.0, t.0) = (at(0), at(1), at(2), at(3), at(4));
    }
    if histories {
        split.0.sync_histories(&mut world.resource_mut::<ContactState>().lists);
    }
    world.insert_resource(split);
}
