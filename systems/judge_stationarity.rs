//! `Measure`, last (coupled scenes with `time.until_stationary`): at the first flow step of each
//! `every` seconds of simulated time, the stationarity rule of `analyze online` on the run's own
//! record (activity and control-plane crossings per flow step from `flow.statistics_from` on,
//! and the flow's series rows, as the run file holds them). Once the earliest stationary start
//! lies `span` or more before the judgement, the run ends.

use super::resources::{ControlPlane, FlowField, FlowRecord, StationaryEnd, TransportStatistics};
use crate::analysis::stationarity::{stationarity, FlowSeries, StationarityRule};
use bevy_ecs::prelude::*;

/// `Measure`: judge the record when a multiple of `every` has just been passed.
pub fn judge_stationarity(
    statistics: Res<TransportStatistics>,
    plane: Res<ControlPlane>,
    (field, flow): (Res<FlowField>, Res<FlowRecord>),
    mut end: ResMut<StationaryEnd>,
) {
    let activity = &statistics.statistics.activity;
    let &[.., (before, _), (now, _)] = &activity[..] else {
        return;
    };
    let every = end.until.every;
    // Read from the record, not kept: a resumed run judges at the same flow steps.
    if end.reached.is_some() || (now / every).floor() <= (before / every).floor() {
        return;
    }
    let StationaryEnd { until, reached, last, record: [time, counts, crossings], flow_record: [flow_time, bulk, gradient] } = &mut *end;
    time.clear();
    time.extend(activity.iter().map(|a| a.0));
    counts.clear();
    counts.extend(activity.iter().map(|a| a.1 as f64));
    crossings.clear();
    crossings.extend(plane.counts.iter().map(|c| c.1 as f64));
    flow_time.clear();
    flow_time.extend(flow.rows.iter().map(|r| r.time));
    bulk.clear();
    bulk.extend(flow.rows.iter().map(|r| r.bulk_velocity));
    gradient.clear();
    gradient.extend(flow.rows.iter().map(|r| r.pressure_gradient));
    // The flow as it is now, where no row was due at this step: a run that ends here closes its
    // series with this row, so the file's reading of the span is the judgement's.
    let solver = &field.solver;
    if flow.rows.last().map(|r| r.step) != Some(solver.step) {
        flow_time.push(solver.time);
        bulk.push(solver.bulk_velocity());
        gradient.push(solver.pressure_gradient);
    }
    let series = FlowSeries { time: flow_time, bulk_velocity: bulk, pressure_gradient: gradient };
    let found = stationarity(time, counts, crossings, Some(&series), &StationarityRule::default());
    if found.span.is_some() {
        *last = Some((now, found.stationary_from));
    }
    if let Some(from) = found.stationary_from.filter(|&from| now - from >= until.span) {
        *reached = Some((from, now));
    }
}
