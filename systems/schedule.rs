//! The algorithm, outer loop first (PAPER.md's time structure):
//!
//! ```text
//! FlowStep      FlowSolve             one RK3 step over Δt = n Δt_p with the feedback of the
//!                                     last flow step, then the new field frozen
//! n × Substep   IntegrateFirstHalf    kick by ½Δt_p with the old forces, drift by Δt_p
//!               Neighbours            grain state into arrays, Verlet lists rebuilt if needed
//!               Interpolate           the frozen field at the grains (again only where a grain
//!                                     moved farther than the tolerance since it last was)
//!               ParticleForces        reset, then each scene force in its own slot
//!               Contact               Hertz–Mindlin contact forces and torques
//!               SolvedForces          forces that need all the others (added mass)
//!               Quiescence            grains fall asleep, sleep on (held still) or wake
//!               IntegrateSecondHalf   kick by ½Δt_p with the new forces; the clock
//!               Record                the grains' series row and snapshot when due
//! FlowStepEnd   Deposit               the grains' reaction onto the flow grid (Eq. 3)
//!               Measure               control plane, transport statistics, flow statistics
//!               Output                flow fields when due
//! ```
//!
//! A DEM-only scene has no flow plugin: no `FlowSolve`, one substep per step, and nothing at
//! the step's end. A flow-only scene has no DEM plugin: `FlowSolve`, then `Measure` and
//! `Output`. Plugins add their systems to these phases (`Registrations`); each stage is one
//! strict schedule, and `Simulation` runs them in this order, a flow step at a time or a DEM
//! substep at a time (so a run can stop, and checkpoint, inside a flow step).

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel};

/// The phases of the method, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// One RK3 step of the flow (once per flow step).
    FlowSolve,
    /// Kick by ½Δt_p, drift by Δt_p.
    IntegrateFirstHalf,
    /// The grain arrays and the Verlet lists.
    Neighbours,
    /// The frozen field at the grains.
    Interpolate,
    /// Reset, then the scene's forces in slots.
    ParticleForces,
    /// The contact forces.
    Contact,
    /// Forces that need all the others.
    SolvedForces,
    /// Quiescent grains fall asleep, sleep on or wake (scenes with `contact.quiescence`).
    Quiescence,
    /// Kick by ½Δt_p; the clock.
    IntegrateSecondHalf,
    /// The grains' series row and snapshot, when due.
    Record,
    /// The feedback onto the flow grid (once per flow step).
    Deposit,
    /// Control plane and statistics (once per flow step).
    Measure,
    /// Flow fields (once per flow step).
    Output,
}

impl Phase {
    /// Once per flow step, before its substeps.
    pub const FLOW_STEP: [Phase; 1] = [Phase::FlowSolve];
    /// One DEM step in the frozen field.
    pub const SUBSTEP: [Phase; 9] = [
        Phase::IntegrateFirstHalf,
        Phase::Neighbours,
        Phase::Interpolate,
        Phase::ParticleForces,
        Phase::Contact,
        Phase::SolvedForces,
        Phase::Quiescence,
        Phase::IntegrateSecondHalf,
        Phase::Record,
    ];
    /// Once per flow step, after its substeps.
    pub const FLOW_STEP_END: [Phase; 3] = [Phase::Deposit, Phase::Measure, Phase::Output];
    /// The forces of the current state (before the first step, which needs F(x₀)).
    pub const FORCES: [Phase; 5] = [Phase::Neighbours, Phase::Interpolate, Phase::ParticleForces, Phase::Contact, Phase::SolvedForces];
}

/// The slot of the k-th force of the scene's list, inside `ParticleForces`: forces add into
/// the same `Force`, so they run one after another in scene order.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct ForceSlot(pub usize);

/// The slot of the k-th solved force of the scene's list, inside `SolvedForces`.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct SolvedSlot(pub usize);

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
/// The label of every stage's schedule.
pub struct Stage;

/// What a plugin adds to one phase: a function that adds its systems (and any set ordering
/// inside the phase) to a schedule. Kept as functions so that the same systems can be laid
/// out as the step, as the force evaluation, or one phase at a time for `bedload bench`.
type AddSystems = Box<dyn Fn(&mut Schedule) + Send + Sync>;

/// The systems of every plugin, by phase, in the order they were added.
#[derive(Default)]
pub struct Registrations {
    entries: Vec<(Phase, AddSystems)>,
}

impl Registrations {
    /// Add systems to `phase`: `add` lays them into a schedule.
    pub fn add(&mut self, phase: Phase, add: impl Fn(&mut Schedule) + Send + Sync + 'static) {
        self.entries.push((phase, Box::new(add)));
    }

    /// Whether any plugin added systems to one of `phases`.
    pub fn has_any(&self, phases: &[Phase]) -> bool {
        self.entries.iter().any(|(p, _)| phases.contains(p))
    }

    /// One strict schedule of `phases`, chained in the given order, with their systems.
    pub fn schedule(&self, phases: &[Phase]) -> Schedule {
        let mut schedule = Schedule::new(Stage);
        // Two systems touching the same data in an undefined order would make results depend
        // on scheduling: refuse to build such a schedule.
        schedule.set_build_settings(ScheduleBuildSettings { ambiguity_detection: LogLevel::Error, ..Default::default() });
        for pair in phases.windows(2) {
            schedule.configure_sets(pair[1].after(pair[0]));
        }
        for (phase, add) in &self.entries {
            if phases.contains(phase) {
                add(&mut schedule);
            }
        }
        schedule
    }
}
