//! The headless API: build a run from a scene, step it, read its state, write its file.
//!
//! ```no_run
//! let mut sim = bedload::systems::simulation::Simulation::from_scene_file("scenes/single_bounce.ron".as_ref()).unwrap();
//! sim.run_until(0.01).unwrap();
//! println!("{} steps, t = {} s", sim.clock().step, sim.clock().time);
//! ```

use super::components::*;
use super::flow_simulation::{build_flow, flow_header, flow_record};
use super::measure_series::series_row;
use super::resources::*;
use super::schedule::{dem_step_schedule, force_evaluation_schedule};
use super::write_flow_fields::{close_flow_record, write_field_in, write_flow_series};
use super::write_snapshots::write_snapshot_now;
use crate::coupling::deposit::FeedbackGrid;
use crate::coupling::interpolation::VelocityInterpolator;
use crate::coupling::statistics::OnlineStatistics;
use crate::flow::grid::Top;
use crate::flow::output::FlowFile;
use crate::neighbours::NeighbourLists;
use crate::output::{OutputError, RunFile, RunHeader};
use crate::scene::Coupling;
use crate::scene::{Scene, SceneError};
use crate::setup::{build_bed, largest_initial_overlap, place_grains, Derived};
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemState;
use glam::DVec3;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("schedule: {0}")]
    Schedule(String),
    #[error("{path}: cannot resume from this checkpoint: {message}")]
    Resume { path: PathBuf, message: String },
}

/// Where and how often a run writes its checkpoint.
#[derive(Clone, Debug)]
pub struct CheckpointPlan {
    pub path: PathBuf,
    /// DEM steps between checkpoints.
    pub every: u64,
}

/// The checkpoint file of a run file: `run.h5` → `run.checkpoint.h5`.
pub fn checkpoint_path_for(output: &Path) -> PathBuf {
    let stem = output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    output.with_file_name(format!("{stem}.checkpoint.h5"))
}

/// Grain state in scene order.
#[derive(Clone, Debug, PartialEq)]
pub struct GrainState {
    pub positions: Vec<DVec3>,
    pub velocities: Vec<DVec3>,
    pub angular_velocities: Vec<DVec3>,
}

pub struct Simulation {
    pub world: World,
    step_schedule: Schedule,
    /// The run's own workers: every parallel kernel runs inside it, so that a step loop
    /// pays no hand-off between the caller's thread and the pool.
    pool: rayon::ThreadPool,
    pub scene: Scene,
    pub scene_text: String,
    pub scene_path: PathBuf,
    pub derived: Derived,
    pub checkpoints: Option<CheckpointPlan>,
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

impl Simulation {
    pub fn from_scene_file(path: &Path) -> Result<Simulation, SetupError> {
        let (scene, text) = Scene::from_file(path)?;
        Simulation::from_scene(scene, text, path)
    }

    pub fn from_scene_text(text: &str, path: &Path) -> Result<Simulation, SetupError> {
        let scene = Scene::from_str(text, path)?;
        Simulation::from_scene(scene, text.to_string(), path)
    }

    fn from_scene(scene: Scene, text: String, path: &Path) -> Result<Simulation, SetupError> {
        if scene.grains.is_none() {
            return Err(SetupError::Schedule(format!(
                "{}: the scene has no grains; a flow-only scene runs as a FlowSimulation (bedload run chooses it)",
                path.display()
            )));
        }
        let derived = Derived::from_scene(&scene, path, &text)?;
        let bed = build_bed(&scene, path, &text)?;
        let initial = place_grains(&scene, path, &text, &bed)?;
        let reach = 2.0 * derived.radius + derived.skin(&scene);
        let invalid = |field: &str, value: String, allowed: String| SceneError::Invalid {
            path: path.to_path_buf(),
            location: crate::scene::locate_field(&text, field).map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default(),
            field: field.into(),
            value,
            allowed,
        };
        if scene.domain.lx <= 2.0 * reach || scene.domain.ly <= 2.0 * reach {
            return Err(invalid(
                "domain",
                format!("lx = {:e}, ly = {:e}", scene.domain.lx, scene.domain.ly),
                format!("both must exceed twice the contact reach 2(d + skin) = {:e} m for periodic images to be unique", 2.0 * reach),
            )
            .into());
        }
        if let Some((ratio, what)) = largest_initial_overlap(&initial.positions, derived.radius, &derived.periodic, &bed) {
            if ratio > scene.contact.initial_overlap_fraction {
                return Err(invalid(
                    "grains.placement",
                    format!("{what} overlap by {ratio:.4} d"),
                    format!(
                        "initial overlaps must not exceed contact.initial_overlap_fraction = {} of the diameter",
                        scene.contact.initial_overlap_fraction
                    ),
                )
                .into());
            }
        }

        let n = initial.positions.len();
        let order = crate::setup::spatial_order(&initial.positions, reach, &derived.periodic);
        let initial = crate::setup::InitialGrains {
            positions: order.iter().map(|&s| initial.positions[s]).collect(),
            velocities: order.iter().map(|&s| initial.velocities[s]).collect(),
            angular_velocities: order.iter().map(|&s| initial.angular_velocities[s]).collect(),
        };
        let mut world = World::new();
        for (i, ((&x, &v), &w)) in initial.positions.iter().zip(&initial.velocities).zip(&initial.angular_velocities).enumerate() {
            world.spawn((
                GrainIndex(i as u32),
                GrainId(order[i] as u32),
                Position(x),
                Velocity(v),
                AngularVelocity(w),
                Mass { mass: derived.mass, inertia: derived.inertia },
                Radius(derived.radius),
                Force::default(),
                Torque::default(),
            ));
        }
        for (k, (&c, &r)) in bed.centres.iter().zip(&bed.radii).enumerate() {
            world.spawn((Position(c), Radius(r), Roughness(k as u32)));
        }
        let skin = derived.skin(&scene);
        world.insert_resource(Clock { dem_step: derived.dem_step, time: 0.0, step: 0 });
        world.insert_resource(DemParameters {
            contact_kinds: derived.contact_kinds(bed.max_radius),
            periodic: derived.periodic,
            buoyant_gravity: derived.buoyant_gravity,
            max_overlap_fraction: scene.contact.max_overlap_fraction,
            predict_velocity: scene.contact.predict_velocity,
        });
        let lists = NeighbourLists::new(n, derived.radius, derived.radius, skin, &bed);
        world.insert_resource(ContactState {
            lists,
            terms: Default::default(),
            bed,
            positions: initial.positions.clone(),
            velocities: initial.velocities.clone(),
            angular_velocities: initial.angular_velocities.clone(),
            radii: vec![derived.radius; n],
            masses: vec![derived.mass; n],
            ids: order.iter().map(|&s| s as u32).collect(),
            forces: vec![DVec3::ZERO; n],
            torques: vec![DVec3::ZERO; n],
            stats: Default::default(),
            primed: false,
        });
        world.insert_resource(Health::default());
        world.insert_resource(StepDisplacement::default());
        let series_every =
            scene.output.series_interval.map(|t| (t / derived.dem_step).round() as u64).unwrap_or(derived.steps / 200).max(1);
        world.insert_resource(Series {
            every_steps: series_every,
            rows: Vec::new(),
            started: std::time::Instant::now(),
            energy: vec![0.0; n],
        });
        let snapshot_every = scene.output.snapshot_interval.map(|t| ((t / derived.dem_step).round() as u64).max(1)).unwrap_or(0);
        world.insert_resource(Output {
            file: None,
            snapshot_every,
            error: None,
            positions: vec![DVec3::ZERO; n],
            velocities: vec![DVec3::ZERO; n],
            angular_velocities: vec![DVec3::ZERO; n],
        });

        for &force in &scene.forces {
            super::forces::insert_resources(force, &mut world);
        }
        let pool = thread_pool(None)?;
        let coupled = scene.flow.is_some();
        let two_way = match (&scene.flow, &scene.fluid) {
            (Some(spec), Some(fluid)) => {
                insert_coupling(&mut world, &scene, spec, fluid, (&text, path), &pool, &derived, &initial.positions, &order)?
            }
            _ => false,
        };
        let mut step_schedule = dem_step_schedule(&scene.forces, coupled, two_way);
        step_schedule.initialize(&mut world).map_err(|e| SetupError::Schedule(format!("{e:?}")))?;
        let mut evaluate = force_evaluation_schedule(&scene.forces, coupled);
        evaluate.initialize(&mut world).map_err(|e| SetupError::Schedule(format!("{e:?}")))?;
        pool.install(|| evaluate.run(&mut world));

        let mut sim = Simulation {
            world,
            step_schedule,
            pool,
            scene,
            scene_text: text.clone(),
            scene_path: path.to_path_buf(),
            derived,
            checkpoints: None,
        };
        sim.push_series_row();
        if let Some(f) = sim.world.resource_mut::<Health>().failure.take() {
            return Err(invalid("grains.placement", f.to_string(), "the initial state must be valid".into()).into());
        }
        Ok(sim)
    }

    /// The run of the scene at `scene_path` continued from a checkpoint it wrote: the same
    /// bits as if it had never stopped. Only the duration and the checkpoint interval of the
    /// scene may have changed since.
    pub fn resume(scene_path: &Path, checkpoint: &Path) -> Result<Simulation, SetupError> {
        let mut sim = Simulation::from_scene_file(scene_path)?;
        let fail = |message: String| SetupError::Resume { path: checkpoint.to_path_buf(), message };
        let c = crate::checkpoint::Checkpoint::read(checkpoint).map_err(|e| fail(e.to_string()))?;
        super::checkpoint::check_same_scene(&c, &sim.scene, scene_path).map_err(fail)?;
        let Simulation { world, pool, .. } = &mut sim;
        super::checkpoint::restore_world(world, &c, pool).map_err(|e| fail(e.to_string()))?;
        Ok(sim)
    }

    /// Write the whole state to `path` now (atomically).
    pub fn write_checkpoint(&mut self, path: &Path) -> Result<(), crate::checkpoint::CheckpointError> {
        let output = self.output_path().map(|p| p.display().to_string()).unwrap_or_default();
        super::checkpoint::save_world(&mut self.world, &self.scene_text, &output).write(path)
    }

    /// Checkpoints at the scene's `output.checkpoint_interval` (if any) to `path`.
    pub fn plan_checkpoints(&mut self, path: PathBuf) {
        self.checkpoints = self
            .scene
            .output
            .checkpoint_interval
            .map(|t| CheckpointPlan { path, every: ((t / self.derived.dem_step).round() as u64).max(1) });
    }

    /// Go on writing the file of the run this one resumes: the snapshots and fields after the
    /// checkpoint are removed, and the records (series, statistics) are rewritten whole.
    pub fn reopen_output(&mut self, path: &Path) -> Result<(), SetupError> {
        super::checkpoint::check_run_file(path, &self.scene).map_err(|message| SetupError::Resume { path: path.to_path_buf(), message })?;
        let file = RunFile::reopen(path, self.clock().step)?;
        if self.world.contains_resource::<FlowRecord>() {
            // In the middle of a flow step the solver is already at its end, whose field the
            // schedule writes only when the substeps are done.
            let mid_step = self.world.resource::<CouplingClock>().substeps_left > 0;
            let step = self.world.resource::<FlowField>().solver.step - mid_step as u64;
            self.world.resource_mut::<FlowRecord>().file = Some(FlowFile::reopen(file.handle(), path, step, true)?);
        }
        self.world.resource_mut::<Output>().file = Some(file);
        write_records(&mut self.world, "running")?;
        Ok(())
    }

    /// Write the run to `path`: the header and the initial snapshot now, the rest as it runs.
    pub fn open_output(&mut self, path: &Path) -> Result<(), SetupError> {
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
            dem_step: self.derived.dem_step,
            seed: self.scene.seed,
            bed_centres: &state.bed.centres,
            bed_radii: &state.bed.radii,
            radii: &radii,
            masses: &masses,
        };
        let file = RunFile::create(path, &header)?;
        if self.world.contains_resource::<FlowRecord>() {
            let handle = file.handle();
            let flow =
                FlowFile::attach(handle, path, &flow_header(&self.world.resource::<FlowField>().solver, &self.scene, &self.scene_text))?;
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
        let mut state: SystemState<SeriesParams> = SystemState::new(&mut self.world);
        let (clock, contact, mut series, grains) = state.get_mut(&mut self.world).expect("resources are inserted at setup");
        let row = series_row(&clock, &contact, &mut series, &grains);
        if series.rows.last().map(|r| r.step) != Some(row.step) {
            series.rows.push(row);
        }
    }

    /// Use `threads` workers from now on (default: one per core). Results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), SetupError> {
        self.pool = thread_pool(Some(threads))?;
        Ok(())
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// One DEM step. On failure the state is that at the end of the failed step.
    pub fn step(&mut self) -> Result<(), RunFailure> {
        self.run_steps(1)
    }

    /// `steps` DEM steps, or fewer if one fails.
    pub fn run_steps(&mut self, steps: u64) -> Result<(), RunFailure> {
        let target = self.clock().step + steps;
        self.run_to_step(target, u64::MAX, |_, _| {})
    }

    /// Step until the simulated time reaches `time` (to within half a step).
    pub fn run_until(&mut self, time: f64) -> Result<(), RunFailure> {
        let target = (time / self.derived.dem_step).round() as u64;
        self.run_to_step(target, u64::MAX, |_, _| {})
    }

    /// Run the scene's duration; `progress` is called every `every` steps.
    pub fn run(&mut self, every: u64, progress: impl FnMut(&Clock, &Series) + Send) -> Result<(), RunFailure> {
        self.run_to_step(self.derived.steps, every, progress)
    }

    fn run_to_step(&mut self, target: u64, every: u64, mut progress: impl FnMut(&Clock, &Series) + Send) -> Result<(), RunFailure> {
        let Simulation { world, step_schedule, pool, checkpoints, scene_text, .. } = self;
        pool.install(|| {
            while world.resource::<Clock>().step < target {
                step_schedule.run(world);
                if let Some(f) = world.resource::<Health>().failure.clone() {
                    return Err(f);
                }
                if let Some(f) = world.get_resource::<FlowHealth>().and_then(|h| h.failure.clone()) {
                    return Err(RunFailure {
                        step: world.resource::<Clock>().step,
                        time: f.time,
                        grain: 0,
                        entity: "flow".into(),
                        what: f.to_string(),
                    });
                }
                if let Some(what) = world.get_resource_mut::<FlowRecord>().and_then(|mut r| r.error.take()) {
                    let clock = world.resource::<Clock>();
                    return Err(RunFailure { step: clock.step, time: clock.time, grain: 0, entity: "flow".into(), what });
                }
                if let Some(what) = world.resource_mut::<Output>().error.take() {
                    let clock = world.resource::<Clock>();
                    return Err(RunFailure { step: clock.step, time: clock.time, grain: 0, entity: "-".into(), what });
                }
                let step = world.resource::<Clock>().step;
                if let Some(plan) = checkpoints.as_ref().filter(|p| step.is_multiple_of(p.every)) {
                    let output = world.resource::<Output>().file.as_ref().map(|f| f.path().display().to_string()).unwrap_or_default();
                    // The run file's records are brought up to the checkpoint too, so that they
                    // can be read while the run goes on.
                    let written = super::checkpoint::save_world(world, scene_text, &output)
                        .write(&plan.path)
                        .map_err(|e| e.to_string())
                        .and_then(|_| write_records(world, "running").map_err(|e| e.to_string()));
                    if let Err(what) = written {
                        let clock = world.resource::<Clock>();
                        return Err(RunFailure { step, time: clock.time, grain: 0, entity: "-".into(), what });
                    }
                }
                if step % every.max(1) == 0 {
                    progress(world.resource::<Clock>(), world.resource::<Series>());
                }
            }
            Ok(())
        })
    }

    /// Run `steps` DEM steps with each system set as its own schedule (the same systems in the
    /// same order) and return the wall seconds spent in each set: the cost split of `bedload
    /// bench`.
    pub fn profile_steps(&mut self, steps: u64) -> Result<Vec<(String, f64)>, RunFailure> {
        let coupled = self.world.contains_resource::<FlowField>();
        let two_way = self.world.contains_resource::<Feedback>();
        let mut parts = super::schedule::dem_step_schedules_by_set(&self.scene.forces, coupled, two_way);
        for (_, schedule) in &mut parts {
            schedule.initialize(&mut self.world).map_err(|e| RunFailure {
                step: 0,
                time: 0.0,
                grain: 0,
                entity: "-".into(),
                what: format!("{e:?}"),
            })?;
        }
        let mut seconds = vec![0.0; parts.len()];
        let Simulation { world, pool, .. } = self;
        pool.install(|| {
            for _ in 0..steps {
                for ((_, schedule), total) in parts.iter_mut().zip(&mut seconds) {
                    let started = std::time::Instant::now();
                    schedule.run(world);
                    *total += started.elapsed().as_secs_f64();
                }
                if let Some(f) = world.resource::<Health>().failure.clone() {
                    return Err(f);
                }
            }
            Ok(())
        })?;
        Ok(parts.iter().map(|(set, _)| format!("{set:?}")).zip(seconds).collect())
    }

    /// Close the run: a last series row and snapshot, and the status ("complete" or why it
    /// stopped). The file is valid whatever the status.
    pub fn finish(&mut self, status: &str) -> Result<(), OutputError> {
        // A complete run leaves its final state (before the closing rows and snapshot, which
        // a continued run does not have), so that a longer duration can resume it.
        if let Some(plan) = self.checkpoints.clone().filter(|_| status == "complete") {
            self.write_checkpoint(&plan.path)
                .map_err(|e| OutputError { path: plan.path.clone(), source: hdf5::Error::from(e.to_string()) })?;
        }
        self.push_series_row();
        let last_snapshot_step = self.world.resource::<Output>().file.as_ref().map(|f| f.snapshot_count());
        if last_snapshot_step.is_some() {
            let every = self.world.resource::<Output>().snapshot_every;
            let step = self.clock().step;
            if every == 0 || !step.is_multiple_of(every) {
                self.write_snapshot();
                if let Some(file) = self.world.resource::<Output>().file.as_ref() {
                    file.mark_last_closing()?;
                }
            }
        }
        if self.world.contains_resource::<FlowRecord>() {
            close_flow_record(&mut self.world, &self.pool);
        }
        write_records(&mut self.world, status)
    }

    pub fn clock(&self) -> Clock {
        self.world.resource::<Clock>().clone()
    }

    pub fn series(&self) -> &Series {
        self.world.resource::<Series>()
    }

    pub fn contact_state(&self) -> &ContactState {
        self.world.resource::<ContactState>()
    }

    pub fn output_path(&self) -> Option<&Path> {
        self.world.resource::<Output>().file.as_ref().map(|f| f.path())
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
        let (m, i) = (self.derived.mass, self.derived.inertia);
        s.velocities.iter().zip(&s.angular_velocities).map(|(v, w)| 0.5 * m * v.length_squared() + 0.5 * i * w.length_squared()).sum()
    }
}

/// The records a run keeps in memory, rewritten whole into its file with `status`: the time
/// series and, for a coupled run, the flow series and profiles, the control-plane counts, the
/// transport statistics and the trajectories.
fn write_records(world: &mut World, status: &str) -> Result<(), OutputError> {
    world.resource_scope(|world, mut output: Mut<Output>| match output.file.as_mut() {
        Some(file) => file.write_series(&world.resource::<Series>().rows, status),
        None => Ok(()),
    })?;
    let Some(file) = world.get_resource::<FlowRecord>().and_then(|r| r.file.as_ref()) else { return Ok(()) };
    let plane = world.resource::<ControlPlane>();
    file.write_crossings(plane.plane, &plane.counts)?;
    file.write_statistics(&world.resource::<TransportStatistics>().statistics, &world.resource::<ContactState>().ids)?;
    if let Some(t) = world.get_resource::<TrajectoryRecord>() {
        file.write_trajectories(&t.grains, &t.times, &t.samples)?;
    }
    write_flow_series(world, status)
}

/// The resources and components of a scene with grains and a flow: the solver and its frozen
/// field, the fluid, the coupling clock, the control plane, the records, and (two-way, with
/// drag) the feedback. Returns whether the coupling is two-way.
#[allow(clippy::too_many_arguments)]
fn insert_coupling(
    world: &mut World,
    scene: &Scene,
    spec: &crate::scene::FlowSpec,
    fluid: &crate::scene::Fluid,
    (text, path): (&str, &Path),
    pool: &rayon::ThreadPool,
    derived: &Derived,
    positions: &[DVec3],
    order: &[usize],
) -> Result<bool, SetupError> {
    let n = positions.len();
    let (solver, rule) = build_flow(scene, spec, fluid.kinematic_viscosity, text, path, pool)?;
    let grid = solver.grid();
    let g = solver.geometry;
    let interpolator = VelocityInterpolator::new(g.nx, g.ny, g.lx, g.ly, &grid.centres, &grid.faces, g.top == Top::NoSlip);
    let (u, v, w) = pool.install(|| solver.velocity());
    let spacing = (g.lx / g.nx as f64).min(g.ly / g.ny as f64).min(grid.widths.iter().copied().fold(f64::INFINITY, f64::min));
    let derivatives = scene.forces.iter().any(|f| f.needs_fluid_derivatives());
    let previous = derivatives.then(|| [u.clone(), v.clone(), w.clone()]);
    let tolerance = spec.interpolation_tolerance * spacing;
    world.insert_resource(FrozenFlow { u, v, w, interpolator, fresh: true, tolerance, previous, flow_step: 0.0 });
    world.insert_resource(FluidProperties { density: fluid.density, viscosity: fluid.kinematic_viscosity, diameter: 2.0 * derived.radius });
    world.insert_resource(CouplingClock { substeps_left: 0, substeps: 0, rule, flow_steps: 0 });
    let slot_x: Vec<f64> = positions.iter().map(|p| p.x).collect();
    world.insert_resource(ControlPlane {
        plane: spec.control_plane.unwrap_or(0.5 * scene.domain.lx),
        from: spec.statistics_from,
        lx: scene.domain.lx,
        unwrapped: slot_x.clone(),
        wrapped: slot_x,
        current: 0,
        counts: Vec::new(),
    });
    world.insert_resource(flow_record(scene, spec, &solver));
    if let Some(t) = &spec.trajectories {
        let mut slots = Vec::with_capacity(t.grains.len());
        for &id in &t.grains {
            let Some(slot) = order.iter().position(|&s| s as u32 == id) else {
                return Err(SceneError::Invalid {
                    path: path.to_path_buf(),
                    location: crate::scene::locate_field(text, "flow.trajectories").map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default(),
                    field: "flow.trajectories.grains".into(),
                    value: id.to_string(),
                    allowed: format!("grain rows run from 0 to {}", n.saturating_sub(1)),
                }
                .into());
            };
            slots.push(slot);
        }
        world.insert_resource(TrajectoryRecord { grains: t.grains.clone(), slots, every: t.every, ..Default::default() });
    }
    world.insert_resource(TransportStatistics {
        statistics: OnlineStatistics::new(n, spec.critical_velocity, 2.0 * derived.radius),
        from: spec.statistics_from,
    });
    let two_way = scene.forces.iter().any(|f| f.is_hydrodynamic()) && spec.coupling == Coupling::TwoWay;
    if two_way {
        let (cells, faces) = (g.nx * g.ny * g.nz, g.nx * g.ny * (g.nz + 1));
        world.insert_resource(Feedback {
            grid: FeedbackGrid::new(g.nx, g.ny, g.lx, g.ly, &grid.centres, &grid.faces),
            fx: vec![0.0; cells],
            fy: vec![0.0; cells],
            fz: vec![0.0; faces],
            force: [vec![0.0; cells], vec![0.0; cells], vec![0.0; faces]],
        });
    }
    world.insert_resource(FlowField { solver, rule });
    world.insert_resource(FlowHealth::default());
    let grains: Vec<Entity> = world.query_filtered::<Entity, With<GrainIndex>>().iter(world).collect();
    for e in grains {
        world.entity_mut(e).insert((FluidAtParticle::default(), DragForce::default()));
        if derivatives {
            world.entity_mut(e).insert(FluidDerivativesAtParticle::default());
        }
    }
    Ok(two_way)
}
