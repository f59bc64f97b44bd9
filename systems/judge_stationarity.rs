//! `Measure`, last (coupled scenes with `time.until_stationary`): at the first flow step of each
//! `every` seconds of simulated time, the stationarity rule of `analyze online` on the run's own
//! record (activity and control-plane crossings per flow step from `flow.statistics_from` on).
//! Once the earliest stationary start lies `span` or more before the judgement, the run ends.

use super::resources::{ControlPlane, StationaryEnd, TransportStatistics};
use crate::analysis::stationarity::{stationarity, StationarityRule};
use bevy_ecs::prelude::*;

/// `Measure`: judge the record when a multiple of `every` has just been passed.
pub fn judge_stationarity(statistics: Res<TransportStatistics>, plane: Res<ControlPlane>, mut end: ResMut<StationaryEnd>) {
    let activity = &statistics.statistics.activity;
    let &[.., (before, _), (now, _)] = &activity[..] else {
        return;
    };
    let every = end.until.every;
    // Read from the record, not kept: a resumed run judges at the same flow steps.
    if end.reached.is_some() || (now / every).floor() <= (before / every).floor() {
        return;
    }
    let StationaryEnd { until, reached, last, record: [time, counts, crossings] } = &mut *end;
    time.clear();
    time.extend(activity.iter().map(|a| a.0));
    counts.clear();
    counts.extend(activity.iter().map(|a| a.1 as f64));
    crossings.clear();
    crossings.extend(plane.counts.iter().map(|c| c.1 as f64));
    let found = stationarity(time, counts, crossings, &StationarityRule::default());
    if found.span.is_some() {
        *last = Some((now, found.stationary_from));
    }
    if let Some(from) = found.stationary_from.filter(|&from| now - from >= until.span) {
        *reached = Some((from, now));
    }
}
