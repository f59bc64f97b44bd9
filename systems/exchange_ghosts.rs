//! `Neighbours`, after `gather_grains`, in a run split over ranks (`SplitGrains`): the step's
//! largest displacement over every rank (the lists rebuild on every rank at once), then either
//! the ghosts' state from their owners or, when the lists will be rebuilt, every grain's state
//! and contact histories from its owner, so that every rank rebuilds the same lists from the
//! same state (`grain_split`). With quiescence each ghost's sleep travels with it.

use super::components::*;
use super::gather_grains::{predicted, prediction_time};
use super::resources::{Clock, ContactState, DemParameters, QuiescenceState, SplitGrains, StepDisplacement};
use super::sync_split_grains::sync_grains;
use bevy_ecs::prelude::*;

/// `Neighbours`: the ghosts' state, or every grain's before a rebuild.
pub fn exchange_ghosts(world: &mut World) {
    let Some(ranks) = world.get_resource::<SplitGrains>().map(|s| s.0.ranks) else { return };
    let mut displacement = world.resource_mut::<StepDisplacement>();
    // Displacements are never negative, so their bits order as they do.
    displacement.0 = f64::from_bits(ranks.max(displacement.0.to_bits()));
    let largest = displacement.0;
    let quiet = world.contains_resource::<QuiescenceState>();
    if !world.resource::<ContactState>().lists.rebuilds_after(largest) {
        world.resource_scope(|world, mut split: Mut<SplitGrains>| {
            if quiet {
                // The owner's sleep after the last substep, for the ranks that ghost the grain.
                sleep_into(world, &mut split.0.flags);
            }
            let mut state = world.resource_mut::<ContactState>();
            let state = &mut *state;
            split.0.ghost_exchange(&mut state.positions, &mut state.velocities, &mut state.angular_velocities);
        });
        return;
    }
    sync_grains(world, true);
    if quiet {
        // Every grain's sleep is every rank's now, the new ghosts' among them.
        world.resource_scope(|world, mut split: Mut<SplitGrains>| sleep_into(world, &mut split.0.flags));
    }
    let half = prediction_time(world.resource::<DemParameters>(), world.resource::<Clock>());
    world.resource_scope(|world, mut state: Mut<ContactState>| {
        let mut grains = world.query::<(&GrainIndex, &Position, &Velocity, &AngularVelocity, &Force, &Torque, &Mass)>();
        for (i, x, v, w, f, t, m) in grains.iter(world) {
            let i = i.0 as usize;
            state.positions[i] = x.0;
            (state.velocities[i], state.angular_velocities[i]) = predicted(half, v, w, f, t, m);
        }
    });
}

/// Each grain's sleep as the ghost exchange's flag (1 asleep, 0 awake), by slot.
fn sleep_into(world: &mut World, flags: &mut [f64]) {
    for (i, q) in world.query::<(&GrainIndex, &Quiescent)>().iter(world) {
        flags[i.0 as usize] = q.asleep as u8 as f64;
    }
}
