//! The carrier phase: the channel-flow solver, its record (series, profiles, fields) and the
//! flow step.

use super::{Assembly, Plugin};
use crate::flow::grid::Top;
use crate::flow::output::{FlowHeader, Profiles};
use crate::flow::solver::ChannelFlow;
use crate::scene::{FlowSpec, Scene};
use crate::setup::flow::initial_flow;
use crate::systems::flow_solve::flow_solve;
use crate::systems::flow_statistics::{flow_series_row, flow_statistics};
use crate::systems::resources::{FlowField, FlowHealth, FlowRecord};
use crate::systems::schedule::Phase;
use crate::systems::simulation::SetupError;
use crate::systems::write_flow_fields::write_flow_fields;
use bevy_ecs::prelude::*;

/// The channel flow (scenes with a flow).
pub struct FlowPlugin;

impl Plugin for FlowPlugin {
    fn build(&self, a: &mut Assembly) -> Result<(), SetupError> {
        let scene = a.scene;
        let (Some(spec), Some(fluid)) = (&scene.flow, &scene.fluid) else {
            return Err(a.invalid("fluid", "none".into(), "a flow needs a fluid (add `fluid: Fluid(...)`)".into()).into());
        };
        let (solver, rule) = initial_flow(scene, spec, fluid.kinematic_viscosity, a.path, a.text, a.pool)?;
        let mut record = flow_record(scene, spec, &solver);
        if scene.grains.is_none() {
            // A coupled run's first flow row comes with its first flow step.
            record.rows.push(flow_series_row(&solver, 0.0));
        }
        a.world.insert_resource(record);
        a.world.insert_resource(FlowField { solver, rule, planned_step: None });
        a.world.insert_resource(FlowHealth::default());
        a.systems.add(Phase::FlowSolve, |s| {
            s.add_systems(flow_solve.in_set(Phase::FlowSolve));
        });
        a.systems.add(Phase::Measure, |s| {
            s.add_systems(flow_statistics.in_set(Phase::Measure));
        });
        a.systems.add(Phase::Output, |s| {
            s.add_systems(write_flow_fields.in_set(Phase::Output));
        });
        a.saved.resource::<FlowField>("flow");
        a.saved.resource::<FlowRecord>("flow_record");
        Ok(())
    }
}

/// What a run file records once about the flow.
pub fn flow_header<'a>(solver: &'a ChannelFlow, scene: &'a Scene, scene_text: &'a str) -> FlowHeader<'a> {
    let g = solver.geometry;
    let grid = solver.grid();
    FlowHeader {
        scene_text,
        scene_name: &scene.name,
        seed: scene.seed,
        nx: g.nx,
        ny: g.ny,
        lx: g.lx,
        ly: g.ly,
        height: g.height,
        viscosity: solver.viscosity,
        top: match g.top {
            Top::FreeSlip => "free-slip",
            Top::NoSlip => "no-slip",
        },
        z_centres: &grid.centres,
        z_faces: &grid.faces,
    }
}

/// The flow's record of a run, before its file is open.
fn flow_record(scene: &Scene, spec: &FlowSpec, solver: &ChannelFlow) -> FlowRecord {
    FlowRecord {
        rows: Vec::new(),
        series_interval: scene.output.series_interval.unwrap_or(scene.time.duration / 1000.0),
        next_series: 0.0,
        profiles: Profiles { z: solver.grid().centres.clone(), sums: vec![0.0; 5 * spec.grid.nz], ..Default::default() },
        statistics_from: spec.statistics_from,
        field_interval: spec.field_interval,
        next_field: spec.field_interval.unwrap_or(0.0),
        file: None,
        error: None,
        records_due: false,
        started: std::time::Instant::now(),
    }
}
