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

/// What pass 1 leaves in each slot for pass 2 (resized with the lists; no allocation per step).
#[derive(Clone, Debug, Default)]
pub struct SlotTerms {
    /// Grain–grain slots: the force on the row's grain (the partner gets its negative), the
    /// arm n × F_t and δ_n/2, from which each side's torque −(R − δ_n/2) n × F_t follows.
    pub pair_force: Vec<DVec3>,
    pub pair_arm: Vec<DVec3>,
    pub pair_half_overlap: Vec<f64>,
    /// Grain–hemisphere slots: force and torque on the grain, and δ_n (0 when apart).
    pub bed_force: Vec<DVec3>,
    pub bed_torque: Vec<DVec3>,
    pub bed_overlap: Vec<f64>,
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
    terms: &mut SlotTerms,
    forces: &mut [DVec3],
    torques: &mut [DVec3],
) -> ContactStats {
    let pairs = lists.grains.index.len();
    terms.pair_force.resize(pairs, DVec3::ZERO);
    terms.pair_arm.resize(pairs, DVec3::ZERO);
    terms.pair_half_overlap.resize(pairs, 0.0);
    let bed_slots = lists.bed.index.len();
    terms.bed_force.resize(bed_slots, DVec3::ZERO);
    terms.bed_torque.resize(bed_slots, DVec3::ZERO);
    terms.bed_overlap.resize(bed_slots, 0.0);

    // Pass 1a: every grain–grain pair once.
    let rows = &mut lists.grains;
    rows.history
        .par_iter_mut()
        .zip(terms.pair_force.par_iter_mut().zip(terms.pair_arm.par_iter_mut()).zip(terms.pair_half_overlap.par_iter_mut()))
        .zip(rows.index.par_iter().zip(rows.row_of.par_iter()))
        .with_min_len(512)
        .for_each(|((history, ((force, arm), half_overlap)), (&j, &i))| {
            let (i, j) = (i as usize, j as usize);
            let (ri, rj) = (grains.radii[i], grains.radii[j]);
            let d = periodic.minimum_image(grains.positions[i] - grains.positions[j]);
            let reach = ri + rj;
            let distance_sq = d.length_squared();
            if distance_sq >= reach * reach {
                *history = DVec3::ZERO;
                *force = DVec3::ZERO;
                *arm = DVec3::ZERO;
                *half_overlap = 0.0;
                return;
            }
            let distance = distance_sq.sqrt();
            // One division: n_ji = (−d)·(1/r) stays the exact negation of n_ij.
            let n = d * (1.0 / distance);
            let overlap = reach - distance;
            let geometry = ContactGeometry {
                normal: n,
                overlap,
                relative_velocity: contact_point_velocity(
                    n,
                    grains.velocities[i],
                    grains.velocities[j],
                    ri - 0.5 * overlap,
                    grains.angular_velocities[i],
                    rj - 0.5 * overlap,
                    grains.angular_velocities[j],
                ),
            };
            let c = hertz_mindlin(&geometry, &kinds.grain_grain, history, history_dt);
            *force = c.normal_force + c.tangential_force;
            *arm = n.cross(c.tangential_force);
            *half_overlap = 0.5 * overlap;
        });

    // Pass 1b: every grain–hemisphere pair (infinite mass: m* = m_i, at rest).
    let bed_rows = &mut lists.bed;
    bed_rows
        .history
        .par_iter_mut()
        .zip(terms.bed_force.par_iter_mut().zip(terms.bed_torque.par_iter_mut()).zip(terms.bed_overlap.par_iter_mut()))
        .zip(bed_rows.index.par_iter().zip(bed_rows.row_of.par_iter()))
        .with_min_len(512)
        .for_each(|((history, ((force, torque), bed_overlap)), (&b, &i))| {
            let (i, b) = (i as usize, b as usize);
            let (ri, rb) = (grains.radii[i], bed.radii[b]);
            let d = periodic.minimum_image(grains.positions[i] - bed.centres[b]);
            let reach = ri + rb;
            let distance_sq = d.length_squared();
            if distance_sq >= reach * reach {
                *history = DVec3::ZERO;
                *force = DVec3::ZERO;
                *torque = DVec3::ZERO;
                *bed_overlap = 0.0;
                return;
            }
            let distance = distance_sq.sqrt();
            let overlap = reach - distance;
            let (f, t) = against_fixed(d * (1.0 / distance), overlap, ri - 0.5 * overlap, grains, i, &kinds.grain_bed, history, history_dt);
            *force = f;
            *torque = t;
            *bed_overlap = overlap;
        });

    // Pass 2: each grain sums its pairs in a fixed order (its row, its reverse slots, the bed),
    // then adds the wall and the lid; the statistics count each grain–grain pair in its row.
    let terms = &*terms;
    let rows = &lists.grains;
    let bed_rows = &lists.bed;
    forces
        .par_iter_mut()
        .zip(torques.par_iter_mut())
        .zip(lists.wall_history.par_iter_mut().zip(lists.lid_history.par_iter_mut()))
        .enumerate()
        .with_min_len(256)
        .map(|(i, ((force, torque), (wall_history, lid_history)))| {
            let ri = grains.radii[i];
            let (mut f, mut t) = (DVec3::ZERO, DVec3::ZERO);
            let (mut contacts, mut largest) = (0u64, 0.0f64);
            for s in rows.range(i) {
                let half_overlap = terms.pair_half_overlap[s];
                f += terms.pair_force[s];
                t -= (ri - half_overlap) * terms.pair_arm[s];
                if half_overlap > 0.0 {
                    contacts += 1;
                    largest = largest.max(2.0 * half_overlap / ri.min(grains.radii[rows.index[s] as usize]));
                }
            }
            for &s in rows.reverse(i) {
                let s = s as usize;
                // On the second grain: −F at lever c_j along +n, so its torque is −c_j n × F_t too.
                f -= terms.pair_force[s];
                t -= (ri - terms.pair_half_overlap[s]) * terms.pair_arm[s];
            }
            for s in bed_rows.range(i) {
                f += terms.bed_force[s];
                t += terms.bed_torque[s];
                let overlap = terms.bed_overlap[s];
                if overlap > 0.0 {
                    contacts += 1;
                    largest = largest.max(overlap / ri.min(bed.radii[bed_rows.index[s] as usize]));
                }
            }
            // The wall and the lid are planes: R* = R_i, lever = distance to the plane.
            let z = grains.positions[i].z;
            let wall_overlap = ri - z;
            if wall_overlap > 0.0 {
                let (wf, wt) = against_fixed(DVec3::Z, wall_overlap, z, grains, i, &kinds.grain_wall, wall_history, history_dt);
                (f, t) = (f + wf, t + wt);
                contacts += 1;
                largest = largest.max(wall_overlap / ri);
            } else {
                *wall_history = DVec3::ZERO;
            }
            let lid_overlap = z + ri - periodic.lz;
            if lid_overlap > 0.0 {
                let (lf, lt) =
                    against_fixed(DVec3::NEG_Z, lid_overlap, periodic.lz - z, grains, i, &kinds.grain_wall, lid_history, history_dt);
                (f, t) = (f + lf, t + lt);
                contacts += 1;
                largest = largest.max(lid_overlap / ri);
            } else {
                *lid_history = DVec3::ZERO;
            }
            *force = f;
            *torque = t;
            ContactStats { contacts, max_overlap_ratio: largest, worst_grain: i }
        })
        .reduce(ContactStats::default, ContactStats::merge)
}

/// Force and torque on grain i from a fixed body (hemisphere or plane) touching it along `n`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn against_fixed(
    n: DVec3,
    overlap: f64,
    lever: f64,
    grains: &GrainArrays,
    i: usize,
    pair: &PairCoefficients,
    history: &mut DVec3,
    history_dt: f64,
) -> (DVec3, DVec3) {
    let geometry = ContactGeometry {
        normal: n,
        overlap,
        relative_velocity: contact_point_velocity(
            n,
            grains.velocities[i],
            DVec3::ZERO,
            lever,
            grains.angular_velocities[i],
            0.0,
            DVec3::ZERO,
        ),
    };
    let c = hertz_mindlin(&geometry, pair, history, history_dt);
    (c.normal_force + c.tangential_force, -lever * n.cross(c.tangential_force))
}
