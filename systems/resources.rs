//! Shared state of a run.

use crate::contact_forces::{ContactKinds, ContactStats, SlotTerms};
use crate::flow::output::{FlowFile, FlowSeriesRow, Profiles};
use crate::flow::solver::{ChannelFlow, FlowFailure, StepRule};
use crate::neighbours::{BedGeometry, NeighbourLists, PeriodicBox};
use crate::output::{RunFile, SeriesRow};
use bevy_ecs::prelude::*;
use glam::DVec3;

/// Time and step counters of the DEM.
#[derive(Resource, Clone, Debug)]
pub struct Clock {
    /// Δt_p (s).
    pub dem_step: f64,
    /// Simulated time (s).
    pub time: f64,
    /// DEM steps done.
    pub step: u64,
}

/// Constants the DEM systems read.
#[derive(Resource, Clone, Debug)]
pub struct DemParameters {
    /// The coefficients of the three kinds of contact.
    pub contact_kinds: ContactKinds,
    /// The periodic box.
    pub periodic: PeriodicBox,
    /// (1 − ρ_f/ρ_p) g (m/s²).
    pub buoyant_gravity: DVec3,
    /// Stop when δ_n exceeds this fraction of the smaller radius.
    pub max_overlap_fraction: f64,
    /// Contact damping sees v_{n+½} + ½Δt F_n/m rather than v_{n+½}.
    pub predict_velocity: bool,
}

/// Contiguous copies of the grain state for the contact kernel, the neighbour lists with
/// their tangential histories, the bed, and the contact forces of the current step.
#[derive(Resource, Debug)]
pub struct ContactState {
    /// Verlet lists with their tangential histories.
    pub lists: NeighbourLists,
    /// The fixed bed.
    pub bed: BedGeometry,
    /// Centres by slot (m).
    pub positions: Vec<DVec3>,
    /// Velocities by slot (m/s).
    pub velocities: Vec<DVec3>,
    /// Angular velocities by slot (rad/s).
    pub angular_velocities: Vec<DVec3>,
    /// Radii by slot (m).
    pub radii: Vec<f64>,
    /// Masses by slot (kg).
    pub masses: Vec<f64>,
    /// The `GrainId` of each slot, for diagnostics.
    pub ids: Vec<u32>,
    /// Contact forces of the step by slot (N).
    pub forces: Vec<DVec3>,
    /// Contact torques of the step by slot (N m).
    pub torques: Vec<DVec3>,
    /// What the first contact pass leaves for the second.
    pub terms: SlotTerms,
    /// Contacts and the largest overlap of the step.
    pub stats: ContactStats,
    /// False until the forces of the initial state have been evaluated; histories do not
    /// advance in that evaluation.
    pub primed: bool,
}

/// The rule of quiescence and, by slot, which grains sleep and the force and torque of their
/// fixed contacts (bed, wall, lid) when last evaluated, which stand for those contacts while a
/// grain sleeps (scene `contact.quiescence`).
#[derive(Resource, Clone, Debug)]
pub struct QuiescenceState {
    /// When a grain falls asleep and wakes, in steps.
    pub rule: crate::quiescence::SleepRule,
    /// Asleep, by slot (gathered from `Quiescent` each step).
    pub asleep: Vec<bool>,
    /// Asleep next to an awake grain, by slot (`contact_forces::mark_disturbed`).
    pub disturbed: Vec<bool>,
    /// Asleep, or still long enough to fall asleep at the end of this step, by slot (gathered
    /// with `asleep`): only a pair of two such grains can keep its term into the next step.
    pub may_sleep: Vec<bool>,
    /// The awake slots, ascending (kept allocated).
    pub awake: Vec<u32>,
    /// What `mark_disturbed` keeps from one substep to the next.
    pub marking: crate::contact_forces::Marking,
    /// The awake slots and those marked in `disturbed`, ascending (kept allocated from substep
    /// to substep): the grains whose contacts are evaluated when not `full`.
    pub marked: Vec<u32>,
    /// Fixed-contact force of each grain when last evaluated (N), by slot.
    pub fixed_forces: Vec<DVec3>,
    /// Fixed-contact torque of each grain when last evaluated (N m), by slot.
    pub fixed_torques: Vec<DVec3>,
    /// The neighbour-list build whose pair terms are all current: after a rebuild every
    /// contact is evaluated once, since the kept terms of sleeping pairs belong to the old lists.
    pub evaluated_build: Option<u64>,
    /// Grains asleep now.
    pub count: u64,
    /// Every contact is evaluated in this substep (`gather_sleepers`: after a rebuild of the
    /// lists, before the first evaluation, or with no sleeper).
    pub full: bool,
    /// What an idle grain keeps (its force, its fluid forces' last impulse) is current: false
    /// when the simulation was just built or restored, or may have been changed from outside
    /// between two runs (a force's setting, a grain), until every grain has been evaluated once.
    pub kept_forces_current: bool,
}

/// The rows of the grain table that the per-grain systems visit, when few are not idle (scenes
/// with `contact.quiescence`; `gather_sleepers` sets it). In a substep, the systems before
/// `gather_sleepers` see the rows of the last substep, which hold every grain that moved or
/// changed state since; the systems after it see this substep's. Rows ascend, so every visit
/// keeps the order of a full pass. When not `sparse`, every row is visited.
#[derive(Resource, Clone, Debug, Default)]
pub struct ActiveRows {
    /// The rows to visit, ascending (kept allocated from substep to substep).
    pub rows: Vec<u32>,
    /// The rows of the table they belong to.
    pub table_rows: usize,
    /// The row of each grain slot in that table.
    pub row_of_slot: Vec<u32>,
    /// Visit `rows` only.
    pub sparse: bool,
    /// Scratch of `gather_sleepers`, kept allocated.
    pub merged: Vec<u32>,
}

impl ActiveRows {
    /// The rows to visit in a table of `table_rows` rows, or `None` for all of them.
    pub fn of<'a>(active: &'a Option<Res<'_, ActiveRows>>, table_rows: usize) -> Option<&'a [u32]> {
        active.as_deref().filter(|a| a.sparse && a.table_rows == table_rows).map(|a| a.rows.as_slice())
    }
}

/// The grains' split over ranks (issue 13, `grain_split`), when a DEM run is on several ranks.
#[derive(Resource, Debug)]
pub struct SplitGrains(pub crate::grain_split::GrainSplit);

/// The largest displacement of any grain in the current step (m), from the drift; the
/// neighbour update adds it to the lists' drift bound.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct StepDisplacement(pub f64);

/// Why a run stopped early: the step, the entity and the numbers.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("step {step} (t = {time:.6e} s): {}: {what}", self.subject())]
pub struct RunFailure {
    /// DEM step (or flow step without grains).
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// The grain's scene row (0 when the failure is not a grain's).
    pub grain: u32,
    /// The grain's entity, or "flow", "output" or "signal".
    pub entity: String,
    /// What went wrong, with the numbers.
    pub what: String,
}

impl RunFailure {
    /// What failed: a grain (with its entity), or "flow", "output" or "signal".
    fn subject(&self) -> String {
        match self.entity.as_str() {
            "flow" | "output" | "signal" => self.entity.clone(),
            entity => format!("grain {} (entity {entity})", self.grain),
        }
    }
}

/// The first failure seen, if any. Systems record; the runner stops.
#[derive(Resource, Clone, Debug, Default)]
pub struct Health {
    /// The failure, if any.
    pub failure: Option<RunFailure>,
}

impl Health {
    /// Keep the failure of the lowest grain index within a step, so the report is the same
    /// whatever order the grains were visited in.
    pub fn report(&mut self, failure: RunFailure) {
        match &self.failure {
            Some(f) if f.step < failure.step || (f.step == failure.step && f.grain <= failure.grain) => {}
            _ => self.failure = Some(failure),
        }
    }
}

/// The time series and when to sample it.
#[derive(Resource, Clone, Debug)]
pub struct Series {
    /// DEM steps between rows.
    pub every_steps: u64,
    /// The rows so far.
    pub rows: Vec<SeriesRow>,
    /// When the run started (wall clock).
    pub started: std::time::Instant,
    /// Per-grain kinetic energy, summed in grain order (allocated once).
    pub energy: Vec<f64>,
}

/// The run file, if the run writes one, and when to write snapshots.
#[derive(Resource, Default)]
pub struct Output {
    /// The run file, once open.
    pub file: Option<RunFile>,
    /// Steps between snapshots; 0 for first and last only.
    pub snapshot_every: u64,
    /// A write error, for the runner to stop on.
    pub error: Option<String>,
    /// A snapshot was written in this step: the records go into the file with it, so that a
    /// run killed outright loses at most one snapshot interval.
    pub records_due: bool,
    /// Scratch arrays a snapshot is gathered into (allocated once).
    pub positions: Vec<DVec3>,
    /// Scratch for the velocities.
    pub velocities: Vec<DVec3>,
    /// Scratch for the angular velocities.
    pub angular_velocities: Vec<DVec3>,
}

/// The carrier-phase flow (PAPER.md Eqs. 1–2): the solver's spectral state, grid, transforms
/// and body-force hook, and how its steps are chosen.
#[derive(Resource)]
pub struct FlowField {
    /// The solver.
    pub solver: ChannelFlow,
    /// The scene's step rule.
    pub rule: StepRule,
    /// The Δt of the next step when the coupling has fixed it (whole DEM substeps); the
    /// scene's rule otherwise.
    pub planned_step: Option<f64>,
}

/// The first flow failure, if any. The solve records; the runner stops.
#[derive(Resource, Clone, Debug, Default)]
pub struct FlowHealth {
    /// The failure, if any.
    pub failure: Option<FlowFailure>,
}

/// The flow's record: time series, averaged profiles, field snapshots and the file.
#[derive(Resource)]
pub struct FlowRecord {
    /// The series rows so far.
    pub rows: Vec<FlowSeriesRow>,
    /// Simulated time between series rows (s), and the time of the next.
    pub series_interval: f64,
    /// Time of the next row (s).
    pub next_series: f64,
    /// The profile sums.
    pub profiles: Profiles,
    /// Profiles are averaged over t ≥ this (s).
    pub statistics_from: f64,
    /// Simulated time between field snapshots (s); None: first and last only.
    pub field_interval: Option<f64>,
    /// Time of the next field (s).
    pub next_field: f64,
    /// The file, once open.
    pub file: Option<FlowFile>,
    /// A write error, for the runner to stop on.
    pub error: Option<String>,
    /// A field was written in this step: the records go into the file with it.
    pub records_due: bool,
    /// When the run started (wall clock).
    pub started: std::time::Instant,
}

/// The flow held frozen over a flow step's DEM substeps (PAPER.md): its velocity in physical
/// space and the interpolator onto grain centres.
#[derive(Resource)]
pub struct FrozenFlow {
    /// u at the cell centres (m/s).
    pub u: Vec<f64>,
    /// v at the cell centres (m/s).
    pub v: Vec<f64>,
    /// w on the faces (m/s).
    pub w: Vec<f64>,
    /// The stencils onto grain centres.
    pub interpolator: crate::coupling::interpolation::VelocityInterpolator,
    /// True when the field is new (every grain is interpolated again).
    pub fresh: bool,
    /// Within a flow step, a grain is interpolated again once it has moved farther than this
    /// from where it last was (m): `flow.interpolation_tolerance` × the smallest grid spacing.
    pub tolerance: f64,
    /// The field frozen before this one and the flow step between them, for ∂u/∂t; kept only
    /// when a force needs the fluid acceleration.
    pub previous: Option<[Vec<f64>; 3]>,
    /// Δt between `previous` and this field (s).
    pub flow_step: f64,
}

/// The constants the hydrodynamic forces read: the fluid's and the grain's.
#[derive(Resource, Clone, Copy, Debug)]
pub struct HydrodynamicConstants {
    /// ρ_f (kg/m³).
    pub density: f64,
    /// ν (m²/s).
    pub kinematic_viscosity: f64,
    /// d (m).
    pub grain_diameter: f64,
}

/// When the next flow step is due: DEM substeps left in the current flow step, and how the
/// next flow step's substep count is chosen.
#[derive(Resource, Clone, Copy, Debug)]
pub struct CouplingClock {
    /// Substeps left in this flow step.
    pub substeps_left: u64,
    /// Substeps of the current flow step (Δt = substeps × Δt_p).
    pub substeps: u64,
    /// The flow's step rule, quantised to whole DEM steps.
    pub rule: crate::flow::solver::StepRule,
    /// Flow steps done.
    pub flow_steps: u64,
}

/// The grains' feedback on the flow (PAPER.md Eq. 3), summed over the DEM substeps of the
/// current flow step as an impulse per unit fluid mass and volume (m/s) on the staggered grid;
/// handed to the next flow step as its body force.
#[derive(Resource)]
pub struct Feedback {
    /// The grid and its node volumes.
    pub grid: crate::coupling::deposit::FeedbackGrid,
    /// x impulse per node (m/s).
    pub fx: Vec<f64>,
    /// y impulse per node (m/s).
    pub fy: Vec<f64>,
    /// z impulse per face node (m/s).
    pub fz: Vec<f64>,
    /// Scratch for the body force handed to the flow (allocated once).
    pub force: [Vec<f64>; 3],
}

/// The control plane of a coupled run: each grain's unwrapped x, and the count of downstream
/// crossings in the current flow step; `counts` holds one entry per completed flow step
/// (its end time and s), so S(t) is their running sum.
#[derive(Resource, Clone, Debug)]
pub struct ControlPlane {
    /// x of the plane (m).
    pub plane: f64,
    /// Crossings are counted from this time on (`flow.statistics_from`).
    pub from: f64,
    /// Box length (m).
    pub lx: f64,
    /// Per kernel slot: the unwrapped and the wrapped x at the last count.
    pub unwrapped: Vec<f64>,
    /// Wrapped x at the last count (m).
    pub wrapped: Vec<f64>,
    /// Crossings in the current flow step.
    pub current: u64,
    /// (end time, crossings) of each flow step.
    pub counts: Vec<(f64, u64)>,
}

/// The online transport statistics of a coupled run (`analysis::online`).
#[derive(Resource)]
pub struct TransportStatistics {
    /// The accumulators.
    pub statistics: crate::analysis::online::OnlineStatistics,
    /// Sampled from this time on (`flow.statistics_from`).
    pub from: f64,
}

/// Subsampled trajectories of chosen grains: their slots, and per record time the unwrapped
/// position and the velocity of each.
#[derive(Resource, Clone, Debug, Default)]
pub struct TrajectoryRecord {
    /// Scene rows of the grains, and their kernel slots.
    pub grains: Vec<u32>,
    /// Their kernel slots.
    pub slots: Vec<usize>,
    /// Flow steps between records.
    pub every: u64,
    /// Record times (s).
    pub times: Vec<f64>,
    /// [record][grain][X, y, z, u, v, w].
    pub samples: Vec<[f64; 6]>,
}

/// `time.until_stationary` of a coupled run: the rule's settings, and once it holds over a long
/// enough span, where the transient ended and when that was judged, which ends the run.
#[derive(Resource, Clone, Debug)]
pub struct StationaryEnd {
    /// The scene's setting.
    pub until: crate::scene::UntilStationary,
    /// (end of the transient, time of the judgement) (s), once the run may end.
    pub reached: Option<(f64, f64)>,
    /// The last judgement of a record long enough to judge: its time and where the transient
    /// ended then, if the rule held (for the progress line).
    pub last: Option<(f64, Option<f64>)>,
    /// The record as the rule reads it: times, activity and crossings per flow step (scratch,
    /// kept so that a judgement allocates nothing once they have grown).
    pub record: [Vec<f64>; 3],
    /// The flow's series as the rule reads it: times, U and G per series row (scratch, likewise).
    pub flow_record: [Vec<f64>; 3],
}
