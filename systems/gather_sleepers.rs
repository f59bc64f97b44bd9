//! Copy which grains sleep into the slot array the contact pass reads (scenes with
//! `contact.quiescence`).

use super::components::{GrainIndex, Quiescent};
use super::resources::QuiescenceState;
use bevy_ecs::prelude::*;

/// `Neighbours`: `Quiescent::asleep` into `QuiescenceState::asleep` by slot, and the count.
pub fn gather_sleepers(mut state: ResMut<QuiescenceState>, grains: Query<(&GrainIndex, &Quiescent)>) {
    let state = &mut *state;
    let mut count = 0;
    for (index, quiescent) in grains.contiguous_iter().expect("grain components are table-stored") {
        for (i, q) in index.iter().zip(quiescent) {
            state.asleep[i.0 as usize] = q.asleep;
            count += q.asleep as u64;
        }
    }
    state.count = count;
}
