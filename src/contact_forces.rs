//! Sum the contact forces on every grain: grain–grain, grain–bed hemisphere, grain–wall
//! (z = 0) and grain–lid (z = z_L). Pass 1 evaluates each listed pair once, in the row of
//! its lower grain, and keeps the reaction for the partner in a slot of its own; pass 2 lets
//! every grain gather the reactions of its pairs through the reverse index, in slot order.
//! No grain writes another's force, so the sums have the same bits for any number of
//! threads. One grain species per scene: every pair of a kind shares its coefficients.

use crate::contact::{contact_point_velocity, hertz_mindlin, ContactGeometry, PairCoefficients};
use crate::neighbours::{BedGeometry, NeighbourLists, PeriodicBox};
use glam::DVec3;
use rayon::prelude::*;

/// Grain state gathered into contiguous arrays, indexed by grain.
pub struct GrainArrays<'a> {
    pub positions: &'a [DVec3],
    pub velocities: &'a [DVec3],
    pub angular_velocities: &'a [DVec3],
    pub radii: &'a [f64],
}

/// The coefficients of the three kinds of contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinds {
    pub grain_grain: PairCoefficients,
    pub grain_bed: PairCoefficients,
    pub grain_wall: PairCoefficients,
}

/// Per-slot reactions for pass 2, laid out like the neighbour rows (allocated once).
#[derive(Clone, Debug, Default)]
pub struct PairReactions {
    /// Force on the second grain of the pair.
    pub force: Vec<DVec3>,
    /// Torque on the second grain of the pair.
    pub torque: Vec<DVec3>,
}

impl PairReactions {
    pub fn new(slots: usize) -> Self {
        PairReactions { force: vec![DVec3::ZERO; slots], torque: vec![DVec3::ZERO; slots] }
    }
}

/// What the contact pass saw, for the time series and the run checks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactStats {
    /// Touching pairs; a grain–grain pair counts once.
    pub contacts: u64,
    /// The largest δ_n over the smaller radius of the pair.
    pub max_overlap_ratio: f64,
    /// The grain in that contact (the lowest index on ties).
    pub worst_grain: usize,
}

impl ContactStats {
    fn merge(a: ContactStats, b: ContactStats) -> ContactStats {
        let worst =
            if b.max_overlap_ratio > a.max_overlap_ratio || (b.max_overlap_ratio == a.max_overlap_ratio && b.worst_grain < a.worst_grain) {
                b
            } else {
                a
            };
        ContactStats { contacts: a.contacts + b.contacts, ..worst }
    }
}

/// Contact forces and torques on every grain (overwritten, not added). `history_dt` is the
/// time over which tangential histories advance: Δt_p in a step, 0 when only evaluating.
#[allow(clippy::too_many_arguments)]
pub fn contact_forces(
    grains: &GrainArrays,
    lists: &mut NeighbourLists,
    bed: &BedGeometry,
    periodic: &PeriodicBox,
    kinds: &ContactKinds,
    history_dt: f64,
    reactions: &mut PairReactions,
    forces: &mut [DVec3],
    torques: &mut [DVec3],
) -> ContactStats {
    let stride = lists.grains.stride;
    let bed_stride = lists.bed.stride;
    if bed_stride == 0 && lists.bed.history.len() != grains.positions.len() {
        // No bed: one empty slot per grain keeps the rows aligned for the parallel zip.
        lists.bed.history.resize(grains.positions.len(), DVec3::ZERO);
    }
    let (grain_count, grain_index) = (&lists.grains.count, &lists.grains.index);
    let (bed_count, bed_index) = (&lists.bed.count, &lists.bed.index);
    let stats = lists
        .grains
        .history
        .par_chunks_mut(stride)
        .zip(reactions.force.par_chunks_mut(stride).zip(reactions.torque.par_chunks_mut(stride)))
        .zip(lists.bed.history.par_chunks_mut(bed_stride.max(1)))
        .zip(lists.wall_history.par_iter_mut().zip(lists.lid_history.par_iter_mut()))
        .zip(forces.par_iter_mut().zip(torques.par_iter_mut()))
        .enumerate()
        .with_min_len(256)
        .map(|(i, ((((pair_history, (reaction_force, reaction_torque)), bed_history), (wall_history, lid_history)), (force, torque)))| {
            let mut f = DVec3::ZERO;
            let mut t = DVec3::ZERO;
            let mut stats = ContactStats { worst_grain: i, ..Default::default() };
            let (xi, vi, wi, ri) = (grains.positions[i], grains.velocities[i], grains.angular_velocities[i], grains.radii[i]);
            let mut note = |overlap: f64, r_min: f64, counts: bool| {
                stats.contacts += counts as u64;
                stats.max_overlap_ratio = stats.max_overlap_ratio.max(overlap / r_min);
            };
            let start = i * stride;
            for k in 0..grain_count[i] as usize {
                let j = grain_index[start + k] as usize;
                let d = periodic.minimum_image(xi - grains.positions[j]);
                let rj = grains.radii[j];
                let reach = ri + rj;
                let distance_sq = d.length_squared();
                if distance_sq >= reach * reach {
                    pair_history[k] = DVec3::ZERO;
                    reaction_force[k] = DVec3::ZERO;
                    reaction_torque[k] = DVec3::ZERO;
                    continue;
                }
                let distance = distance_sq.sqrt();
                // One division: n_ji = (−d)·(1/r) stays the exact negation of n_ij.
                let n = d * (1.0 / distance);
                let overlap = reach - distance;
                let (ci, cj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
                let geometry = ContactGeometry {
                    normal: n,
                    overlap,
                    relative_velocity: contact_point_velocity(n, vi, grains.velocities[j], ci, wi, cj, grains.angular_velocities[j]),
                };
                let c = hertz_mindlin(&geometry, &kinds.grain_grain, &mut pair_history[k], history_dt);
                let total = c.normal_force + c.tangential_force;
                let arm = n.cross(c.tangential_force);
                f += total;
                t -= ci * arm;
                // On j: the force −F at lever c_j along +n, so the torque is −c_j n × F_t too.
                reaction_force[k] = -total;
                reaction_torque[k] = -cj * arm;
                note(overlap, ri.min(rj), true);
            }
            // Fixed bodies: infinite mass (m* = m_i), at rest.
            let mut fixed = |n: DVec3, overlap: f64, pair: &PairCoefficients, lever: f64, history: &mut DVec3| {
                let geometry = ContactGeometry {
                    normal: n,
                    overlap,
                    relative_velocity: contact_point_velocity(n, vi, DVec3::ZERO, lever, wi, 0.0, DVec3::ZERO),
                };
                let c = hertz_mindlin(&geometry, pair, history, history_dt);
                f += c.normal_force + c.tangential_force;
                t -= lever * n.cross(c.tangential_force);
            };
            let start = i * bed_stride;
            for k in 0..if bed_stride > 0 { bed_count[i] as usize } else { 0 } {
                let b = bed_index[start + k] as usize;
                let d = periodic.minimum_image(xi - bed.centres[b]);
                let rb = bed.radii[b];
                let reach = ri + rb;
                let distance_sq = d.length_squared();
                if distance_sq >= reach * reach {
                    bed_history[k] = DVec3::ZERO;
                    continue;
                }
                let distance = distance_sq.sqrt();
                let overlap = reach - distance;
                fixed(d * (1.0 / distance), overlap, &kinds.grain_bed, ri - 0.5 * overlap, &mut bed_history[k]);
                note(overlap, ri.min(rb), true);
            }
            // The wall and the lid are planes: R* = R_i, lever = distance to the plane.
            let wall_overlap = ri - xi.z;
            if wall_overlap > 0.0 {
                fixed(DVec3::Z, wall_overlap, &kinds.grain_wall, xi.z, wall_history);
                note(wall_overlap, ri, true);
            } else {
                *wall_history = DVec3::ZERO;
            }
            let lid_overlap = xi.z + ri - periodic.lz;
            if lid_overlap > 0.0 {
                fixed(DVec3::NEG_Z, lid_overlap, &kinds.grain_wall, periodic.lz - xi.z, lid_history);
                note(lid_overlap, ri, true);
            } else {
                *lid_history = DVec3::ZERO;
            }
            *force = f;
            *torque = t;
            stats
        })
        .reduce(ContactStats::default, ContactStats::merge);
    let grain_rows = &lists.grains;
    forces.par_iter_mut().zip(torques.par_iter_mut()).enumerate().with_min_len(256).for_each(|(j, (force, torque))| {
        for &slot in grain_rows.reverse(j) {
            *force += reactions.force[slot as usize];
            *torque += reactions.torque[slot as usize];
        }
    });
    stats
}
