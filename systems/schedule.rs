//! One DEM step, in the order of the method (velocity Verlet with contact forces):
//!
//! 0. `FlowSolve` (coupled runs): a flow step when the last one's substeps are used up.
//! 1. `IntegrateFirstHalf`: kick by ½Δt with the old forces, drift by Δt.
//! 2. `Neighbours`: gather the grain state into arrays, rebuild the Verlet lists if needed;
//!    `Interpolate` (coupled runs): the fluid velocity at the grain centres.
//! 3. `ParticleForces`: reset, then each scene force in its own slot, in scene order.
//! 4. `Contact`: Hertz–Mindlin contact forces and torques; `SolvedForces`: forces that need
//!    all the others (added mass).
//! 5. `IntegrateSecondHalf`: kick by ½Δt with the new forces; advance the clock;
//!    `Deposit` (two-way runs): the grains' reaction onto the flow grid.
//! 6. `Measure`: the time series, and per flow step the crossings and transport statistics.
//! 7. `Output`: snapshots and fields.

use super::advance_clock::advance_clock;
use super::contact_forces::contact_forces;
use super::forces::systems_for;
use super::gather_grains::gather_grains;
use super::integrate_first_half::integrate_first_half;
use super::integrate_second_half::integrate_second_half;
use super::measure_series::measure_series;
use super::reset_forces::reset_forces;
use super::update_neighbours::update_neighbours;
use super::write_snapshots::write_snapshots;
use crate::scene::ForceSpec;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel};

#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DemSet {
    /// A coupled run's flow step, when the substeps of the last one are used up.
    FlowSolve,
    IntegrateFirstHalf,
    Neighbours,
    /// The fluid velocity at the grain centres (coupled runs).
    Interpolate,
    ParticleForces,
    Contact,
    /// Forces that need all the others (added mass), after the contacts.
    SolvedForces,
    IntegrateSecondHalf,
    /// The grains' drag reaction onto the flow grid (two-way coupled runs).
    Deposit,
    Measure,
    Output,
}

/// One flow step of a flow-only scene: solve, measure, write.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum FlowSet {
    FlowSolve,
    FlowMeasure,
    FlowOutput,
}

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct FlowStep;

/// The schedule of one flow step.
pub fn flow_step_schedule() -> Schedule {
    let mut schedule = Schedule::new(FlowStep);
    strict(&mut schedule);
    schedule.configure_sets((FlowSet::FlowSolve, FlowSet::FlowMeasure, FlowSet::FlowOutput).chain());
    schedule.add_systems(super::flow_solve::flow_solve.in_set(FlowSet::FlowSolve));
    schedule.add_systems(super::flow_statistics::flow_statistics.in_set(FlowSet::FlowMeasure));
    schedule.add_systems(super::write_flow_fields::write_flow_fields.in_set(FlowSet::FlowOutput));
    schedule
}

/// The slot of the k-th force of the scene's list, inside `ParticleForces`.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct ForceSlot(pub usize);

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct DemStep;

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct EvaluateForces;

pub fn strict(schedule: &mut Schedule) {
    // Two systems touching the same data in an undefined order would make results depend
    // on scheduling: refuse to build such a schedule.
    schedule.set_build_settings(ScheduleBuildSettings { ambiguity_detection: LogLevel::Error, ..Default::default() });
}

impl DemSet {
    /// The sets of one DEM step, in order.
    pub const ORDER: [DemSet; 11] = [
        DemSet::FlowSolve,
        DemSet::IntegrateFirstHalf,
        DemSet::Neighbours,
        DemSet::Interpolate,
        DemSet::ParticleForces,
        DemSet::Contact,
        DemSet::SolvedForces,
        DemSet::IntegrateSecondHalf,
        DemSet::Deposit,
        DemSet::Measure,
        DemSet::Output,
    ];
}

/// Each set after the one before it.
fn chain_sets(schedule: &mut Schedule, sets: &[DemSet]) {
    for pair in sets.windows(2) {
        schedule.configure_sets(pair[1].after(pair[0]));
    }
}

/// The systems of one set, for a scene with these forces; `coupled`: with a flow; `two_way`:
/// with the feedback.
fn add_set(schedule: &mut Schedule, set: DemSet, forces: &[ForceSpec], coupled: bool, two_way: bool) {
    match set {
        DemSet::FlowSolve if coupled => {
            schedule.add_systems(super::couple_flow::couple_flow.in_set(set));
        }
        DemSet::IntegrateFirstHalf => {
            schedule.add_systems(integrate_first_half.in_set(set));
        }
        DemSet::Neighbours => {
            schedule.add_systems((gather_grains, update_neighbours).chain().in_set(set));
        }
        DemSet::Interpolate if coupled => {
            use super::interpolate_fluid::interpolate_fluid;
            schedule.add_systems(interpolate_fluid.in_set(set));
            if forces.iter().any(|f| f.needs_fluid_derivatives()) {
                let derivatives = super::interpolate_fluid_derivatives::interpolate_fluid_derivatives;
                schedule.add_systems(derivatives.in_set(set).before(interpolate_fluid));
            }
        }
        DemSet::ParticleForces => {
            schedule.add_systems(reset_forces.in_set(set).before(ForceSlot(0)));
            let slotted: Vec<ForceSpec> = forces.iter().copied().filter(|&f| f != ForceSpec::AddedMass).collect();
            for (k, &force) in slotted.iter().enumerate() {
                schedule.configure_sets(ForceSlot(k).in_set(set));
                if k > 0 {
                    schedule.configure_sets(ForceSlot(k).after(ForceSlot(k - 1)));
                }
                schedule.add_systems(systems_for(force).in_set(ForceSlot(k)));
            }
        }
        DemSet::Contact => {
            schedule.add_systems(contact_forces.in_set(set));
        }
        DemSet::SolvedForces if forces.contains(&ForceSpec::AddedMass) => {
            schedule.add_systems(systems_for(ForceSpec::AddedMass).in_set(set));
        }
        DemSet::IntegrateSecondHalf => {
            schedule.add_systems((integrate_second_half, advance_clock).chain().in_set(set));
        }
        DemSet::Deposit if two_way => {
            schedule.add_systems(super::deposit_feedback::deposit_feedback.in_set(set).run_if(flow_step_done));
        }
        DemSet::Measure => {
            schedule.add_systems(measure_series.in_set(set));
            if coupled {
                use super::count_crossings::count_crossings;
                // Crossings are counted per flow step: a grain moves far less than L/2 in one.
                schedule.add_systems(count_crossings.in_set(set).run_if(flow_step_done));
                schedule.add_systems(super::online_statistics::online_statistics.in_set(set).after(count_crossings).run_if(flow_step_done));
                schedule.add_systems(
                    super::record_trajectories::record_trajectories
                        .in_set(set)
                        .after(count_crossings)
                        .run_if(flow_step_done)
                        .run_if(resource_exists::<super::resources::TrajectoryRecord>),
                );
                // The flow's own record, once per flow step.
                schedule.add_systems(super::flow_statistics::flow_statistics.in_set(set).run_if(flow_step_done));
            }
        }
        DemSet::Output => {
            schedule.add_systems(write_snapshots.in_set(set));
            if coupled {
                schedule.add_systems(super::write_flow_fields::write_flow_fields.in_set(set).run_if(flow_step_done));
            }
        }
        _ => {}
    }
}

/// The schedule of one DEM step; `coupled` adds the flow step (when due), the interpolation
/// of the fluid velocity and the coupled measurements, `two_way` the feedback.
pub fn dem_step_schedule(forces: &[ForceSpec], coupled: bool, two_way: bool) -> Schedule {
    let mut schedule = Schedule::new(DemStep);
    strict(&mut schedule);
    chain_sets(&mut schedule, &DemSet::ORDER);
    for set in DemSet::ORDER {
        add_set(&mut schedule, set, forces, coupled, two_way);
    }
    schedule
}

/// The same step as one schedule per set, run in `ORDER`: the same systems in the same order,
/// for timing each set (`bedload bench`).
pub fn dem_step_schedules_by_set(forces: &[ForceSpec], coupled: bool, two_way: bool) -> Vec<(DemSet, Schedule)> {
    DemSet::ORDER
        .iter()
        .map(|&set| {
            let mut schedule = Schedule::new(DemStep);
            strict(&mut schedule);
            add_set(&mut schedule, set, forces, coupled, two_way);
            (set, schedule)
        })
        .collect()
}

/// True in the DEM step that ends a flow step's substeps.
fn flow_step_done(coupling: Res<super::resources::CouplingClock>) -> bool {
    coupling.substeps_left == 0
}

/// Forces of the current state only (before the first step, which needs F(x₀)).
pub fn force_evaluation_schedule(forces: &[ForceSpec], coupled: bool) -> Schedule {
    let mut schedule = Schedule::new(EvaluateForces);
    strict(&mut schedule);
    let sets = [DemSet::Neighbours, DemSet::Interpolate, DemSet::ParticleForces, DemSet::Contact, DemSet::SolvedForces];
    chain_sets(&mut schedule, &sets);
    for set in sets {
        add_set(&mut schedule, set, forces, coupled, false);
    }
    schedule
}
