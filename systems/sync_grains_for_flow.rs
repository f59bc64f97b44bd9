//! `Deposit`, first, in a coupled run split over ranks (`SplitGrains`): at the end of each flow
//! step, every grain's state and hydrodynamic impulse from the rank that owns it, so that every
//! rank spreads every grain's impulse onto the whole feedback grid in slot order (the sums of
//! one rank, and the same body force on every rank's share of the flow) and counts the control
//! plane, samples the statistics and records the trajectories as one rank does.

use super::resources::SplitGrains;
use super::sync_split_grains::sync_grains;
use bevy_ecs::prelude::*;

/// `Deposit`, first: the grains' state from their owners.
pub fn sync_grains_for_flow(world: &mut World) {
    if world.contains_resource::<SplitGrains>() {
        sync_grains(world, false);
    }
}
