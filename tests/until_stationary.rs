//! `time.until_stationary` (issue 14: each case runs until it meets the stationarity rule): a
//! coupled run ends at the first judgement whose stationary span is long enough, agrees with
//! `analyze`'s reading of the file it leaves, and ends at the same step when resumed.

use bedload::analysis::stationarity::{stationarity, FlowSeries, StationarityRule};
use bedload::systems::resources::{ControlPlane, FlowRecord, TransportStatistics};
use bedload::systems::simulation::Simulation;
use std::path::Path;

mod common;

/// The floating scene (`common::floating_scene`) at E = 2.5e5 Pa.
fn scene_text(span: f64) -> String {
    common::floating_scene("2.5e5", span)
}

/// The record as the rule reads it, up to and including time `end`.
fn record(sim: &Simulation, end: f64) -> [Vec<f64>; 3] {
    let activity = &sim.world.resource::<TransportStatistics>().statistics.activity;
    let counts = &sim.world.resource::<ControlPlane>().counts;
    let n = activity.partition_point(|a| a.0 <= end);
    [
        activity[..n].iter().map(|a| a.0).collect(),
        activity[..n].iter().map(|a| a.1 as f64).collect(),
        counts[..n].iter().map(|c| c.1 as f64).collect(),
    ]
}

/// The flow's series rows so far: time, U and G.
fn flow_rows(sim: &Simulation) -> [Vec<f64>; 3] {
    let rows = &sim.world.resource::<FlowRecord>().rows;
    [
        rows.iter().map(|r| r.time).collect(),
        rows.iter().map(|r| r.bulk_velocity).collect(),
        rows.iter().map(|r| r.pressure_gradient).collect(),
    ]
}

/// The rule on the record to `end` and the flow's rows (those after `end` are not read).
fn judged(sim: &Simulation, end: f64) -> Option<f64> {
    let [t, a, c] = record(sim, end);
    let [time, bulk_velocity, pressure_gradient] = flow_rows(sim);
    let flow = FlowSeries { time: &time, bulk_velocity: &bulk_velocity, pressure_gradient: &pressure_gradient };
    stationarity(&t, &a, &c, Some(&flow), &StationarityRule::default()).stationary_from
}

#[test]
fn a_run_ends_at_its_first_long_enough_stationary_judgement_and_resumes_to_the_same_step() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("floating.ron");
    std::fs::write(&scene, scene_text(4.0)).unwrap();
    let check = std::process::Command::new(env!("CARGO_BIN_EXE_bedload")).args(["check", scene.to_str().unwrap()]).output().unwrap();
    let said = String::from_utf8_lossy(&check.stdout);
    assert!(said.contains("ends             once stationary over 4 s") && said.contains("at the latest at 20 s"), "{said}");
    let out = dir.path().join("straight.h5");
    let mut straight = Simulation::from_scene_file(&scene).unwrap();
    straight.open_output(&out).unwrap();
    straight.run(u64::MAX, |_| {}).unwrap();
    straight.finish("complete").unwrap();

    let (from, judged_at) = straight.stationary_end().expect("the floating grains' transport is stationary");
    assert!(judged_at < 6.0, "ended at {judged_at} s of 20");
    assert_eq!(straight.time(), judged_at, "the run ends at the flow step that was judged");
    // Judged at the first flow step of a whole second: the one before lies in the last second.
    let times = &record(&straight, judged_at)[0];
    let before = times[times.len() - 2];
    assert!(judged_at.floor() > before.floor(), "{before} → {judged_at}");
    // The span is long enough now, and was not at the judgement a second before. Held at U,
    // the column's momentum does not change, so the flow balances every span.
    assert_eq!(judged(&straight, judged_at), Some(from));
    assert!(judged_at - from >= 4.0 && from >= 0.5, "stationary from {from} s");
    let earlier = times.iter().copied().find(|&s| s >= judged_at.floor() - 1.0).unwrap();
    assert!(judged(&straight, earlier).is_none_or(|f| earlier - f < 4.0), "{earlier}");

    // The file says so, and `analyze` reads the same end of the transient from it.
    let file = hdf5::File::open(&out).unwrap();
    let statistics = file.group("statistics").unwrap();
    assert_eq!(statistics.attr("stationary_from").unwrap().read_scalar::<f64>().unwrap(), from);
    assert_eq!(statistics.attr("stationary_judged_at").unwrap().read_scalar::<f64>().unwrap(), judged_at);
    drop(file);
    let achieved = bedload::analyze::record_achieved(&out).unwrap();
    assert!(achieved.stationary);
    assert_eq!(achieved.from, from);
    let sweep = bedload::analyze::sweep(std::slice::from_ref(&out), None, 0.0125, None, None).unwrap();
    let row = &sweep.runs[0];
    assert_eq!((row.status.as_deref(), row.ended_stationary, row.record_end), (Some("complete"), true, Some(judged_at)));

    // Begun without the setting, stopped at 3 s and resumed with it (a run's end may change
    // on resuming): the same judgements, the same last step.
    let checkpoint = dir.path().join("stopped.checkpoint.h5");
    {
        let without = dir.path().join("without.ron");
        let text = scene_text(4.0).replace(&format!("until_stationary: Some(UntilStationary(span: {})),", 4.0), "");
        assert!(!text.contains("until_stationary"));
        std::fs::write(&without, text).unwrap();
        let mut first = Simulation::from_scene_file(&without).unwrap();
        first.run_until(3.0).unwrap();
        assert!(first.stationary_end().is_none());
        first.write_checkpoint(&checkpoint).unwrap();
    }
    let mut resumed = Simulation::resume(&scene, &checkpoint).unwrap();
    resumed.run(u64::MAX, |_| {}).unwrap();
    assert_eq!(resumed.clock().step, straight.clock().step);
    assert_eq!(resumed.stationary_end(), Some((from, judged_at)));
}

#[test]
fn a_span_shorter_than_the_rules_four_windows_or_a_scene_without_a_flow_is_refused() {
    let short = Simulation::from_scene_text(&scene_text(3.5), Path::new("floating.ron")).err().expect("refused").to_string();
    assert!(short.contains("time.until_stationary.span") && short.contains("3.5") && short.contains("at least 4 s"), "{short}");
    let pile = std::fs::read_to_string("scenes/pile_settle.ron").unwrap();
    assert!(pile.contains("duration: "), "pile_settle sets a duration");
    let text = pile.replacen("duration: ", "until_stationary: Some(UntilStationary(span: 10.0)), duration: ", 1);
    let dem_only = Simulation::from_scene_text(&text, Path::new("pile.ron")).err().expect("refused").to_string();
    assert!(dem_only.contains("time.until_stationary") && dem_only.contains("needs grains in a flow"), "{dem_only}");
}
