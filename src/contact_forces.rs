//! Sum the contact forces on every grain from its neighbour rows: grain–grain, grain–bed
//! hemisphere, grain–wall (z = 0) and grain–lid (z = z_L). Each grain writes only its own
//! force, torque and histories, in row order, so the result has the same bits for any
//! number of threads.

use crate::contact::{contact_point_velocity, hertz_mindlin, ContactGeometry, PairConstants};
use crate::neighbours::{BedGeometry, NeighbourLists, PeriodicBox};
use glam::DVec3;
use rayon::prelude::*;

/// Grain state gathered into contiguous arrays, indexed by grain.
pub struct GrainArrays<'a> {
    pub positions: &'a [DVec3],
    pub velocities: &'a [DVec3],
    pub angular_velocities: &'a [DVec3],
    pub radii: &'a [f64],
    pub masses: &'a [f64],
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
        let worst = if b.max_overlap_ratio > a.max_overlap_ratio
            || (b.max_overlap_ratio == a.max_overlap_ratio && b.worst_grain < a.worst_grain)
        {
            b
        } else {
            a
        };
        ContactStats {
            contacts: a.contacts + b.contacts,
            ..worst
        }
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
    constants: &PairConstants,
    history_dt: f64,
    forces: &mut [DVec3],
    torques: &mut [DVec3],
) -> ContactStats {
    let stride = lists.grains.stride;
    let bed_stride = lists.bed.stride.max(1);
    let grain_count = &lists.grains.count;
    let grain_index = &lists.grains.index;
    let bed_count = &lists.bed.count;
    let bed_index = &lists.bed.index;
    if lists.bed.history.is_empty() {
        lists
            .bed
            .history
            .resize(grains.positions.len(), DVec3::ZERO);
    }
    let bed_stride = if lists.bed.stride == 0 { 1 } else { bed_stride };
    lists
        .grains
        .history
        .par_chunks_mut(stride)
        .zip(lists.bed.history.par_chunks_mut(bed_stride))
        .zip(
            lists
                .wall_history
                .par_iter_mut()
                .zip(lists.lid_history.par_iter_mut()),
        )
        .zip(forces.par_iter_mut().zip(torques.par_iter_mut()))
        .enumerate()
        .with_min_len(256)
        .map(
            |(i, (((pair_history, bed_history), (wall_history, lid_history)), (force, torque)))| {
                let mut f = DVec3::ZERO;
                let mut t = DVec3::ZERO;
                let mut stats = ContactStats {
                    worst_grain: i,
                    ..Default::default()
                };
                let (xi, vi, wi, ri, mi) = (
                    grains.positions[i],
                    grains.velocities[i],
                    grains.angular_velocities[i],
                    grains.radii[i],
                    grains.masses[i],
                );
                let mut note = |overlap: f64, r_min: f64, counts: bool| {
                    if counts {
                        stats.contacts += 1;
                    }
                    let ratio = overlap / r_min;
                    if ratio > stats.max_overlap_ratio {
                        stats.max_overlap_ratio = ratio;
                    }
                };
                let start = i * stride;
                for k in 0..grain_count[i] as usize {
                    let j = grain_index[start + k] as usize;
                    let d = periodic.minimum_image(xi - grains.positions[j]);
                    let reach = ri + grains.radii[j];
                    let distance_sq = d.length_squared();
                    if distance_sq >= reach * reach {
                        pair_history[k] = DVec3::ZERO;
                        continue;
                    }
                    let distance = distance_sq.sqrt();
                    let n = d / distance;
                    let overlap = reach - distance;
                    let (ci, cj) = (ri - 0.5 * overlap, grains.radii[j] - 0.5 * overlap);
                    let mj = grains.masses[j];
                    let geometry = ContactGeometry {
                        normal: n,
                        overlap,
                        effective_radius: ri * grains.radii[j] / reach,
                        effective_mass: mi * mj / (mi + mj),
                        relative_velocity: contact_point_velocity(
                            n,
                            vi,
                            grains.velocities[j],
                            ci,
                            wi,
                            cj,
                            grains.angular_velocities[j],
                        ),
                    };
                    let c = hertz_mindlin(&geometry, constants, &mut pair_history[k], history_dt);
                    f += c.normal_force + c.tangential_force;
                    t -= ci * n.cross(c.tangential_force);
                    note(overlap, ri.min(grains.radii[j]), j > i);
                }
                // Fixed bodies: infinite mass (m* = m_i), at rest.
                let mut fixed = |d: DVec3,
                                 distance: f64,
                                 overlap: f64,
                                 effective_radius: f64,
                                 lever: f64,
                                 history: &mut DVec3| {
                    let n = d / distance;
                    let geometry = ContactGeometry {
                        normal: n,
                        overlap,
                        effective_radius,
                        effective_mass: mi,
                        relative_velocity: contact_point_velocity(
                            n,
                            vi,
                            DVec3::ZERO,
                            lever,
                            wi,
                            0.0,
                            DVec3::ZERO,
                        ),
                    };
                    let c = hertz_mindlin(&geometry, constants, history, history_dt);
                    f += c.normal_force + c.tangential_force;
                    t -= lever * n.cross(c.tangential_force);
                };
                if lists.bed.stride > 0 {
                    let start = i * lists.bed.stride;
                    for k in 0..bed_count[i] as usize {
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
                        fixed(
                            d,
                            distance,
                            overlap,
                            ri * rb / reach,
                            ri - 0.5 * overlap,
                            &mut bed_history[k],
                        );
                        note(overlap, ri.min(rb), true);
                    }
                }
                // The wall and the lid are planes: R* = R_i, lever = distance to the plane.
                let wall_overlap = ri - xi.z;
                if wall_overlap > 0.0 {
                    fixed(DVec3::Z, 1.0, wall_overlap, ri, xi.z, wall_history);
                    note(wall_overlap, ri, true);
                } else {
                    *wall_history = DVec3::ZERO;
                }
                let lid_overlap = xi.z + ri - periodic.lz;
                if lid_overlap > 0.0 {
                    fixed(
                        DVec3::NEG_Z,
                        1.0,
                        lid_overlap,
                        ri,
                        periodic.lz - xi.z,
                        lid_history,
                    );
                    note(lid_overlap, ri, true);
                } else {
                    *lid_history = DVec3::ZERO;
                }
                *force = f;
                *torque = t;
                stats
            },
        )
        .reduce(ContactStats::default, ContactStats::merge)
}
