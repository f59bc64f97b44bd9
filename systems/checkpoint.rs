//! The state of a run with grains as a checkpoint, and back: everything a DEM step reads that
//! an earlier step wrote (grain state and last forces, contact histories, the neighbour lists
//! in their build order, the clock), and for a coupled run the flow solver's state, the frozen
//! field's freshness (and the field before it, when a force needs ∂u/∂t), the coupling clock,
//! the feedback accumulators, the control plane and the transport records. Derived data (the
//! bed, masses, the interpolation stencils) come from the scene again, so the scene must be the
//! same one (`check_same_scene`). Flow-only runs: `save_flow_world`, `restore_flow_world`.

use super::components::*;
use super::resources::*;
use crate::checkpoint::{Checkpoint, CheckpointError, Checkpointed};
use crate::output::SeriesRow;
use crate::scene::Scene;
use bevy_ecs::prelude::*;
use glam::DVec3;

/// Refuse a checkpoint of another scene (see `same_run`).
pub fn check_same_scene(checkpoint: &Checkpoint, scene: &Scene, path: &std::path::Path) -> Result<(), String> {
    let then = Scene::from_str(&checkpoint.scene, path).map_err(|e| format!("the checkpoint's scene does not parse: {e}"))?;
    if !same_run(scene, &then) {
        return Err(format!(
            "the checkpoint was written by another scene (only time.duration and output.checkpoint_interval may change); its scene is:\n{}",
            checkpoint.scene
        ));
    }
    Ok(())
}

/// The same run, extended or not: the scenes differ at most in the duration, the checkpoint
/// interval and the output path.
pub fn same_run(a: &Scene, b: &Scene) -> bool {
    let mut a = a.clone();
    a.time.duration = b.time.duration;
    a.output.checkpoint_interval = b.output.checkpoint_interval;
    a.output.path = b.output.path.clone();
    a == *b
}

/// Refuse to continue a run file that another scene wrote: its records would be overwritten.
pub fn check_run_file(run_file: &std::path::Path, scene: &Scene) -> Result<(), String> {
    let text = hdf5::File::open(run_file)
        .and_then(|f| f.attr("scene")?.read_scalar::<hdf5::types::VarLenUnicode>())
        .map_err(|e| format!("{} is not a run file to continue: {e}", run_file.display()))?;
    let written = Scene::from_str(text.as_str(), run_file).map_err(|e| format!("{}: its scene does not parse: {e}", run_file.display()))?;
    if !same_run(scene, &written) {
        return Err(format!("{} was written by another scene; give --out a new file to start one", run_file.display()));
    }
    Ok(())
}

/// Per-grain component values in slot order.
fn by_slot<T: Component + Copy>(world: &mut World, n: usize, get: impl Fn(&T) -> [f64; 3]) -> Vec<DVec3> {
    let mut out = vec![DVec3::ZERO; n];
    for (slot, value) in world.query::<(&GrainIndex, &T)>().iter(world) {
        out[slot.0 as usize] = DVec3::from_array(get(value));
    }
    out
}

fn set_by_slot<T: Component<Mutability = bevy_ecs::component::Mutable>>(world: &mut World, values: &[DVec3], set: impl Fn(&mut T, DVec3)) {
    for (slot, mut value) in world.query::<(&GrainIndex, &mut T)>().iter_mut(world) {
        set(&mut value, values[slot.0 as usize]);
    }
}

fn save_grains(world: &mut World, n: usize, coupled: bool, c: &mut Checkpoint) {
    c.put_vectors("grains.position", &by_slot::<Position>(world, n, |x| x.0.to_array()));
    c.put_vectors("grains.velocity", &by_slot::<Velocity>(world, n, |v| v.0.to_array()));
    c.put_vectors("grains.angular_velocity", &by_slot::<AngularVelocity>(world, n, |w| w.0.to_array()));
    c.put_vectors("grains.force", &by_slot::<Force>(world, n, |f| f.0.to_array()));
    c.put_vectors("grains.torque", &by_slot::<Torque>(world, n, |t| t.0.to_array()));
    if coupled {
        c.put_vectors("grains.fluid_velocity", &by_slot::<FluidAtParticle>(world, n, |f| f.velocity.to_array()));
        c.put_vectors("grains.fluid_at", &by_slot::<FluidAtParticle>(world, n, |f| f.at.to_array()));
        c.put_vectors("grains.drag_force", &by_slot::<DragForce>(world, n, |d| d.force.to_array()));
        c.put_vectors("grains.drag_impulse", &by_slot::<DragForce>(world, n, |d| d.impulse.to_array()));
    }
    if coupled && world.resource::<FrozenFlow>().previous.is_some() {
        for (i, name) in ["grains.gradient_u", "grains.gradient_v", "grains.gradient_w"].into_iter().enumerate() {
            c.put_vectors(name, &by_slot::<FluidDerivativesAtParticle>(world, n, |d| d.gradient[i]));
        }
        c.put_vectors("grains.fluid_acceleration", &by_slot::<FluidDerivativesAtParticle>(world, n, |d| d.acceleration.to_array()));
        c.put_vectors("grains.derivatives_at", &by_slot::<FluidDerivativesAtParticle>(world, n, |d| d.at.to_array()));
    }
}

fn restore_grains(world: &mut World, n: usize, coupled: bool, c: &Checkpoint) -> Result<(), CheckpointError> {
    set_by_slot::<Position>(world, &c.vectors("grains.position", Some(n))?, |x, v| x.0 = v);
    set_by_slot::<Velocity>(world, &c.vectors("grains.velocity", Some(n))?, |x, v| x.0 = v);
    set_by_slot::<AngularVelocity>(world, &c.vectors("grains.angular_velocity", Some(n))?, |x, v| x.0 = v);
    set_by_slot::<Force>(world, &c.vectors("grains.force", Some(n))?, |x, v| x.0 = v);
    set_by_slot::<Torque>(world, &c.vectors("grains.torque", Some(n))?, |x, v| x.0 = v);
    if coupled {
        set_by_slot::<FluidAtParticle>(world, &c.vectors("grains.fluid_velocity", Some(n))?, |f, v| f.velocity = v);
        set_by_slot::<FluidAtParticle>(world, &c.vectors("grains.fluid_at", Some(n))?, |f, v| f.at = v);
        set_by_slot::<DragForce>(world, &c.vectors("grains.drag_force", Some(n))?, |d, v| d.force = v);
        set_by_slot::<DragForce>(world, &c.vectors("grains.drag_impulse", Some(n))?, |d, v| d.impulse = v);
    }
    if coupled && world.resource::<FrozenFlow>().previous.is_some() {
        for (i, name) in ["grains.gradient_u", "grains.gradient_v", "grains.gradient_w"].into_iter().enumerate() {
            set_by_slot::<FluidDerivativesAtParticle>(world, &c.vectors(name, Some(n))?, |d, v| d.gradient[i] = v.to_array());
        }
        set_by_slot::<FluidDerivativesAtParticle>(world, &c.vectors("grains.fluid_acceleration", Some(n))?, |d, v| d.acceleration = v);
        set_by_slot::<FluidDerivativesAtParticle>(world, &c.vectors("grains.derivatives_at", Some(n))?, |d, v| d.at = v);
    }
    Ok(())
}

fn save_series(series: &Series, c: &mut Checkpoint) {
    let rows = &series.rows;
    c.put_integers("series.every_steps", [series.every_steps]);
    c.put_integers("series.step_contacts_builds", rows.iter().flat_map(|r| [r.step, r.contacts, r.neighbour_builds]));
    c.put_floats(
        "series.time_energy_overlap_wall",
        rows.iter().flat_map(|r| [r.time, r.kinetic_energy, r.max_overlap_ratio, r.wall_seconds]),
    );
}

fn restore_series(series: &mut Series, c: &Checkpoint) -> Result<(), CheckpointError> {
    series.every_steps = c.integer("series.every_steps")?;
    let ints = c.integers("series.step_contacts_builds")?;
    let floats = c.floats_of("series.time_energy_overlap_wall", ints.len() / 3 * 4)?;
    series.rows = ints
        .chunks_exact(3)
        .zip(floats.chunks_exact(4))
        .map(|(i, f)| SeriesRow {
            step: i[0],
            contacts: i[1],
            neighbour_builds: i[2],
            time: f[0],
            kinetic_energy: f[1],
            max_overlap_ratio: f[2],
            wall_seconds: f[3],
        })
        .collect();
    // Wall seconds go on from where the interrupted run stopped.
    let spent = series.rows.last().map_or(0.0, |r| r.wall_seconds);
    series.started = std::time::Instant::now() - std::time::Duration::from_secs_f64(spent.max(0.0));
    Ok(())
}

/// The flow record's series rows: step, then the floats of each row in field order.
pub fn save_flow_record(record: &FlowRecord, c: &mut Checkpoint) {
    let rows = &record.rows;
    c.put_integers("flow_record.steps", rows.iter().map(|r| r.step));
    c.put_floats(
        "flow_record.rows",
        rows.iter().flat_map(|r| {
            [
                r.time,
                r.dt,
                r.cfl,
                r.bulk_velocity,
                r.pressure_gradient,
                r.wall_shear,
                r.friction_velocity,
                r.re_tau,
                r.kinetic_energy,
                r.fluctuation_energy,
                r.max_divergence,
                r.wall_seconds,
            ]
        }),
    );
    c.put_floats("flow_record.times", [record.series_interval, record.next_series, record.next_field]);
    c.put_floats("flow_record.profile_sums", record.profiles.sums.iter().copied());
    c.put_floats("flow_record.profile_span", [record.profiles.from, record.profiles.to]);
    c.put_integers("flow_record.profile_samples", [record.profiles.samples]);
}

pub fn restore_flow_record(record: &mut FlowRecord, c: &Checkpoint) -> Result<(), CheckpointError> {
    let steps = c.integers("flow_record.steps")?;
    let rows = c.floats_of("flow_record.rows", 12 * steps.len())?;
    record.rows = steps
        .iter()
        .zip(rows.chunks_exact(12))
        .map(|(&step, r)| crate::flow::output::FlowSeriesRow {
            step,
            time: r[0],
            dt: r[1],
            cfl: r[2],
            bulk_velocity: r[3],
            pressure_gradient: r[4],
            wall_shear: r[5],
            friction_velocity: r[6],
            re_tau: r[7],
            kinetic_energy: r[8],
            fluctuation_energy: r[9],
            max_divergence: r[10],
            wall_seconds: r[11],
        })
        .collect();
    let t = c.floats_of("flow_record.times", 3)?;
    (record.series_interval, record.next_series, record.next_field) = (t[0], t[1], t[2]);
    c.floats_into("flow_record.profile_sums", &mut record.profiles.sums)?;
    let span = c.floats_of("flow_record.profile_span", 2)?;
    (record.profiles.from, record.profiles.to) = (span[0], span[1]);
    record.profiles.samples = c.integer("flow_record.profile_samples")?;
    let spent = record.rows.last().map_or(0.0, |r| r.wall_seconds);
    record.started = std::time::Instant::now() - std::time::Duration::from_secs_f64(spent.max(0.0));
    Ok(())
}

/// The whole state of a run with grains.
pub fn save_world(world: &mut World, scene_text: &str, output: &str) -> Checkpoint {
    let clock = world.resource::<Clock>().clone();
    let mut c = Checkpoint { scene: scene_text.into(), step: clock.step, time: clock.time, output: output.into(), ..Default::default() };
    c.put_floats("clock.time", [clock.time]);
    c.put_integers("clock.step", [clock.step]);
    let n = world.resource::<ContactState>().positions.len();
    let coupled = world.contains_resource::<FlowField>();
    save_grains(world, n, coupled, &mut c);
    let state = world.resource::<ContactState>();
    state.lists.save(&mut c, "neighbours");
    c.put_integers("contact.ids", state.ids.iter().map(|&i| i as u64));
    c.put_integers("contact.primed", [state.primed as u64]);
    c.put_floats("contact.step_displacement", [world.resource::<StepDisplacement>().0]);
    save_series(world.resource::<Series>(), &mut c);
    if coupled {
        world.resource::<FlowField>().solver.save(&mut c, "flow");
        let frozen = world.resource::<FrozenFlow>();
        c.put_integers("frozen.fresh", [frozen.fresh as u64]);
        if let Some([u, v, w]) = &frozen.previous {
            c.put_floats("frozen.previous_u", u.iter().copied());
            c.put_floats("frozen.previous_v", v.iter().copied());
            c.put_floats("frozen.previous_w", w.iter().copied());
            c.put_floats("frozen.flow_step", [frozen.flow_step]);
        }
        let k = world.resource::<CouplingClock>();
        c.put_integers("coupling.clock", [k.substeps_left, k.substeps, k.flow_steps]);
        if let Some(f) = world.get_resource::<Feedback>() {
            for (name, values) in
                [("fx", &f.fx), ("fy", &f.fy), ("fz", &f.fz), ("force_x", &f.force[0]), ("force_y", &f.force[1]), ("force_z", &f.force[2])]
            {
                c.put_floats(&format!("feedback.{name}"), values.iter().copied());
            }
        }
        let p = world.resource::<ControlPlane>();
        c.put_floats("plane.unwrapped", p.unwrapped.iter().copied());
        c.put_floats("plane.wrapped", p.wrapped.iter().copied());
        c.put_integers("plane.current", [p.current]);
        c.put_floats("plane.count_times", p.counts.iter().map(|x| x.0));
        c.put_integers("plane.counts", p.counts.iter().map(|x| x.1));
        world.resource::<TransportStatistics>().statistics.save(&mut c, "statistics");
        if let Some(t) = world.get_resource::<TrajectoryRecord>() {
            c.put_floats("trajectories.times", t.times.iter().copied());
            c.put_floats("trajectories.samples", t.samples.iter().flatten().copied());
        }
        save_flow_record(world.resource::<FlowRecord>(), &mut c);
    }
    c
}

/// Put a checkpoint's state into a run freshly built from the same scene. The frozen field is
/// computed again from the restored flow state (the solver has not moved since it was frozen).
pub fn restore_world(world: &mut World, c: &Checkpoint, pool: &rayon::ThreadPool) -> Result<(), CheckpointError> {
    let n = world.resource::<ContactState>().positions.len();
    let coupled = world.contains_resource::<FlowField>();
    {
        let state = world.resource::<ContactState>();
        if c.indices("contact.ids")? != state.ids {
            return Err(CheckpointError::Entry { name: "contact.ids".into(), message: "the grains are not those of the scene".into() });
        }
    }
    {
        let mut clock = world.resource_mut::<Clock>();
        clock.time = c.float("clock.time")?;
        clock.step = c.integer("clock.step")?;
    }
    restore_grains(world, n, coupled, c)?;
    {
        let mut state = world.resource_mut::<ContactState>();
        state.lists.restore(c, "neighbours")?;
        state.primed = c.integer("contact.primed")? == 1;
    }
    world.resource_mut::<StepDisplacement>().0 = c.float("contact.step_displacement")?;
    restore_series(&mut world.resource_mut::<Series>(), c)?;
    if !coupled {
        return Ok(());
    }
    world.resource_mut::<FlowField>().solver.restore(c, "flow")?;
    world.resource_scope(|world, mut frozen: Mut<FrozenFlow>| {
        let frozen = &mut *frozen;
        pool.install(|| world.resource::<FlowField>().solver.velocity_into(&mut frozen.u, &mut frozen.v, &mut frozen.w));
    });
    {
        let mut frozen = world.resource_mut::<FrozenFlow>();
        frozen.fresh = c.integer("frozen.fresh")? == 1;
        let frozen = &mut *frozen;
        if let Some([u, v, w]) = frozen.previous.as_mut() {
            c.floats_into("frozen.previous_u", u)?;
            c.floats_into("frozen.previous_v", v)?;
            c.floats_into("frozen.previous_w", w)?;
            frozen.flow_step = c.float("frozen.flow_step")?;
        }
    }
    {
        let k = c.integers("coupling.clock")?;
        let mut clock = world.resource_mut::<CouplingClock>();
        if k.len() != 3 {
            return Err(CheckpointError::Entry { name: "coupling.clock".into(), message: format!("{} values, not 3", k.len()) });
        }
        (clock.substeps_left, clock.substeps, clock.flow_steps) = (k[0], k[1], k[2]);
    }
    if let Some(mut f) = world.get_resource_mut::<Feedback>() {
        let Feedback { fx, fy, fz, force, .. } = &mut *f;
        let [force_x, force_y, force_z] = force;
        for (name, values) in [("fx", fx), ("fy", fy), ("fz", fz), ("force_x", force_x), ("force_y", force_y), ("force_z", force_z)] {
            c.floats_into(&format!("feedback.{name}"), values)?;
        }
    }
    {
        let mut p = world.resource_mut::<ControlPlane>();
        c.floats_into("plane.unwrapped", &mut p.unwrapped)?;
        c.floats_into("plane.wrapped", &mut p.wrapped)?;
        p.current = c.integer("plane.current")?;
        let times = c.floats("plane.count_times")?;
        p.counts = times.iter().copied().zip(c.integers("plane.counts")?.iter().copied()).collect();
    }
    world.resource_mut::<TransportStatistics>().statistics.restore(c, "statistics")?;
    if let Some(mut t) = world.get_resource_mut::<TrajectoryRecord>() {
        t.times = c.floats("trajectories.times")?.to_vec();
        let per_time = t.slots.len();
        let samples = c.floats_of("trajectories.samples", 6 * per_time * t.times.len())?;
        t.samples = samples.chunks_exact(6).map(|s| [s[0], s[1], s[2], s[3], s[4], s[5]]).collect();
    }
    restore_flow_record(&mut world.resource_mut::<FlowRecord>(), c)
}

/// The whole state of a flow-only run: the solver and its record.
pub fn save_flow_world(world: &World, scene_text: &str, output: &str) -> Checkpoint {
    let solver = &world.resource::<FlowField>().solver;
    let mut c = Checkpoint { scene: scene_text.into(), step: solver.step, time: solver.time, output: output.into(), ..Default::default() };
    solver.save(&mut c, "flow");
    save_flow_record(world.resource::<FlowRecord>(), &mut c);
    c
}

pub fn restore_flow_world(world: &mut World, c: &Checkpoint) -> Result<(), CheckpointError> {
    world.resource_mut::<FlowField>().solver.restore(c, "flow")?;
    restore_flow_record(&mut world.resource_mut::<FlowRecord>(), c)
}
