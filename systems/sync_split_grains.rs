//! `Record`, first, in a run split over ranks (`SplitGrains`): before a series row or a snapshot,
//! every grain's state from the rank that owns it, so that the row's sums (in grain order) and
//! the snapshot are those of one rank. `sync_grains` also serves a list rebuild, a checkpoint and
//! (coupled) the end of each flow step.

use super::components::*;
use super::resources::{Clock, ContactState, Output, QuiescenceState, Series, SplitGrains};
use super::saved_state::GrainVectors;
use bevy_ecs::prelude::*;
use glam::DVec3;

/// `Record`: the grains' state from their owners when a row or a snapshot is due.
pub fn sync_split_grains(world: &mut World) {
    if !world.contains_resource::<SplitGrains>() {
        return;
    }
    let step = world.resource::<Clock>().step;
    let row_due = step.is_multiple_of(world.resource::<Series>().every_steps);
    let snapshot_due = world.get_resource::<Output>().is_some_and(|o| o.snapshot_every != 0 && step.is_multiple_of(o.snapshot_every));
    if row_due || snapshot_due {
        sync_grains(world, false);
    }
}

/// Every grain's position, velocity, angular velocity, force and torque, in coupled runs its
/// fluid velocity, fluid derivatives and hydrodynamic impulse, with quiescence its sleep (and,
/// with `histories`, every contact history) from the rank that owns it to every rank; nothing without a split. Every
/// rank must call it at the same step.
pub fn sync_grains(world: &mut World, histories: bool) {
    let Some(mut split) = world.remove_resource::<SplitGrains>() else { return };
    let n = split.0.owner.len();
    // Every rank has the same components on the same grains, so every rank syncs the same ones.
    let present = SYNCED.each_ref().map(|s| (s.present)(world));
    let chosen = || SYNCED.iter().zip(present).filter_map(|(s, p)| p.then_some(s));
    let width: usize = chosen().map(|s| s.width).sum();
    let mut values = std::mem::take(&mut split.0.values);
    values.resize(width * n, 0.0);
    let mut offset = 0;
    for s in chosen() {
        (s.pack)(world, &mut values, width, offset);
        offset += s.width;
    }
    split.0.sync_per_grain(&mut values, width);
    let mut offset = 0;
    for s in chosen() {
        (s.unpack)(world, &values, width, offset);
        offset += s.width;
    }
    split.0.values = values;
    if histories {
        split.0.sync_histories(&mut world.resource_mut::<ContactState>().lists);
    }
    world.insert_resource(split);
}

/// What sleepers keep, from the owners, for a checkpoint: each grain's fixed-contact sums and
/// contact force and torque, and each pair's term (its row's owner evaluated it, or kept it
/// asleep). Nothing without a split or without quiescence; every rank must call it at the same
/// step. A rebuild needs none of it: it evaluates every contact again.
pub fn sync_kept(world: &mut World) {
    if !world.contains_resource::<QuiescenceState>() {
        return;
    }
    let Some(mut removed) = world.remove_resource::<SplitGrains>() else { return };
    let split = &mut removed.0;
    world.resource_scope(|world, mut q: Mut<QuiescenceState>| {
        let q = &mut *q;
        let mut state = world.resource_mut::<ContactState>();
        let state = &mut *state;
        let n = state.positions.len();
        let mut values = std::mem::take(&mut split.values);
        values.resize(12 * n, 0.0);
        for (k, a) in [&q.fixed_forces, &q.fixed_torques, &state.forces, &state.torques].into_iter().enumerate() {
            for (s, v) in a.iter().enumerate() {
                values[12 * s + 3 * k..12 * s + 3 * k + 3].copy_from_slice(&v.to_array());
            }
        }
        split.sync_per_grain(&mut values, 12);
        for (k, a) in [&mut q.fixed_forces, &mut q.fixed_torques, &mut state.forces, &mut state.torques].into_iter().enumerate() {
            for (s, v) in a.iter_mut().enumerate() {
                *v = DVec3::from_slice(&values[12 * s + 3 * k..12 * s + 3 * k + 3]);
            }
        }
        split.values = values;
        crate::grain_split::sync_slots(
            split,
            &state.lists.grains.start,
            &mut state.terms.pairs,
            7,
            |t, out| {
                out[..3].copy_from_slice(&t.force.to_array());
                out[3..6].copy_from_slice(&t.arm.to_array());
                out[6] = t.half_overlap;
            },
            |t, from| {
                (t.force, t.arm, t.half_overlap) = (DVec3::from_slice(&from[..3]), DVec3::from_slice(&from[3..6]), from[6]);
            },
        );
    });
    world.insert_resource(removed);
}

/// A per-grain component that a sync carries: its vectors, packed at `offset` of each grain's
/// `width` values.
struct Synced {
    width: usize,
    present: fn(&mut World) -> bool,
    pack: fn(&mut World, &mut [f64], usize, usize),
    unpack: fn(&mut World, &[f64], usize, usize),
}

const fn synced<T: GrainVectors>() -> Synced {
    Synced { width: 3 * T::NAMES.len(), present: present::<T>, pack: pack::<T>, unpack: unpack::<T> }
}

/// The components of a grain's state that its owner alone keeps current.
const SYNCED: [Synced; 9] = [
    synced::<Position>(),
    synced::<Velocity>(),
    synced::<AngularVelocity>(),
    synced::<Force>(),
    synced::<Torque>(),
    synced::<FluidAtParticle>(),
    synced::<FluidDerivativesAtParticle>(),
    synced::<HydrodynamicImpulse>(),
    synced::<Quiescent>(),
];

fn present<T: GrainVectors>(world: &mut World) -> bool {
    world.query_filtered::<(), (With<T>, With<GrainIndex>)>().iter(world).next().is_some()
}

fn pack<T: GrainVectors>(world: &mut World, values: &mut [f64], width: usize, offset: usize) {
    for (i, value) in world.query::<(&GrainIndex, &T)>().iter(world) {
        let at = width * i.0 as usize + offset;
        for k in 0..T::NAMES.len() {
            values[at + 3 * k..at + 3 * k + 3].copy_from_slice(&value.get(k).to_array());
        }
    }
}

fn unpack<T: GrainVectors>(world: &mut World, values: &[f64], width: usize, offset: usize) {
    for (i, mut value) in world.query::<(&GrainIndex, &mut T)>().iter_mut(world) {
        let at = width * i.0 as usize + offset;
        for k in 0..T::NAMES.len() {
            value.set(k, DVec3::from_slice(&values[at + 3 * k..at + 3 * k + 3]));
        }
    }
}
