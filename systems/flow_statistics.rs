//! `FlowMeasure`: the series row when its time comes, and the profile averages after
//! `statistics_from`.

use super::resources::{FlowField, FlowRecord};
use crate::flow::output::FlowSeriesRow;
use crate::flow::solver::ChannelFlow;
use bevy_ecs::prelude::*;

/// `Measure`: the flow's series row when due and its profile sums.
pub fn flow_statistics(flow: Res<FlowField>, mut record: ResMut<FlowRecord>) {
    let solver = &flow.solver;
    if solver.time >= record.statistics_from {
        let record = &mut *record;
        solver.accumulate_profiles(&mut record.profiles.sums);
        if record.profiles.samples == 0 {
            record.profiles.from = solver.time;
        }
        record.profiles.samples += 1;
        record.profiles.to = solver.time;
    }
    if solver.time >= record.next_series {
        let row = flow_series_row(solver, record.started.elapsed().as_secs_f64());
        record.rows.push(row);
        record.next_series += record.series_interval;
    }
}

/// The diagnostics of the solver's current state.
pub fn flow_series_row(solver: &ChannelFlow, wall_seconds: f64) -> FlowSeriesRow {
    let (mean, fluctuations) = solver.kinetic_energy_parts();
    let (friction_velocity, re_tau) = solver.friction();
    FlowSeriesRow {
        step: solver.step,
        time: solver.time,
        dt: solver.last_dt,
        cfl: solver.advection_rate * solver.last_dt,
        bulk_velocity: solver.bulk_velocity(),
        pressure_gradient: solver.pressure_gradient,
        wall_shear: solver.wall_shear(),
        friction_velocity,
        re_tau,
        kinetic_energy: mean + fluctuations,
        fluctuation_energy: fluctuations,
        max_divergence: solver.max_divergence(),
        wall_seconds,
    }
}
