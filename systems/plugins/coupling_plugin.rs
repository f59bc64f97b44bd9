//! Grains in the flow: the frozen field and its interpolation at the grains, the feedback on
//! the flow (two-way), the control plane, the online transport statistics and trajectories.

use super::{Assembly, Plugin};
use crate::analysis::online::OnlineStatistics;
use crate::coupling::deposit::FeedbackGrid;
use crate::coupling::interpolation::VelocityInterpolator;
use crate::flow::grid::Top;
use crate::scene::Coupling;
use crate::systems::components::*;
use crate::systems::count_crossings::count_crossings;
use crate::systems::deposit_feedback::deposit_feedback;
use crate::systems::flow_solve::flow_solve;
use crate::systems::forces::{definition, FluidNeeds};
use crate::systems::freeze_flow::freeze_flow;
use crate::systems::interpolate_fluid::interpolate_fluid;
use crate::systems::interpolate_fluid_derivatives::interpolate_fluid_derivatives;
use crate::systems::judge_stationarity::judge_stationarity;
use crate::systems::online_statistics::online_statistics;
use crate::systems::plan_flow_step::plan_flow_step;
use crate::systems::record_trajectories::record_trajectories;
use crate::systems::resources::*;
use crate::systems::saved_state::{restore_frozen_flow, save_frozen_flow};
use crate::systems::schedule::Phase;
use crate::systems::simulation::SetupError;
use crate::systems::sync_grains_for_flow::sync_grains_for_flow;
use bevy_ecs::prelude::*;

/// Grains in the flow (scenes with grains and a flow).
pub struct CouplingPlugin;

impl Plugin for CouplingPlugin {
    fn build(&self, a: &mut Assembly) -> Result<(), SetupError> {
        let scene = a.scene;
        let (Some(spec), Some(fluid), Some(derived)) = (&scene.flow, &scene.fluid, &a.derived) else {
            return Err(SetupError::Schedule("the coupling needs the DEM and the flow plugins first".into()));
        };
        let radius = derived.radius;
        let state = a.world.resource::<ContactState>();
        let (n, ids) = (state.positions.len(), state.ids.clone());
        let slot_x: Vec<f64> = state.positions.iter().map(|p| p.x).collect();
        let derivatives = scene.forces.iter().any(|f| definition(f).fluid == FluidNeeds::Derivatives);
        let two_way = spec.coupling == Coupling::TwoWay && scene.forces.iter().any(|f| definition(f).reacts_on_flow);
        let trajectories = match &spec.trajectories {
            Some(t) => {
                let mut slots = Vec::with_capacity(t.grains.len());
                for &id in &t.grains {
                    let Some(slot) = ids.iter().position(|&s| s == id) else {
                        return Err(a
                            .invalid(
                                "flow.trajectories.grains",
                                id.to_string(),
                                format!("grain rows run from 0 to {}", n.saturating_sub(1)),
                            )
                            .into());
                    };
                    slots.push(slot);
                }
                Some(TrajectoryRecord { grains: t.grains.clone(), slots, every: t.every, ..Default::default() })
            }
            None => None,
        };

        let world = &mut a.world;
        let solver = &world.resource::<FlowField>().solver;
        let (g, grid) = (solver.geometry, solver.grid());
        let interpolator = VelocityInterpolator::new(g.nx, g.ny, g.lx, g.ly, &grid.centres, &grid.faces, g.top == Top::NoSlip);
        let spacing = (g.lx / g.nx as f64).min(g.ly / g.ny as f64).min(grid.widths.iter().copied().fold(f64::INFINITY, f64::min));
        let feedback = two_way.then(|| {
            let (cells, faces) = (g.nx * g.ny * g.nz, g.nx * g.ny * (g.nz + 1));
            Feedback {
                grid: FeedbackGrid::new(g.nx, g.ny, g.lx, g.ly, &grid.centres, &grid.faces),
                fx: vec![0.0; cells],
                fy: vec![0.0; cells],
                fz: vec![0.0; faces],
                force: [vec![0.0; cells], vec![0.0; cells], vec![0.0; faces]],
            }
        });
        let (u, v, w) = a.pool.install(|| solver.velocity());
        let previous = derivatives.then(|| [u.clone(), v.clone(), w.clone()]);
        let tolerance = spec.interpolation_tolerance * spacing;
        let rule = world.resource::<FlowField>().rule;
        world.insert_resource(FrozenFlow { u, v, w, interpolator, fresh: true, tolerance, previous, flow_step: 0.0 });
        world.insert_resource(HydrodynamicConstants {
            density: fluid.density,
            kinematic_viscosity: fluid.kinematic_viscosity,
            grain_diameter: 2.0 * radius,
        });
        world.insert_resource(CouplingClock { substeps_left: 0, substeps: 0, rule, flow_steps: 0 });
        world.insert_resource(ControlPlane {
            plane: spec.control_plane.unwrap_or(0.5 * scene.domain.lx),
            from: spec.statistics_from,
            lx: scene.domain.lx,
            unwrapped: slot_x.clone(),
            wrapped: slot_x,
            current: 0,
            counts: Vec::new(),
        });
        world.insert_resource(TransportStatistics {
            statistics: OnlineStatistics::new(n, spec.critical_velocity, 2.0 * radius),
            from: spec.statistics_from,
        });
        let until_stationary = scene.time.until_stationary;
        if let Some(until) = until_stationary {
            world.insert_resource(StationaryEnd {
                until,
                reached: None,
                last: None,
                record: Default::default(),
                flow_record: Default::default(),
            });
        }
        let has_trajectories = trajectories.is_some();
        if let Some(t) = trajectories {
            world.insert_resource(t);
        }
        if let Some(f) = feedback {
            world.insert_resource(f);
        }
        let grains: Vec<Entity> = world.query_filtered::<Entity, With<GrainIndex>>().iter(world).collect();
        for e in grains {
            world.entity_mut(e).insert((FluidAtParticle::default(), HydrodynamicImpulse::default()));
            if derivatives {
                world.entity_mut(e).insert(FluidDerivativesAtParticle::default());
            }
        }

        let s = &mut a.systems;
        s.add(Phase::FlowSolve, |s| {
            s.add_systems((plan_flow_step.before(flow_solve), freeze_flow.after(flow_solve)).in_set(Phase::FlowSolve));
        });
        s.add(Phase::Interpolate, move |s| {
            s.add_systems(interpolate_fluid.in_set(Phase::Interpolate));
            if derivatives {
                // Before the velocity, whose interpolation ends the field's freshness.
                s.add_systems(interpolate_fluid_derivatives.in_set(Phase::Interpolate).before(interpolate_fluid));
            }
        });
        s.add(Phase::Deposit, move |s| {
            s.add_systems(sync_grains_for_flow.in_set(Phase::Deposit));
            if two_way {
                s.add_systems(deposit_feedback.in_set(Phase::Deposit).after(sync_grains_for_flow));
            }
        });
        s.add(Phase::Measure, move |s| {
            // Crossings are counted per flow step: a grain moves far less than L/2 in one.
            s.add_systems(count_crossings.in_set(Phase::Measure));
            s.add_systems(online_statistics.in_set(Phase::Measure).after(count_crossings));
            if has_trajectories {
                s.add_systems(record_trajectories.in_set(Phase::Measure).after(count_crossings));
            }
            if until_stationary.is_some() {
                // After the flow's series row of this step, which it reads.
                s.add_systems(
                    judge_stationarity
                        .in_set(Phase::Measure)
                        .after(online_statistics)
                        .after(crate::systems::flow_statistics::flow_statistics),
                );
            }
        });

        let saved = &mut a.saved;
        saved.grain_component::<FluidAtParticle>();
        saved.grain_component::<HydrodynamicImpulse>();
        if derivatives {
            saved.grain_component::<FluidDerivativesAtParticle>();
        }
        saved.custom(save_frozen_flow, restore_frozen_flow);
        saved.resource::<CouplingClock>("coupling.clock");
        if two_way {
            saved.resource::<Feedback>("feedback");
        }
        saved.resource::<ControlPlane>("plane");
        saved.resource::<TransportStatistics>("statistics");
        if has_trajectories {
            saved.resource::<TrajectoryRecord>("trajectories");
        }
        Ok(())
    }
}
