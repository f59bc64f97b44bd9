//! State that saves itself: each plugin registers the resources and per-grain components a
//! restart needs (`SavedState`), and a checkpoint is one loop over them; so is a restore, in
//! the same order. Derived data (the bed, masses, interpolation stencils, FFT plans) come from
//! the scene again, so the scene must be the same one (`checkpoint::check_same_scene`).

use super::components::*;
use super::resources::*;
use crate::checkpoint::{Checkpoint, CheckpointError, Checkpointed};
use crate::output::SeriesRow;
use bevy_ecs::component::Mutable;
use bevy_ecs::prelude::*;
use glam::DVec3;

type Save = Box<dyn Fn(&mut World, &mut Checkpoint) + Send + Sync>;
type Restore = Box<dyn Fn(&mut World, &Checkpoint) -> Result<(), CheckpointError> + Send + Sync>;

/// The registered state of a run, in registration order.
#[derive(Default)]
pub struct SavedState {
    entries: Vec<(Save, Restore)>,
}

impl SavedState {
    /// A resource that saves itself under `prefix`.
    pub fn resource<T: Resource<Mutability = Mutable> + Checkpointed>(&mut self, prefix: &'static str) {
        self.custom(move |world, c| world.resource::<T>().save(c, prefix), move |world, c| world.resource_mut::<T>().restore(c, prefix));
    }

    /// A per-grain component, as vectors in slot order.
    pub fn grain_component<T: GrainVectors>(&mut self) {
        self.custom(
            |world, c| {
                let n = grain_count(world);
                for (k, name) in T::NAMES.iter().enumerate() {
                    let mut out = vec![DVec3::ZERO; n];
                    for (slot, value) in world.query::<(&GrainIndex, &T)>().iter(world) {
                        out[slot.0 as usize] = value.get(k);
                    }
                    c.put_vectors(name, &out);
                }
            },
            |world, c| {
                let n = grain_count(world);
                for (k, name) in T::NAMES.iter().enumerate() {
                    let values = c.vectors(name, Some(n))?;
                    for (slot, mut value) in world.query::<(&GrainIndex, &mut T)>().iter_mut(world) {
                        value.set(k, values[slot.0 as usize]);
                    }
                }
                Ok(())
            },
        );
    }

    /// State that needs more than one resource to save or restore.
    pub fn custom(
        &mut self,
        save: impl Fn(&mut World, &mut Checkpoint) + Send + Sync + 'static,
        restore: impl Fn(&mut World, &Checkpoint) -> Result<(), CheckpointError> + Send + Sync + 'static,
    ) {
        self.entries.push((Box::new(save), Box::new(restore)));
    }

    /// Save every registered state into `c`.
    pub fn save(&self, world: &mut World, c: &mut Checkpoint) {
        for (save, _) in &self.entries {
            save(world, c);
        }
    }

    /// Restore every registered state from `c`, in registration order.
    pub fn restore(&self, world: &mut World, c: &Checkpoint) -> Result<(), CheckpointError> {
        self.entries.iter().try_for_each(|(_, restore)| restore(world, c))
    }
}

fn grain_count(world: &World) -> usize {
    world.resource::<ContactState>().positions.len()
}

/// A per-grain component made of vectors, each saved under its own name.
pub trait GrainVectors: Component<Mutability = Mutable> {
    /// The checkpoint names of its vectors.
    const NAMES: &'static [&'static str];
    /// Its k-th vector.
    fn get(&self, k: usize) -> DVec3;
    /// Set its k-th vector.
    fn set(&mut self, k: usize, value: DVec3);
}

macro_rules! one_vector {
    ($t:ty, $name:literal) => {
        impl GrainVectors for $t {
            const NAMES: &'static [&'static str] = &[$name];
            fn get(&self, _: usize) -> DVec3 {
                self.0
            }
            fn set(&mut self, _: usize, value: DVec3) {
                self.0 = value;
            }
        }
    };
}
one_vector!(Position, "grains.position");
one_vector!(Velocity, "grains.velocity");
one_vector!(AngularVelocity, "grains.angular_velocity");
one_vector!(Force, "grains.force");
one_vector!(Torque, "grains.torque");

impl GrainVectors for FluidAtParticle {
    const NAMES: &'static [&'static str] = &["grains.fluid_velocity", "grains.fluid_at"];
    fn get(&self, k: usize) -> DVec3 {
        [self.velocity, self.at][k]
    }
    fn set(&mut self, k: usize, value: DVec3) {
        *[&mut self.velocity, &mut self.at][k] = value;
    }
}

/// A grain's sleep as numbers (asleep, still steps, settled; idle), for the hand-over of a run
/// split over ranks (`sync_split_grains`); checkpoints keep it their own way (`save_sleepers`).
impl GrainVectors for Quiescent {
    const NAMES: &'static [&'static str] = &["grains.sleep", "grains.idle"];
    fn get(&self, k: usize) -> DVec3 {
        match k {
            0 => DVec3::new(self.asleep as u8 as f64, self.still_steps as f64, self.settled as u8 as f64),
            _ => DVec3::new(self.idle as u8 as f64, 0.0, 0.0),
        }
    }
    fn set(&mut self, k: usize, value: DVec3) {
        match k {
            0 => (self.asleep, self.still_steps, self.settled) = (value.x == 1.0, value.y as u64, value.z == 1.0),
            _ => self.idle = value.x == 1.0,
        }
    }
}

impl GrainVectors for HydrodynamicImpulse {
    const NAMES: &'static [&'static str] = &["grains.hydrodynamic_impulse"];
    fn get(&self, _: usize) -> DVec3 {
        self.impulse
    }
    fn set(&mut self, _: usize, value: DVec3) {
        self.impulse = value;
    }
}

impl GrainVectors for FluidDerivativesAtParticle {
    const NAMES: &'static [&'static str] =
        &["grains.gradient_u", "grains.gradient_v", "grains.gradient_w", "grains.fluid_acceleration", "grains.derivatives_at"];
    fn get(&self, k: usize) -> DVec3 {
        match k {
            0..3 => DVec3::from_array(self.gradient[k]),
            3 => self.acceleration,
            _ => self.at,
        }
    }
    fn set(&mut self, k: usize, value: DVec3) {
        match k {
            0..3 => self.gradient[k] = value.to_array(),
            3 => self.acceleration = value,
            _ => self.at = value,
        }
    }
}

impl Checkpointed for Clock {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        c.put_floats(&format!("{prefix}.time"), [self.time]);
        c.put_integers(&format!("{prefix}.step"), [self.step]);
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.time = c.float(&format!("{prefix}.time"))?;
        self.step = c.integer(&format!("{prefix}.step"))?;
        Ok(())
    }
}

/// The neighbour lists in their build order with their tangential histories; the arrays are
/// gathered again from the components in the next step.
impl Checkpointed for ContactState {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        self.lists.save(c, &format!("{prefix}.neighbours"));
        c.put_integers(&format!("{prefix}.ids"), self.ids.iter().map(|&i| i as u64));
        c.put_integers(&format!("{prefix}.primed"), [self.primed as u64]);
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        let name = format!("{prefix}.ids");
        if c.indices(&name)? != self.ids {
            return Err(CheckpointError::Entry { name, message: "the grains are not those of the scene".into() });
        }
        self.lists.restore(c, &format!("{prefix}.neighbours"))?;
        self.primed = c.integer(&format!("{prefix}.primed"))? == 1;
        Ok(())
    }
}

impl Checkpointed for StepDisplacement {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        c.put_floats(prefix, [self.0]);
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.0 = c.float(prefix)?;
        Ok(())
    }
}

/// Wall seconds go on from where the interrupted run stopped.
fn started_before(spent: f64) -> std::time::Instant {
    std::time::Instant::now() - std::time::Duration::from_secs_f64(spent.max(0.0))
}

impl Checkpointed for Series {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        let rows = &self.rows;
        c.put_integers(&format!("{prefix}.every_steps"), [self.every_steps]);
        c.put_integers(&format!("{prefix}.step_contacts_builds"), rows.iter().flat_map(|r| [r.step, r.contacts, r.neighbour_builds]));
        c.put_integers(&format!("{prefix}.quiescent"), rows.iter().map(|r| r.quiescent));
        c.put_floats(
            &format!("{prefix}.time_energy_overlap_wall"),
            rows.iter().flat_map(|r| [r.time, r.kinetic_energy, r.max_overlap_ratio, r.wall_seconds]),
        );
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.every_steps = c.integer(&format!("{prefix}.every_steps"))?;
        let ints = c.integers(&format!("{prefix}.step_contacts_builds"))?;
        let floats = c.floats_of(&format!("{prefix}.time_energy_overlap_wall"), ints.len() / 3 * 4)?;
        // Checkpoints from before quiescence have no counts: none slept.
        let quiescent = c.integers(&format!("{prefix}.quiescent")).unwrap_or(&[]);
        self.rows = ints
            .chunks_exact(3)
            .zip(floats.chunks_exact(4))
            .enumerate()
            .map(|(k, (i, f))| SeriesRow {
                step: i[0],
                contacts: i[1],
                neighbour_builds: i[2],
                time: f[0],
                kinetic_energy: f[1],
                max_overlap_ratio: f[2],
                wall_seconds: f[3],
                quiescent: quiescent.get(k).copied().unwrap_or(0),
            })
            .collect();
        self.started = started_before(self.rows.last().map_or(0.0, |r| r.wall_seconds));
        Ok(())
    }
}

impl Checkpointed for FlowField {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        self.solver.save(c, prefix);
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.solver.restore(c, prefix)
    }
}

/// The flow record's series rows (step, then the floats of each row in field order), its
/// next output times and the profile sums.
impl Checkpointed for FlowRecord {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        let rows = &self.rows;
        c.put_integers(&format!("{prefix}.steps"), rows.iter().map(|r| r.step));
        c.put_floats(
            &format!("{prefix}.rows"),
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
        c.put_floats(&format!("{prefix}.times"), [self.series_interval, self.next_series, self.next_field]);
        c.put_floats(&format!("{prefix}.profile_sums"), self.profiles.sums.iter().copied());
        c.put_floats(&format!("{prefix}.profile_span"), [self.profiles.from, self.profiles.to]);
        c.put_integers(&format!("{prefix}.profile_samples"), [self.profiles.samples]);
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        let steps = c.integers(&format!("{prefix}.steps"))?;
        let rows = c.floats_of(&format!("{prefix}.rows"), 12 * steps.len())?;
        self.rows = steps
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
        let t = c.floats_of(&format!("{prefix}.times"), 3)?;
        (self.series_interval, self.next_series, self.next_field) = (t[0], t[1], t[2]);
        c.floats_into(&format!("{prefix}.profile_sums"), &mut self.profiles.sums)?;
        let span = c.floats_of(&format!("{prefix}.profile_span"), 2)?;
        (self.profiles.from, self.profiles.to) = (span[0], span[1]);
        self.profiles.samples = c.integer(&format!("{prefix}.profile_samples"))?;
        self.started = started_before(self.rows.last().map_or(0.0, |r| r.wall_seconds));
        Ok(())
    }
}

/// The frozen field is computed again from the restored solver (which has not moved since it
/// was frozen): only its freshness, and the field before it when kept, are saved. Restore it
/// after the `FlowField`.
pub fn save_frozen_flow(world: &mut World, c: &mut Checkpoint) {
    let frozen = world.resource::<FrozenFlow>();
    c.put_integers("frozen.fresh", [frozen.fresh as u64]);
    if let Some([u, v, w]) = &frozen.previous {
        c.put_floats("frozen.previous_u", u.iter().copied());
        c.put_floats("frozen.previous_v", v.iter().copied());
        c.put_floats("frozen.previous_w", w.iter().copied());
        c.put_floats("frozen.flow_step", [frozen.flow_step]);
    }
}

/// Recompute the frozen field from the restored solver, with its freshness and the field before it.
pub fn restore_frozen_flow(world: &mut World, c: &Checkpoint) -> Result<(), CheckpointError> {
    world.resource_scope(|world, mut frozen: Mut<FrozenFlow>| {
        let frozen = &mut *frozen;
        world.resource::<FlowField>().solver.velocity_into(&mut frozen.u, &mut frozen.v, &mut frozen.w);
        frozen.fresh = c.integer("frozen.fresh")? == 1;
        if let Some([u, v, w]) = frozen.previous.as_mut() {
            c.floats_into("frozen.previous_u", u)?;
            c.floats_into("frozen.previous_v", v)?;
            c.floats_into("frozen.previous_w", w)?;
            frozen.flow_step = c.float("frozen.flow_step")?;
        }
        Ok(())
    })
}

impl Checkpointed for CouplingClock {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        c.put_integers(prefix, [self.substeps_left, self.substeps, self.flow_steps]);
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        let k = c.integers(prefix)?;
        if k.len() != 3 {
            return Err(CheckpointError::Entry { name: prefix.into(), message: format!("{} values, not 3", k.len()) });
        }
        (self.substeps_left, self.substeps, self.flow_steps) = (k[0], k[1], k[2]);
        Ok(())
    }
}

impl Checkpointed for Feedback {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        let [force_x, force_y, force_z] = &self.force;
        for (name, values) in
            [("fx", &self.fx), ("fy", &self.fy), ("fz", &self.fz), ("force_x", force_x), ("force_y", force_y), ("force_z", force_z)]
        {
            c.put_floats(&format!("{prefix}.{name}"), values.iter().copied());
        }
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        let Feedback { fx, fy, fz, force, .. } = self;
        let [force_x, force_y, force_z] = force;
        for (name, values) in [("fx", fx), ("fy", fy), ("fz", fz), ("force_x", force_x), ("force_y", force_y), ("force_z", force_z)] {
            c.floats_into(&format!("{prefix}.{name}"), values)?;
        }
        Ok(())
    }
}

impl Checkpointed for ControlPlane {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        c.put_floats(&format!("{prefix}.unwrapped"), self.unwrapped.iter().copied());
        c.put_floats(&format!("{prefix}.wrapped"), self.wrapped.iter().copied());
        c.put_integers(&format!("{prefix}.current"), [self.current]);
        c.put_floats(&format!("{prefix}.count_times"), self.counts.iter().map(|x| x.0));
        c.put_integers(&format!("{prefix}.counts"), self.counts.iter().map(|x| x.1));
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        c.floats_into(&format!("{prefix}.unwrapped"), &mut self.unwrapped)?;
        c.floats_into(&format!("{prefix}.wrapped"), &mut self.wrapped)?;
        self.current = c.integer(&format!("{prefix}.current"))?;
        let times = c.floats(&format!("{prefix}.count_times"))?;
        self.counts = times.iter().copied().zip(c.integers(&format!("{prefix}.counts"))?.iter().copied()).collect();
        Ok(())
    }
}

impl Checkpointed for TransportStatistics {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        self.statistics.save(c, prefix);
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.statistics.restore(c, prefix)
    }
}

impl Checkpointed for TrajectoryRecord {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        c.put_floats(&format!("{prefix}.times"), self.times.iter().copied());
        c.put_floats(&format!("{prefix}.samples"), self.samples.iter().flatten().copied());
    }
    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.times = c.floats(&format!("{prefix}.times"))?.to_vec();
        let samples = c.floats_of(&format!("{prefix}.samples"), 6 * self.slots.len() * self.times.len())?;
        self.samples = samples.chunks_exact(6).map(|s| [s[0], s[1], s[2], s[3], s[4], s[5]]).collect();
        Ok(())
    }
}
