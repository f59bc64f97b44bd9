//! Rebuild the Verlet lists when a grain may have moved more than half the skin.

use super::resources::{Clock, ContactState, DemParameters, Health, RunFailure, StepDisplacement};
use bevy_ecs::prelude::*;

/// `Neighbours`: rebuild the Verlet lists when the drift bound says so.
pub fn update_neighbours(
    mut state: ResMut<ContactState>,
    parameters: Res<DemParameters>,
    clock: Res<Clock>,
    mut health: ResMut<Health>,
    mut displacement: ResMut<StepDisplacement>,
) {
    let state = &mut *state;
    state.lists.note_step(std::mem::take(&mut displacement.0));
    if !state.lists.needs_rebuild() {
        return;
    }
    if let Err(o) = state.lists.rebuild(&state.positions, &state.radii, &parameters.periodic, &state.bed) {
        health.report(RunFailure {
            step: if state.primed { clock.step + 1 } else { 0 },
            time: if state.primed { clock.time + clock.dem_step } else { 0.0 },
            grain: state.ids[o.grain],
            entity: "-".into(),
            what: format!(
                "{} {} within reach, room for {}: grains are piling into each other (runaway overlap)",
                o.count,
                if o.bed { "bed hemispheres" } else { "grains" },
                o.capacity
            ),
        });
    }
}
