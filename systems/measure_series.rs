//! Append a row to the time series every `Series::every_steps` steps: kinetic energy,
//! contacts, the largest overlap and the wall-clock cost.

use super::components::*;
use super::resources::{Clock, ContactState, QuiescenceState, Series};
use crate::output::SeriesRow;
use bevy_ecs::prelude::*;

/// `Record`: a series row every `Series::every_steps` steps.
pub fn measure_series(
    clock: Res<Clock>,
    state: Res<ContactState>,
    mut series: ResMut<Series>,
    quiescence: Option<Res<QuiescenceState>>,
    grains: Query<(&GrainIndex, &Velocity, &AngularVelocity, &Mass)>,
) {
    if !clock.step.is_multiple_of(series.every_steps) {
        return;
    }
    let row = series_row(&clock, &state, &mut series, &grains, quiescence.map_or(0, |q| q.count));
    series.rows.push(row);
}

/// The row for the current state; also used for the initial and the final row. `quiescent`:
/// the grains asleep at the step's start.
pub fn series_row(
    clock: &Clock,
    state: &ContactState,
    series: &mut Series,
    grains: &Query<(&GrainIndex, &Velocity, &AngularVelocity, &Mass)>,
    quiescent: u64,
) -> SeriesRow {
    // Sum in grain-index order so the total does not depend on query order.
    for (index, v, w, m) in grains {
        series.energy[index.0 as usize] = 0.5 * m.mass * v.0.length_squared() + 0.5 * m.inertia * w.0.length_squared();
    }
    SeriesRow {
        step: clock.step,
        time: clock.time,
        kinetic_energy: series.energy.iter().sum(),
        contacts: state.stats.contacts,
        max_overlap_ratio: 0.5 * state.stats.max_overlap_ratio,
        wall_seconds: series.started.elapsed().as_secs_f64(),
        neighbour_builds: state.lists.builds,
        quiescent,
    }
}
