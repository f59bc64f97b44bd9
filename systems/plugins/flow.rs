//! The carrier phase: the channel-flow solver, its record (series, profiles, fields) and the
//! flow step.

use super::{Assembly, Plugin};
use crate::flow::grid::Top;
use crate::flow::output::{read_last_field, FlowHeader, Profiles};
use crate::flow::solver::{ChannelFlow, ChannelGeometry, Forcing, StepRule, CFL_LIMIT};
use crate::scene::{FlowForcing, FlowInitial, FlowSpec, FlowStep, FlowTop, Scene};
use crate::systems::flow_statistics::{flow_series_row, flow_statistics};
use crate::systems::flow_solve::flow_solve;
use crate::systems::resources::{FlowField, FlowHealth, FlowRecord};
use crate::systems::schedule::Phase;
use crate::systems::simulation::SetupError;
use crate::systems::write_flow_fields::write_flow_fields;
use bevy_ecs::prelude::*;

pub struct FlowPlugin;

impl Plugin for FlowPlugin {
    fn build(&self, a: &mut Assembly) -> Result<(), SetupError> {
        let scene = a.scene;
        let (Some(spec), Some(fluid)) = (&scene.flow, &scene.fluid) else {
            return Err(a.invalid("fluid", "none".into(), "a flow needs a fluid (add `fluid: Fluid(...)`)".into()).into());
        };
        let (solver, rule) = build_flow(a, spec, fluid.kinematic_viscosity)?;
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
        started: std::time::Instant::now(),
    }
}

/// The solver of a scene's flow in its initial state, and its step rule; a fixed step above
/// the RK3 limit for the initial field is refused with the step that would work.
fn build_flow(a: &Assembly, spec: &FlowSpec, viscosity: f64) -> Result<(ChannelFlow, StepRule), SetupError> {
    let scene = a.scene;
    let mut solver = a.pool.install(|| -> Result<ChannelFlow, SetupError> {
        let mut solver = ChannelFlow::new(geometry(scene, spec), viscosity, forcing(spec));
        match &spec.initial {
            FlowInitial::Laminar { perturbation } => {
                solver.set_laminar();
                if *perturbation > 0.0 {
                    solver.perturb(*perturbation, scene.seed);
                }
            }
            FlowInitial::File { path: file } => {
                let resolved = Scene::resolve(a.path, file);
                let (nx, ny, nz, u, v, w) =
                    read_last_field(&resolved).map_err(|e| a.invalid("flow.initial", format!("File(path: {file:?})"), e))?;
                let g = spec.grid;
                if (nx, ny, nz) != (g.nx, g.ny, g.nz) {
                    return Err(a
                        .invalid(
                            "flow.initial",
                            format!("a {nx} x {ny} x {nz} field in {}", resolved.display()),
                            format!("the field must be on the scene's grid {} x {} x {}", g.nx, g.ny, g.nz),
                        )
                        .into());
                }
                solver.set_velocity(&u, &v, &w);
            }
        }
        Ok(solver)
    })?;
    let rate = a.pool.install(|| solver.advection_rate_now());
    let rule = match spec.step {
        FlowStep::Fixed(dt) => {
            if rate * dt > CFL_LIMIT {
                return Err(a
                    .invalid(
                        "flow.step",
                        format!("Fixed({dt:e})"),
                        format!(
                            "the initial field's advection rate {rate:.4e} 1/s makes the CFL {:.3}, above the RK3 limit √3: use Fixed(dt) with dt ≤ {:.4e} s (CFL 1 at {:.4e} s) or Cfl(cfl: 1.0, max: ...)",
                            rate * dt,
                            CFL_LIMIT / rate,
                            1.0 / rate
                        ),
                    )
                    .into());
            }
            StepRule::Fixed(dt)
        }
        FlowStep::Cfl { cfl, max } => StepRule::Cfl { target: cfl, max },
    };
    Ok((solver, rule))
}

fn geometry(scene: &Scene, spec: &FlowSpec) -> ChannelGeometry {
    ChannelGeometry {
        nx: spec.grid.nx,
        ny: spec.grid.ny,
        nz: spec.grid.nz,
        lx: scene.domain.lx,
        ly: scene.domain.ly,
        height: scene.domain.lz,
        stretching: spec.stretching,
        top: match spec.top {
            FlowTop::FreeSlip => Top::FreeSlip,
            FlowTop::NoSlip => Top::NoSlip,
        },
    }
}

fn forcing(spec: &FlowSpec) -> Forcing {
    match spec.forcing {
        FlowForcing::BulkVelocity(u) => Forcing::BulkVelocity(u),
        FlowForcing::PressureGradient(g) => Forcing::PressureGradient(g),
    }
}
