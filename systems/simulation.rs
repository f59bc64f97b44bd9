//! The headless API: build a run from a scene, step it, read its state, write its file.
//!
//! One `Simulation` for every scene: it is assembled from the plugins the scene needs
//! (`plugins::plugins_for`) and runs the stages of `schedule` in the method's order.
//!
//! ```no_run
//! let mut sim = bedload::systems::simulation::Simulation::from_scene_file("scenes/single_bounce.ron".as_ref()).unwrap();
//! sim.run_until(0.01).unwrap();
//! println!("{} steps, t = {} s", sim.clock().step, sim.clock().time);
//! ```

use super::components::*;
use super::measure_series::series_row;
use super::plugins::{flow_header, plugins_for, Assembly};
use super::resources::*;
use super::saved_state::SavedState;
use super::schedule::{Phase, Registrations};
use super::write_flow_fields::{close_flow_record, write_field_in, write_flow_series};
use super::write_snapshots::write_snapshot_now;
use crate::checkpoint::{check_run_file, check_same_scene, Checkpoint, CheckpointError};
use crate::flow::output::FlowFile;
use crate::flow::solver::ChannelFlow;
use crate::output::{partial_path, publish, OutputError, RunFile, RunHeader};
use crate::ranks::Ranks;
use crate::scene::{Scene, SceneError};
use crate::setup::Derived;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemState;
use glam::DVec3;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

#[derive(Debug, thiserror::Error)]
/// Why a simulation could not be built or resumed.
pub enum SetupError {
    #[error(transparent)]
    /// The scene is invalid.
    Scene(#[from] SceneError),
    #[error(transparent)]
    /// The run file cannot be written.
    Output(#[from] OutputError),
    #[error("schedule: {0}")]
    /// The schedule or the worker threads cannot be built.
    Schedule(String),
    #[error("{path}: cannot resume from this checkpoint: {message}")]
    /// The checkpoint does not fit this scene.
    Resume {
        /// The checkpoint.
        path: PathBuf,
        /// Why it does not fit.
        message: String,
    },
    #[error("{0}")]
    /// The run cannot be split over the ranks it was started on.
    Ranks(String),
}

/// When a run writes its checkpoint: every so many DEM steps (runs with grains) or at
/// multiples of the interval in simulated time (flow-only runs, whose step varies).
#[derive(Clone, Debug)]
enum CheckpointDue {
    Steps(u64),
    Time { interval: f64, next: f64 },
}

/// Where and how often a run writes its checkpoint.
#[derive(Clone, Debug)]
pub struct CheckpointPlan {
    /// The checkpoint file.
    pub path: PathBuf,
    due: CheckpointDue,
}

impl CheckpointPlan {
    fn due(&mut self, step: u64, time: f64) -> bool {
        match &mut self.due {
            CheckpointDue::Steps(every) => step.is_multiple_of(*every),
            CheckpointDue::Time { interval, next } => {
                let due = time >= *next;
                if due {
                    *next += *interval;
                }
                due
            }
        }
    }
}

/// The grains, or a force's setting, may have been changed between two runs (a test that
/// throws a grain or ramps a force), where neither the rows the last substep visited
/// (`ActiveRows`) nor what idle grains keep can see it: the first substep of a run evaluates
/// every grain, which finds every change.
fn visit_every_grain_once(world: &mut World) {
    // A rank of a split run visits its own grains only, always.
    let split = world.contains_resource::<SplitGrains>();
    if let Some(mut active) = world.get_resource_mut::<ActiveRows>().filter(|_| !split) {
        active.sparse = false;
    }
    if let Some(mut quiescence) = world.get_resource_mut::<QuiescenceState>() {
        quiescence.kept_forces_current = false;
    }
}

/// The checkpoint file of a run file: `run.h5` → `run.checkpoint.h5`.
pub fn checkpoint_path_for(output: &Path) -> PathBuf {
    let stem = output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    output.with_file_name(format!("{stem}.checkpoint.h5"))
}

/// Grain state in scene order.
#[derive(Clone, Debug, PartialEq)]
pub struct GrainState {
    /// m, by scene row.
    pub positions: Vec<DVec3>,
    /// m/s, by scene row.
    pub velocities: Vec<DVec3>,
    /// rad/s, by scene row.
    pub angular_velocities: Vec<DVec3>,
}

/// The stages of one step, built from the plugins' systems (see `schedule`).
struct Stages {
    /// `FlowSolve`, once per flow step (scenes with a flow).
    flow_step: Option<Schedule>,
    /// One DEM substep (scenes with grains).
    substep: Option<Schedule>,
    /// `Deposit → Measure → Output`, once per flow step.
    flow_step_end: Schedule,
}

impl Stages {
    fn new(systems: &Registrations, world: &mut World) -> Result<Stages, SetupError> {
        let mut build = |phases: &[Phase]| -> Result<Schedule, SetupError> {
            let mut schedule = systems.schedule(phases);
            schedule.initialize(world).map_err(|e| SetupError::Schedule(format!("{e:?}")))?;
            Ok(schedule)
        };
        Ok(Stages {
            flow_step: if systems.has_any(&Phase::FLOW_STEP) { Some(build(&Phase::FLOW_STEP)?) } else { None },
            substep: if systems.has_any(&Phase::SUBSTEP) { Some(build(&Phase::SUBSTEP)?) } else { None },
            flow_step_end: build(&Phase::FLOW_STEP_END)?,
        })
    }

    /// One step of the finest clock: a DEM substep (with the flow step it opens or closes,
    /// when it does), or a flow step when there are no grains.
    fn step(&mut self, world: &mut World) {
        let Some(substep) = self.substep.as_mut() else {
            if let Some(flow) = self.flow_step.as_mut() {
                flow.run(world);
            }
            self.flow_step_end.run(world);
            return;
        };
        let coupled = self.flow_step.is_some();
        if coupled && substeps_left(world) == 0 {
            self.flow_step.as_mut().expect("coupled").run(world);
            if world.resource::<FlowHealth>().failure.is_some() {
                return;
            }
        }
        substep.run(world);
        if !coupled || substeps_left(world) == 0 {
            self.flow_step_end.run(world);
        }
    }
}

fn substeps_left(world: &World) -> u64 {
    world.resource::<CouplingClock>().substeps_left
}

/// A run of one scene: the world its plugins built and the stages that step it.
pub struct Simulation {
    /// Every entity and resource of the run (public for tests and tools).
    pub world: World,
    stages: Stages,
    /// Every plugin's systems by phase, kept to lay them out one phase at a time (`profile_steps`).
    systems: Registrations,
    saved: SavedState,
    /// The run's own workers: every parallel kernel runs inside it, so that a step loop
    /// pays no hand-off between the caller's thread and the pool.
    pool: rayon::ThreadPool,
    /// The scene as parsed.
    pub scene: Scene,
    /// The scene's text (stored in the run file and checkpoints).
    pub scene_text: String,
    /// The scene's file.
    pub scene_path: PathBuf,
    /// The DEM's derived constants (scenes with grains).
    pub derived: Option<Derived>,
    /// Where and when checkpoints are written (`plan_checkpoints`).
    pub checkpoints: Option<CheckpointPlan>,
    /// Set (to the signal's number) by a signal handler: the run stops after the step.
    stop: Option<Arc<AtomicUsize>>,
    /// The ranks the run is split over (`distribute`; one unless started by mpirun).
    ranks: Ranks,
}

fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, SetupError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    builder.build().map_err(|e| SetupError::Schedule(format!("cannot start the worker threads: {e}")))
}

type SeriesQuery<'w, 's> = Query<'w, 's, (&'static GrainIndex, &'static Velocity, &'static AngularVelocity, &'static Mass)>;
type SeriesParams = (Res<'static, Clock>, Res<'static, ContactState>, ResMut<'static, Series>, SeriesQuery<'static, 'static>);
type SnapshotQuery<'w, 's> = Query<'w, 's, (&'static GrainId, &'static Position, &'static Velocity, &'static AngularVelocity)>;

/// On several ranks, every rank stops when one does, with that rank's failure (the highest
/// failing rank's, when several fail in the same step): only rank 0 writes files, and a signal
/// may reach the ranks in different steps.
fn agree(ranks: Ranks, outcome: Result<(), RunFailure>) -> Result<(), RunFailure> {
    if ranks.size == 1 {
        return outcome;
    }
    let failed = ranks.max(if outcome.is_err() { ranks.rank as u64 + 1 } else { 0 });
    if failed == 0 {
        return Ok(());
    }
    let from = failed as usize - 1;
    let mine = outcome.err();
    let mut numbers = mine.as_ref().map_or([0.0; 3], |f| [f.step as f64, f.time, f.grain as f64]);
    ranks.broadcast(from, &mut numbers);
    let mut text = mine.map(|f| format!("{}\n{}", f.entity, f.what)).unwrap_or_default();
    ranks.broadcast_text(from, &mut text);
    let (entity, what) = text.split_once('\n').unwrap_or(("-", &text));
    let what = if from == 0 { what.to_string() } else { format!("on rank {from}: {what}") };
    Err(RunFailure { step: numbers[0] as u64, time: numbers[1], grain: numbers[2] as u32, entity: entity.into(), what })
}

fn failure_of(world: &World, entity: &str, what: String) -> RunFailure {
    let (step, time) = finest_clock(world);
    RunFailure { step, time, grain: 0, entity: entity.into(), what }
}

/// Steps and simulated time of the finest clock: the DEM's, else the flow's.
fn finest_clock(world: &World) -> (u64, f64) {
    match world.get_resource::<Clock>() {
        Some(c) => (c.step, c.time),
        None => {
            let s = &world.resource::<FlowField>().solver;
            (s.step, s.time)
        }
    }
}

impl Simulation {
    /// The simulation of the scene file at `path`.
    pub fn from_scene_file(path: &Path) -> Result<Simulation, SetupError> {
        let (scene, text) = Scene::from_file(path)?;
        Simulation::new(scene, text, path)
    }

    /// The simulation of scene text; `path` names it in messages and resolves relative paths.
    pub fn from_scene_text(text: &str, path: &Path) -> Result<Simulation, SetupError> {
        let scene = Scene::from_str(text, path)?;
        Simulation::new(scene, text.to_string(), path)
    }

    /// A run of a parsed scene; `text` is its source, for locating fields in messages.
    pub fn new(scene: Scene, text: String, path: &Path) -> Result<Simulation, SetupError> {
        crate::setup::checks::fits_in_memory(&scene, path, &text)?;
        let pool = thread_pool(None)?;
        let mut a = Assembly {
            world: World::new(),
            systems: Registrations::default(),
            saved: SavedState::default(),
            scene: &scene,
            text: &text,
            path,
            pool: &pool,
            derived: None,
        };
        let plugins = plugins_for(&scene);
        if plugins.is_empty() {
            return Err(a.invalid("grains", "none".into(), "a scene needs grains, a flow or both".into()).into());
        }
        for plugin in plugins {
            plugin.build(&mut a)?;
        }
        let Assembly { mut world, systems, saved, derived, .. } = a;
        let stages = Stages::new(&systems, &mut world)?;
        if derived.is_some() {
            // The first step needs the forces of the initial state.
            let mut evaluate = systems.schedule(&Phase::FORCES);
            evaluate.initialize(&mut world).map_err(|e| SetupError::Schedule(format!("{e:?}")))?;
            pool.install(|| evaluate.run(&mut world));
        }
        let mut sim = Simulation {
            world,
            stages,
            systems,
            saved,
            pool,
            scene,
            scene_text: text,
            scene_path: path.to_path_buf(),
            derived,
            checkpoints: None,
            stop: None,
            ranks: Ranks::SINGLE,
        };
        if sim.has_grains() {
            sim.push_series_row();
            if let Some(f) = sim.world.resource_mut::<Health>().failure.take() {
                return Err(SceneError::invalid(
                    path,
                    &sim.scene_text,
                    "grains.placement",
                    f.to_string(),
                    "the initial state must be valid",
                )
                .into());
            }
        }
        Ok(sim)
    }

    /// Split the run over `ranks` (issue 13): the flow (`flow::split`) and the grains
    /// (`grain_split`). Every rank builds the same simulation from the same scene (or
    /// checkpoint) and then calls this; only rank 0 should open the output.
    pub fn distribute(&mut self, ranks: Ranks) -> Result<(), SetupError> {
        if ranks.size == 1 {
            return Ok(());
        }
        if let Some(mut flow) = self.world.get_resource_mut::<FlowField>() {
            flow.solver.distribute(ranks).map_err(|e| SetupError::Ranks(format!("{}: {e}", self.scene_path.display())))?;
        }
        if self.has_grains() {
            let n = self.world.resource::<ContactState>().positions.len();
            self.world.insert_resource(SplitGrains(crate::grain_split::GrainSplit::new(ranks, n)));
            self.world.insert_resource(ActiveRows::default());
            // The split of the current lists; from here on each rank visits its own grains.
            use bevy_ecs::system::RunSystemOnce;
            self.world.run_system_once(super::split_grains::split_grains).map_err(|e| SetupError::Schedule(format!("{e:?}")))?;
        }
        self.ranks = ranks;
        Ok(())
    }

    /// The ranks the run is split over.
    pub fn ranks(&self) -> Ranks {
        self.ranks
    }

    /// Whether the scene has grains (else it is flow-only).
    pub fn has_grains(&self) -> bool {
        self.derived.is_some()
    }

    /// The run of the scene at `scene_path` continued from a checkpoint it wrote: the same
    /// bits as if it had never stopped. Only the duration and the checkpoint interval of the
    /// scene may have changed since.
    pub fn resume(scene_path: &Path, checkpoint: &Path) -> Result<Simulation, SetupError> {
        let mut sim = Simulation::from_scene_file(scene_path)?;
        let fail = |message: String| SetupError::Resume { path: checkpoint.to_path_buf(), message };
        let c = Checkpoint::read(checkpoint).map_err(|e| fail(e.to_string()))?;
        check_same_scene(&c, &sim.scene, scene_path).map_err(fail)?;
        let Simulation { world, pool, saved, .. } = &mut sim;
        pool.install(|| saved.restore(world, &c)).map_err(|e| fail(e.to_string()))?;
        Ok(sim)
    }

    /// Write the whole state to `path` now (atomically).
    pub fn write_checkpoint(&mut self, path: &Path) -> Result<(), CheckpointError> {
        share_whole_state(&mut self.world);
        if !self.ranks.is_root() {
            return Ok(());
        }
        let output = self.output_path().map(|p| p.display().to_string()).unwrap_or_default();
        checkpoint_of(&mut self.world, &self.saved, &self.scene_text, &output).write(path)
    }

    /// Checkpoints at the scene's `output.checkpoint_interval` (if any) to `path`.
    pub fn plan_checkpoints(&mut self, path: PathBuf) {
        let time = self.time();
        let dem_step = self.derived.as_ref().map(|d| d.dem_step);
        self.checkpoints = self.scene.output.checkpoint_interval.map(|t| CheckpointPlan {
            path,
            due: match dem_step {
                Some(dt) => CheckpointDue::Steps(((t / dt).round() as u64).max(1)),
                None => CheckpointDue::Time { interval: t, next: ((time / t).floor() + 1.0) * t },
            },
        });
    }

    /// Go on writing the file of the run this one resumes: the snapshots and fields after the
    /// checkpoint are removed, and the records (series, statistics) are rewritten whole.
    pub fn reopen_output(&mut self, path: &Path) -> Result<(), SetupError> {
        check_run_file(path, &self.scene).map_err(|message| SetupError::Resume { path: path.to_path_buf(), message })?;
        if !self.has_grains() {
            let file = hdf5::File::open_rw(path).map_err(|source| OutputError { path: path.to_path_buf(), source })?;
            let step = self.solver().step;
            self.world.resource_mut::<FlowRecord>().file = Some(FlowFile::reopen(file, path, step, false)?);
            write_records(&mut self.world, "running")?;
            return Ok(());
        }
        let file = RunFile::reopen(path, self.clock().step)?;
        if self.world.contains_resource::<FlowRecord>() {
            // In the middle of a flow step the solver is already at its end, whose field the
            // flow step's end writes.
            let mid_step = self.world.resource::<CouplingClock>().substeps_left > 0;
            let step = self.solver().step - mid_step as u64;
            self.world.resource_mut::<FlowRecord>().file = Some(FlowFile::reopen(file.handle(), path, step, true)?);
        }
        self.world.resource_mut::<Output>().file = Some(file);
        write_records(&mut self.world, "running")?;
        Ok(())
    }

    /// Write the run to `path`: the header and the initial snapshot and field now, the rest as
    /// it runs. The file is set up under `<path>.partial` and moved to `path` once that has
    /// worked, so that a failed set-up leaves an earlier file at `path` whole.
    pub fn open_output(&mut self, path: &Path) -> Result<(), SetupError> {
        let opened = self.open_partial_output(path).and_then(|_| publish(&partial_path(path), path).map_err(SetupError::from));
        if opened.is_err() {
            if let Some(mut record) = self.world.get_resource_mut::<FlowRecord>() {
                record.file = None;
            }
            if let Some(mut output) = self.world.get_resource_mut::<Output>() {
                output.file = None;
            }
            let _ = std::fs::remove_file(partial_path(path));
        }
        opened
    }

    fn open_partial_output(&mut self, path: &Path) -> Result<(), SetupError> {
        if !self.has_grains() {
            let header = flow_header(self.solver(), &self.scene, &self.scene_text);
            let file = FlowFile::create(path, &header)?;
            self.world.resource_mut::<FlowRecord>().file = Some(file);
            write_field_in(&mut self.world, &self.pool);
            write_records(&mut self.world, "running")?;
            return Ok(());
        }
        let state = self.world.resource::<ContactState>();
        let in_scene_order = |by_slot: &[f64]| {
            let mut v = vec![0.0; by_slot.len()];
            state.ids.iter().zip(by_slot).for_each(|(&id, &x)| v[id as usize] = x);
            v
        };
        let (radii, masses) = (in_scene_order(&state.radii), in_scene_order(&state.masses));
        let header = RunHeader {
            scene_text: &self.scene_text,
            scene_name: &self.scene.name,
            dem_step: self.clock().dem_step,
            seed: self.scene.seed,
            bed_centres: &state.bed.centres,
            bed_radii: &state.bed.radii,
            radii: &radii,
            masses: &masses,
            domain: [self.scene.domain.lx, self.scene.domain.ly, self.scene.domain.lz],
            grain_diameter: self.scene.grains_spec().diameter,
            grain_density: self.scene.grains_spec().density,
        };
        let file = RunFile::create(path, &header)?;
        if self.world.contains_resource::<FlowRecord>() {
            let flow = FlowFile::attach(file.handle(), path, &flow_header(self.solver(), &self.scene, &self.scene_text))?;
            self.world.resource_mut::<FlowRecord>().file = Some(flow);
            write_field_in(&mut self.world, &self.pool);
        }
        self.world.resource_mut::<Output>().file = Some(file);
        self.write_snapshot();
        write_records(&mut self.world, "running")?;
        Ok(())
    }

    fn write_snapshot(&mut self) {
        let mut state: SystemState<(Res<Clock>, ResMut<Output>, SnapshotQuery)> = SystemState::new(&mut self.world);
        let (clock, mut output, grains) = state.get_mut(&mut self.world).expect("resources are inserted at setup");
        write_snapshot_now(&clock, &mut output, &grains);
    }

    fn push_series_row(&mut self) {
        let quiescent = self.world.get_resource::<QuiescenceState>().map_or(0, |q| q.count);
        let mut state: SystemState<SeriesParams> = SystemState::new(&mut self.world);
        let (clock, contact, mut series, grains) = state.get_mut(&mut self.world).expect("resources are inserted at setup");
        let row = series_row(&clock, &contact, &mut series, &grains, quiescent);
        if series.rows.last().map(|r| r.step) != Some(row.step) {
            series.rows.push(row);
        }
    }

    /// Stop after the step in which `flag` becomes non-zero (a signal handler sets it to the
    /// signal's number); the run then returns a failure with entity "signal".
    pub fn stop_on(&mut self, flag: Arc<AtomicUsize>) {
        self.stop = Some(flag);
    }

    /// The signal that stopped the run (see `stop_on`), if one did.
    pub fn stopped_by(&self) -> Option<i32> {
        self.stop.as_ref().map(|f| f.load(Ordering::Relaxed) as i32).filter(|&s| s != 0)
    }

    /// Steps of the finest clock done so far (DEM steps; flow steps without grains).
    pub fn run_steps_done(&self) -> u64 {
        finest_clock(&self.world).0
    }

    /// Use `threads` workers from now on (default: one per core). Results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), SetupError> {
        self.pool = thread_pool(Some(threads))?;
        Ok(())
    }

    /// Worker threads in use.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// One step of the finest clock (a DEM step, or a flow step when there are no grains). On
    /// failure the state is that at the end of the failed step.
    pub fn step(&mut self) -> Result<(), RunFailure> {
        self.run_steps(1)
    }

    /// `steps` steps of the finest clock, or fewer if one fails.
    pub fn run_steps(&mut self, steps: u64) -> Result<(), RunFailure> {
        let target = finest_clock(&self.world).0 + steps;
        self.advance(|world| finest_clock(world).0 < target, u64::MAX, |_| {})
    }

    /// Step until the simulated time reaches `time`: to within half a DEM step, or by the
    /// flow step that passes it when there are no grains.
    pub fn run_until(&mut self, time: f64) -> Result<(), RunFailure> {
        self.advance(until(time, self.derived.as_ref()), u64::MAX, |_| {})
    }

    /// Run the scene's duration; `progress` sees the world every `every` steps.
    pub fn run(&mut self, every: u64, progress: impl FnMut(&World) + Send) -> Result<(), RunFailure> {
        self.advance(until(self.scene.time.duration, self.derived.as_ref()), every, progress)
    }

    fn advance(
        &mut self,
        go_on: impl Fn(&World) -> bool + Send + Sync,
        every: u64,
        mut progress: impl FnMut(&World) + Send,
    ) -> Result<(), RunFailure> {
        let Simulation { world, stages, saved, pool, checkpoints, scene_text, stop, ranks, .. } = self;
        visit_every_grain_once(world);
        pool.install(|| {
            while go_on(world) {
                stages.step(world);
                let (step, time) = finest_clock(world);
                let outcome = (|| {
                    if let Some(f) = world.get_resource::<Health>().and_then(|h| h.failure.clone()) {
                        return Err(f);
                    }
                    if let Some(f) = world.get_resource::<FlowHealth>().and_then(|h| h.failure.clone()) {
                        return Err(failure_of(world, "flow", f.to_string()));
                    }
                    if let Some(what) = world.get_resource_mut::<FlowRecord>().and_then(|mut r| r.error.take()) {
                        return Err(failure_of(world, "flow", what));
                    }
                    if let Some(what) = world.get_resource_mut::<Output>().and_then(|mut o| o.error.take()) {
                        return Err(failure_of(world, "output", what));
                    }
                    // A snapshot or field written in this step takes the records with it; so does a
                    // checkpoint, so that the run file can be read up to it while the run goes on.
                    let records_due = take_records_due(world);
                    let checkpoint = checkpoints.as_mut().and_then(|p| p.due(step, time).then(|| p.path.clone()));
                    if let Some(path) = &checkpoint {
                        share_whole_state(world);
                        if ranks.is_root() {
                            let output = output_path_of(world).map(|p| p.display().to_string()).unwrap_or_default();
                            checkpoint_of(world, saved, scene_text, &output)
                                .write(path)
                                .map_err(|e| failure_of(world, "output", e.to_string()))?;
                        }
                    }
                    if records_due || checkpoint.is_some() {
                        write_records(world, "running").map_err(|e| failure_of(world, "output", e.to_string()))?;
                    }
                    if step % every.max(1) == 0 {
                        progress(world);
                    }
                    if let Some(signal) = stop.as_ref().map(|f| f.load(Ordering::Relaxed)).filter(|&s| s != 0) {
                        return Err(failure_of(world, "signal", format!("interrupted (signal {signal})")));
                    }
                    Ok(())
                })();
                agree(*ranks, outcome)?;
            }
            Ok(())
        })
    }

    /// Run `steps` DEM steps with each phase as its own schedule (the same systems in the same
    /// order) and return the wall seconds spent in each phase: the cost split of `bedload
    /// bench`.
    pub fn profile_steps(&mut self, steps: u64) -> Result<Vec<(String, f64)>, RunFailure> {
        let setup_failure = |e: String| RunFailure { step: 0, time: 0.0, grain: 0, entity: "-".into(), what: e };
        let mut parts = Vec::new();
        for phase in Phase::FLOW_STEP.iter().chain(&Phase::SUBSTEP).chain(&Phase::FLOW_STEP_END) {
            let mut schedule = self.systems.schedule(&[*phase]);
            schedule.initialize(&mut self.world).map_err(|e| setup_failure(format!("{e:?}")))?;
            parts.push((*phase, schedule));
        }
        let coupled = self.world.contains_resource::<CouplingClock>();
        let mut seconds = vec![0.0; parts.len()];
        visit_every_grain_once(&mut self.world);
        let Simulation { world, pool, .. } = self;
        pool.install(|| {
            for _ in 0..steps {
                for ((phase, schedule), total) in parts.iter_mut().zip(&mut seconds) {
                    let due = match *phase {
                        Phase::FlowSolve => coupled && substeps_left(world) == 0,
                        p if Phase::FLOW_STEP_END.contains(&p) => !coupled || substeps_left(world) == 0,
                        _ => true,
                    };
                    if due {
                        let started = std::time::Instant::now();
                        schedule.run(world);
                        *total += started.elapsed().as_secs_f64();
                    }
                }
                if let Some(f) = world.resource::<Health>().failure.clone() {
                    return Err(f);
                }
            }
            Ok(())
        })?;
        Ok(parts.iter().map(|(phase, _)| format!("{phase:?}")).zip(seconds).collect())
    }

    /// Close the run: a last series row, snapshot and field, and the status ("complete" or why
    /// it stopped). The file is valid whatever the status.
    pub fn finish(&mut self, status: &str) -> Result<(), OutputError> {
        // A split run's closing row and snapshot need every grain's state on every rank.
        super::sync_split_grains::sync_grains(&mut self.world, false);
        // A complete run leaves its final state (before the closing rows, snapshot and field,
        // which a continued run does not have), so that a longer duration can resume it.
        if let Some(plan) = self.checkpoints.clone().filter(|_| status == "complete") {
            self.write_checkpoint(&plan.path)
                .map_err(|e| OutputError { path: plan.path.clone(), source: hdf5::Error::from(e.to_string()) })?;
        }
        if self.has_grains() {
            self.push_series_row();
            let snapshots = self.world.resource::<Output>().file.as_ref().map(|f| f.snapshot_count());
            if let Some(before) = snapshots {
                let every = self.world.resource::<Output>().snapshot_every;
                let step = self.clock().step;
                if every == 0 || !step.is_multiple_of(every) {
                    self.write_snapshot();
                    // A closing snapshot that could not be written (a full disk) is left out;
                    // the status says why the run stopped.
                    self.world.resource_mut::<Output>().error = None;
                    if let Some(file) = self.world.resource::<Output>().file.as_ref().filter(|f| f.snapshot_count() > before) {
                        file.mark_last_closing()?;
                    }
                }
            }
        }
        if self.world.contains_resource::<FlowRecord>() {
            close_flow_record(&mut self.world, &self.pool);
        }
        write_records(&mut self.world, status)
    }

    /// Where the transient ended and when that was judged (s), if `time.until_stationary`
    /// has ended the run.
    pub fn stationary_end(&self) -> Option<(f64, f64)> {
        self.world.get_resource::<StationaryEnd>().and_then(|e| e.reached)
    }

    /// The DEM clock (scenes with grains).
    pub fn clock(&self) -> Clock {
        self.world.resource::<Clock>().clone()
    }

    /// Simulated time now (s).
    pub fn time(&self) -> f64 {
        finest_clock(&self.world).1
    }

    /// The grains' time series (scenes with grains).
    pub fn series(&self) -> &Series {
        self.world.resource::<Series>()
    }

    /// Contact arrays, lists and bed (scenes with grains).
    pub fn contact_state(&self) -> &ContactState {
        self.world.resource::<ContactState>()
    }

    /// The flow solver (scenes with a flow).
    pub fn solver(&self) -> &ChannelFlow {
        &self.world.resource::<FlowField>().solver
    }

    /// The flow's record (scenes with a flow).
    pub fn record(&self) -> &FlowRecord {
        self.world.resource::<FlowRecord>()
    }

    /// The run file, once open.
    pub fn output_path(&self) -> Option<&Path> {
        output_path_of(&self.world)
    }

    /// The kernel slot of the grain with this `GrainId` (its row in the scene).
    pub fn slot_of(&self, id: usize) -> usize {
        self.contact_state().ids.iter().position(|&s| s as usize == id).expect("a grain of the scene")
    }

    /// The grain state in scene order (by `GrainId`).
    pub fn grains(&mut self) -> GrainState {
        let n = self.world.resource::<ContactState>().positions.len();
        let mut s =
            GrainState { positions: vec![DVec3::ZERO; n], velocities: vec![DVec3::ZERO; n], angular_velocities: vec![DVec3::ZERO; n] };
        let mut q = self.world.query::<(&GrainId, &Position, &Velocity, &AngularVelocity)>();
        for (i, x, v, w) in q.iter(&self.world) {
            s.positions[i.0 as usize] = x.0;
            s.velocities[i.0 as usize] = v.0;
            s.angular_velocities[i.0 as usize] = w.0;
        }
        s
    }

    /// Total kinetic energy (translation + rotation) of the grains now (J).
    pub fn kinetic_energy(&mut self) -> f64 {
        let s = self.grains();
        let d = self.derived.as_ref().expect("a scene with grains");
        let (m, i) = (d.mass, d.inertia);
        s.velocities.iter().zip(&s.angular_velocities).map(|(v, w)| 0.5 * m * v.length_squared() + 0.5 * i * w.length_squared()).sum()
    }
}

/// The condition to go on until simulated `time`: a DEM step count, or the flow's time; a
/// coupled run with `time.until_stationary` also ends once the rule holds over its span.
fn until(time: f64, derived: Option<&Derived>) -> impl Fn(&World) -> bool + Send + Sync {
    let target = derived.map(|d| (time / d.dem_step).round() as u64);
    move |world| match target {
        Some(step) => world.resource::<Clock>().step < step && world.get_resource::<StationaryEnd>().is_none_or(|e| e.reached.is_none()),
        None => world.resource::<FlowField>().solver.time < time * (1.0 - 1e-12),
    }
}

fn output_path_of(world: &World) -> Option<&Path> {
    match world.get_resource::<Output>() {
        Some(o) => o.file.as_ref().map(|f| f.path()),
        None => world.get_resource::<FlowRecord>().and_then(|r| r.file.as_ref()).map(|f| f.path()),
    }
}

/// Whether a snapshot or a field was written in the last step (and clear that).
fn take_records_due(world: &mut World) -> bool {
    let grains = world.get_resource_mut::<Output>().is_some_and(|mut o| std::mem::take(&mut o.records_due));
    let flow = world.get_resource_mut::<FlowRecord>().is_some_and(|mut r| std::mem::take(&mut r.records_due));
    grains || flow
}

/// The checkpoint of the run now: every registered state, one loop.
/// On several ranks, the whole flow state to every rank before a checkpoint (`flow::split`);
/// every rank calls it at the same step.
fn share_whole_state(world: &mut World) {
    if let Some(mut flow) = world.get_resource_mut::<FlowField>() {
        flow.solver.share_state();
    }
    super::sync_split_grains::sync_grains(world, true);
    super::sync_split_grains::sync_kept(world);
}

fn checkpoint_of(world: &mut World, saved: &SavedState, scene_text: &str, output: &str) -> Checkpoint {
    let (step, time) = finest_clock(world);
    let mut c = Checkpoint { scene: scene_text.into(), step, time, output: output.into(), ..Default::default() };
    saved.save(world, &mut c);
    c
}

/// The records a run keeps in memory, rewritten whole into its file with `status`: the grains'
/// time series and, with a flow, the flow series and profiles and (coupled) the control-plane
/// counts, the transport statistics and the trajectories.
fn write_records(world: &mut World, status: &str) -> Result<(), OutputError> {
    if world.contains_resource::<Output>() {
        world.resource_scope(|world, mut output: Mut<Output>| match output.file.as_mut() {
            Some(file) => file.write_series(&world.resource::<Series>().rows, status),
            None => Ok(()),
        })?;
    }
    let Some(file) = world.get_resource::<FlowRecord>().and_then(|r| r.file.as_ref()) else { return Ok(()) };
    if let Some(plane) = world.get_resource::<ControlPlane>() {
        file.write_crossings(plane.plane, &plane.counts)?;
        file.write_statistics(&world.resource::<TransportStatistics>().statistics, &world.resource::<ContactState>().ids)?;
        if let Some((from, judged_at)) = world.get_resource::<StationaryEnd>().and_then(|e| e.reached) {
            file.write_stationary_end(from, judged_at)?;
        }
        if let Some(t) = world.get_resource::<TrajectoryRecord>() {
            file.write_trajectories(&t.grains, &t.times, &t.samples)?;
        }
    }
    write_flow_series(world, status)
}
