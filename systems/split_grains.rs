//! `Neighbours`, after `update_neighbours`, in a run split over ranks (`SplitGrains`): after each
//! rebuild of the lists, which grains this rank owns and ghosts (`grain_split`), and the rows
//! every per-grain system visits (`ActiveRows`): the owned ones.

use super::components::GrainIndex;
use super::resources::{ActiveRows, ContactState, DemParameters, SplitGrains};
use bevy_ecs::prelude::*;

/// `Neighbours`: the split of the new lists.
pub fn split_grains(
    split: Option<ResMut<SplitGrains>>,
    state: Res<ContactState>,
    parameters: Res<DemParameters>,
    active: Option<ResMut<ActiveRows>>,
    grains: Query<&GrainIndex>,
) {
    let (Some(mut split), Some(mut active)) = (split, active) else { return };
    if split.0.build == state.lists.builds {
        return;
    }
    split.0.assign(&state.positions, parameters.periodic.lx, &state.lists);
    let active = &mut *active;
    active.row_of_slot.resize(state.positions.len(), 0);
    for (row, index) in grains.iter().enumerate() {
        active.row_of_slot[index.0 as usize] = row as u32;
    }
    active.rows.clear();
    active.rows.extend(split.0.owned_slots.iter().map(|&s| active.row_of_slot[s as usize]));
    active.rows.sort_unstable();
    active.table_rows = state.positions.len();
    active.sparse = true;
}
