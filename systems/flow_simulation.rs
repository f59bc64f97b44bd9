//! The headless runner of a flow-only scene: the `FlowField` resource and the `FlowSolve`,
//! `FlowMeasure`, `FlowOutput` sets, with no grains spawned and no DEM system scheduled.
//!
//! ```no_run
//! let mut sim = bedload::systems::flow_simulation::FlowSimulation::from_scene_file("scenes/laminar_open_channel.ron".as_ref()).unwrap();
//! sim.run(|_| {}).unwrap();
//! println!("U_b = {} m/s", sim.solver().bulk_velocity());
//! ```

use super::flow_statistics::flow_series_row;
use super::resources::{FlowField, FlowHealth, FlowRecord};
use super::schedule::flow_step_schedule;
use super::simulation::SetupError;
use super::write_flow_fields::{close_flow_record, write_field_in, write_flow_series};
use crate::flow::grid::Top;
use crate::flow::output::{read_last_field, FlowFile, FlowHeader, Profiles};
use crate::flow::solver::{ChannelFlow, ChannelGeometry, FlowFailure, Forcing, StepRule, CFL_LIMIT};
use crate::output::OutputError;
use crate::scene::{FlowForcing, FlowInitial, FlowSpec, FlowStep, FlowTop, Scene, SceneError};
use bevy_ecs::prelude::*;
use std::path::{Path, PathBuf};

pub struct FlowSimulation {
    pub world: World,
    schedule: Schedule,
    pool: rayon::ThreadPool,
    pub scene: Scene,
    pub scene_text: String,
    pub scene_path: PathBuf,
    /// Where checkpoints go, and the simulated time of the next one.
    checkpoints: Option<(PathBuf, f64)>,
}

impl FlowSimulation {
    pub fn from_scene_file(path: &Path) -> Result<FlowSimulation, SetupError> {
        let (scene, text) = Scene::from_file(path)?;
        FlowSimulation::from_scene(scene, text, path)
    }

    pub fn from_scene_text(text: &str, path: &Path) -> Result<FlowSimulation, SetupError> {
        let scene = Scene::from_str(text, path)?;
        FlowSimulation::from_scene(scene, text.to_string(), path)
    }

    fn from_scene(scene: Scene, text: String, path: &Path) -> Result<FlowSimulation, SetupError> {
        let (Some(spec), Some(fluid), None) = (&scene.flow, &scene.fluid, &scene.grains) else {
            return Err(SetupError::Schedule(format!("{}: a FlowSimulation needs a flow, a fluid and no grains", path.display())));
        };
        let pool =
            rayon::ThreadPoolBuilder::new().build().map_err(|e| SetupError::Schedule(format!("cannot start the worker threads: {e}")))?;
        let (solver, rule) = build_flow(&scene, spec, fluid.kinematic_viscosity, &text, path, &pool)?;
        let mut world = World::new();
        world.insert_resource(flow_record(&scene, spec, &solver));
        world.insert_resource(FlowField { solver, rule });
        world.insert_resource(FlowHealth::default());
        let mut schedule = flow_step_schedule();
        schedule.initialize(&mut world).map_err(|e| SetupError::Schedule(format!("{e:?}")))?;
        let mut world = world;
        let row = flow_series_row(&world.resource::<FlowField>().solver, 0.0);
        world.resource_mut::<FlowRecord>().rows.push(row);
        Ok(FlowSimulation { world, schedule, pool, scene, scene_text: text, scene_path: path.to_path_buf(), checkpoints: None })
    }

    pub fn solver(&self) -> &ChannelFlow {
        &self.world.resource::<FlowField>().solver
    }

    pub fn record(&self) -> &FlowRecord {
        self.world.resource::<FlowRecord>()
    }

    /// Use `threads` workers from now on (default: one per core). Results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), SetupError> {
        self.pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| SetupError::Schedule(format!("cannot start the worker threads: {e}")))?;
        Ok(())
    }

    /// The run of the flow scene at `scene_path` continued from a checkpoint it wrote (see
    /// `Simulation::resume`).
    pub fn resume(scene_path: &Path, checkpoint: &Path) -> Result<FlowSimulation, SetupError> {
        let mut sim = FlowSimulation::from_scene_file(scene_path)?;
        let fail = |message: String| SetupError::Resume { path: checkpoint.to_path_buf(), message };
        let c = crate::checkpoint::Checkpoint::read(checkpoint).map_err(|e| fail(e.to_string()))?;
        super::checkpoint::check_same_scene(&c, &sim.scene, scene_path).map_err(fail)?;
        super::checkpoint::restore_flow_world(&mut sim.world, &c).map_err(|e| fail(e.to_string()))?;
        Ok(sim)
    }

    /// Write the whole state to `path` now (atomically).
    pub fn write_checkpoint(&self, path: &Path) -> Result<(), crate::checkpoint::CheckpointError> {
        let output = self.record().file.as_ref().map(|f| f.path().display().to_string()).unwrap_or_default();
        super::checkpoint::save_flow_world(&self.world, &self.scene_text, &output).write(path)
    }

    /// Checkpoints at the scene's `output.checkpoint_interval` (if any) to `path`.
    pub fn plan_checkpoints(&mut self, path: PathBuf) {
        self.checkpoints = self.scene.output.checkpoint_interval.map(|t| (path, ((self.solver().time / t).floor() + 1.0) * t));
    }

    /// Go on writing the file of the run this one resumes: the fields after the checkpoint are
    /// removed, the series and profiles rewritten.
    pub fn reopen_output(&mut self, path: &Path) -> Result<(), SetupError> {
        super::checkpoint::check_run_file(path, &self.scene).map_err(|message| SetupError::Resume { path: path.to_path_buf(), message })?;
        let wrap = |source| OutputError { path: path.to_path_buf(), source };
        let file = hdf5::File::open_rw(path).map_err(wrap)?;
        let step = self.solver().step;
        self.world.resource_mut::<FlowRecord>().file = Some(FlowFile::reopen(file, path, step, false)?);
        write_flow_series(&mut self.world, "running")?;
        Ok(())
    }

    /// Write the run to `path`: the header and the initial field now, the rest as it runs.
    pub fn open_output(&mut self, path: &Path) -> Result<(), SetupError> {
        let header = flow_header(self.solver(), &self.scene, &self.scene_text);
        let file = FlowFile::create(path, &header)?;
        self.world.resource_mut::<FlowRecord>().file = Some(file);
        write_field_in(&mut self.world, &self.pool);
        write_flow_series(&mut self.world, "running")?;
        Ok(())
    }

    /// Run to the scene's duration; `progress` is called after every step.
    pub fn run(&mut self, progress: impl FnMut(&ChannelFlow) + Send) -> Result<(), FlowFailure> {
        let end = self.scene.time.duration;
        self.run_until(end, progress)
    }

    /// Step until the simulated time reaches `time` (the last step may overshoot by < Δt).
    pub fn run_until(&mut self, time: f64, progress: impl FnMut(&ChannelFlow) + Send) -> Result<(), FlowFailure> {
        self.advance(|s| s.time < time * (1.0 - 1e-12), progress)
    }

    /// `steps` flow steps, or fewer if one fails.
    pub fn run_steps(&mut self, steps: u64) -> Result<(), FlowFailure> {
        let target = self.solver().step + steps;
        self.advance(|s| s.step < target, |_| {})
    }

    fn advance(
        &mut self,
        go_on: impl Fn(&ChannelFlow) -> bool + Send + Sync,
        mut progress: impl FnMut(&ChannelFlow) + Send,
    ) -> Result<(), FlowFailure> {
        let FlowSimulation { world, schedule, pool, checkpoints, scene, scene_text, .. } = self;
        pool.install(|| {
            while go_on(&world.resource::<FlowField>().solver) {
                schedule.run(world);
                if let Some(f) = world.resource::<FlowHealth>().failure.clone() {
                    return Err(f);
                }
                if let Some(what) = world.resource_mut::<FlowRecord>().error.take() {
                    let s = &world.resource::<FlowField>().solver;
                    return Err(FlowFailure { step: s.step, time: s.time, what });
                }
                let (step, time) = (world.resource::<FlowField>().solver.step, world.resource::<FlowField>().solver.time);
                if let Some((path, next)) = checkpoints.as_mut().filter(|(_, next)| time >= *next) {
                    *next += scene.output.checkpoint_interval.unwrap_or(f64::INFINITY);
                    let output = world.resource::<FlowRecord>().file.as_ref().map(|f| f.path().display().to_string()).unwrap_or_default();
                    let written = super::checkpoint::save_flow_world(world, scene_text, &output)
                        .write(path)
                        .map_err(|e| e.to_string())
                        .and_then(|_| write_flow_series(world, "running").map_err(|e| e.to_string()));
                    if let Err(what) = written {
                        return Err(FlowFailure { step, time, what });
                    }
                }
                progress(&world.resource::<FlowField>().solver);
            }
            Ok(())
        })
    }

    /// Close the run: a last series row and field, and the status. The file is valid
    /// whatever the status.
    pub fn finish(&mut self, status: &str) -> Result<(), OutputError> {
        // A complete run leaves its final state (before the closing row and field), so that a
        // longer duration can resume it.
        if let Some((path, _)) = self.checkpoints.clone().filter(|_| status == "complete") {
            self.write_checkpoint(&path).map_err(|e| OutputError { path: path.clone(), source: hdf5::Error::from(e.to_string()) })?;
        }
        close_flow_record(&mut self.world, &self.pool);
        write_flow_series(&mut self.world, status)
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
pub fn flow_record(scene: &Scene, spec: &FlowSpec, solver: &ChannelFlow) -> FlowRecord {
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
pub fn build_flow(
    scene: &Scene,
    spec: &FlowSpec,
    viscosity: f64,
    text: &str,
    path: &Path,
    pool: &rayon::ThreadPool,
) -> Result<(ChannelFlow, StepRule), SetupError> {
    let invalid = |field: &str, value: String, allowed: String| SceneError::Invalid {
        path: path.to_path_buf(),
        location: crate::scene::locate_field(text, field).map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default(),
        field: field.into(),
        value,
        allowed,
    };
    let mut solver = pool.install(|| -> Result<ChannelFlow, SetupError> {
        let mut solver = ChannelFlow::new(geometry(scene, spec), viscosity, forcing(spec));
        match &spec.initial {
            FlowInitial::Laminar { perturbation } => {
                solver.set_laminar();
                if *perturbation > 0.0 {
                    solver.perturb(*perturbation, scene.seed);
                }
            }
            FlowInitial::File { path: file } => {
                let resolved = Scene::resolve(path, file);
                let (nx, ny, nz, u, v, w) =
                    read_last_field(&resolved).map_err(|e| invalid("flow.initial", format!("File(path: {file:?})"), e))?;
                let g = spec.grid;
                if (nx, ny, nz) != (g.nx, g.ny, g.nz) {
                    return Err(invalid(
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
    let rate = pool.install(|| solver.advection_rate_now());
    let rule = match spec.step {
        FlowStep::Fixed(dt) => {
            if rate * dt > CFL_LIMIT {
                return Err(invalid(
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
