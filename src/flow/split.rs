//! The flow solver's work split over ranks (issue 13). Each rank keeps the whole spectral state
//! but advances only its own groups of modes (whole z columns, for the tridiagonal solves), and
//! makes the nonlinear products of only its own planes (whole x–y planes, for the FFTs). Each
//! RK3 substep therefore moves:
//!
//! * the advection: each rank forms N = −∇·(u u) on its planes from the products (the z
//!   derivatives need the products of one plane beyond its own on either side, which it makes
//!   itself from the velocity of those planes), and sends every other rank the blocks of N that
//!   fall in that rank's groups (an all-to-all of 3 fields, where the 6 products would be twice
//!   the bytes);
//! * the velocity: between the substeps of a step each rank receives u, v and w of the other
//!   ranks' groups on only the planes its next physical pass reads (an all-to-all); after the
//!   step's last substep it gathers every group's velocity on every plane (an all-gather), so
//!   that every rank holds the whole velocity for the grains' interpolation, the diagnostics
//!   and output, all of which then run as on one rank.
//!   The rest of a group's state (p and the last explicit terms) only its rank needs; it is
//!   gathered only for a checkpoint (`share_state`).
//!
//! Every value is computed by the same arithmetic, on the same inputs, as on one rank, and
//! collectives only copy: a run has the same bits on any number of ranks. The state is stored
//! whole on every rank (memory does not shrink with the rank count; the README's scaling
//! section gives the bytes each rank moves per step).

use crate::ranks::{Counts, Ranks};
use rustfft::num_complex::Complex64;
use std::ops::Range;

/// The planes of each field of N: N_u and N_v (fields 0, 1) live at the n cell centres, N_w
/// (field 2) on the interior faces 1 … n − 1; face j is the rank's of centre j.
pub fn term_planes(centres: &Range<usize>, field: usize) -> Range<usize> {
    if field < 2 {
        centres.clone()
    } else {
        centres.start.max(1)..centres.end.max(1)
    }
}

/// The planes whose products the rank with `centres` makes: the centres' (uu, uv, vv, ww) from
/// the one below its own (ww there for N_w on its lowest face), and the interior faces' (uw,
/// vw) from its own to the one above its top centre (for N_u, N_v there). All of them on one rank.
pub fn product_planes(centres: &Range<usize>, nz: usize) -> [Range<usize>; 2] {
    [centres.start.saturating_sub(1)..centres.end, centres.start.max(1)..(centres.end + 1).min(nz)]
}

/// The planes of u and v (centres) and of w (faces) that the physical pass of the rank with
/// `centres` reads for its products (`product_planes`): the centres from the one below its
/// own to the one above, and the interior faces around them.
pub fn velocity_planes(centres: &Range<usize>, nz: usize) -> [Range<usize>; 2] {
    [centres.start.saturating_sub(1)..(centres.end + 1).min(nz), centres.start.saturating_sub(1).max(1)..(centres.end + 1).min(nz)]
}

/// Who owns which groups and planes, and the buffers of the exchanges (allocated once).
#[derive(Clone, Debug)]
pub struct FlowSplit {
    /// This rank and the rank count.
    pub ranks: Ranks,
    /// The groups of modes each rank advances.
    pub groups: Vec<Range<usize>>,
    /// The cell-centre planes each rank makes the products of.
    pub planes: Vec<Range<usize>>,
    /// Complex values per group of the state, and of the products.
    state_chunk: usize,
    /// Where u, v (together) and w lie in a group's state chunk, in complex values.
    velocity_ranges: [Range<usize>; 2],
    /// Complex values per group of N, and where N_u, N_v and N_w start in it.
    terms_chunk: usize,
    terms_offsets: [usize; 3],
    /// Complex values per plane of a group.
    block: usize,
    /// Cell planes (and faces: one more).
    nz: usize,
    /// The N this rank sends to each other rank, and receives from each (none to itself).
    terms_to: Counts,
    terms_from: Counts,
    /// The same for the velocity between substeps.
    planes_to: Counts,
    planes_from: Counts,
    /// Each rank's groups in the state, and of their velocity, as f64 values.
    state_counts: Counts,
    velocity_counts: Counts,
    /// Each rank's planes of the per-plane statistics (3 values a plane).
    stats_counts: Counts,
    /// Each rank's groups of the per-group divergence.
    group_counts: Counts,
    send: Vec<f64>,
    receive: Vec<f64>,
}

impl FlowSplit {
    /// The split of `groups` groups and `nz` planes over `ranks`. Every rank needs a plane;
    /// a rank may own no group (a grid with fewer groups than ranks), and then waits in the
    /// z solves.
    pub fn new(
        ranks: Ranks,
        groups: usize,
        nz: usize,
        block: usize,
        (state_chunk, terms_chunk): (usize, usize),
        velocity_ranges: [Range<usize>; 2],
        terms_offsets: [usize; 3],
    ) -> Result<FlowSplit, String> {
        if nz < ranks.size {
            return Err(format!(
                "the flow grid's {nz} planes cannot be split over {} ranks: run it on at most {nz} ranks, or on a grid of at least {} planes",
                ranks.size, ranks.size
            ));
        }
        let group_ranges: Vec<_> = (0..ranks.size).map(|r| ranks.share(groups, r)).collect();
        let plane_ranges: Vec<_> = (0..ranks.size).map(|r| ranks.share(nz, r)).collect();
        let terms = |groups: &Range<usize>, planes: &Range<usize>| -> usize {
            groups.len() * (0..3).map(|k| term_planes(planes, k).len()).sum::<usize>() * block * 2
        };
        let me = ranks.rank;
        let unless_mine = |r: usize, n: usize| if r == me { 0 } else { n };
        let terms_to = Counts::new(group_ranges.iter().enumerate().map(|(r, g)| unless_mine(r, terms(g, &plane_ranges[me]))));
        let terms_from = Counts::new(plane_ranges.iter().enumerate().map(|(r, p)| unless_mine(r, terms(&group_ranges[me], p))));
        // u and v on the centre planes a pass reads, w on its faces.
        let read = |planes: &Range<usize>| -> usize {
            let [centres, faces] = velocity_planes(planes, nz);
            (2 * centres.len() + faces.len()) * block * 2
        };
        let planes_to = Counts::new(plane_ranges.iter().enumerate().map(|(r, p)| unless_mine(r, group_ranges[me].len() * read(p))));
        let planes_from = Counts::new(group_ranges.iter().enumerate().map(|(r, g)| unless_mine(r, g.len() * read(&plane_ranges[me]))));
        let state_counts = Counts::new(group_ranges.iter().map(|g| g.len() * state_chunk * 2));
        let velocity_len: usize = velocity_ranges.iter().map(|r| r.len()).sum();
        let velocity_counts = Counts::new(group_ranges.iter().map(|g| g.len() * velocity_len * 2));
        let stats_counts = Counts::new(plane_ranges.iter().map(|p| p.len() * 3));
        let group_counts = Counts::new(group_ranges.iter().map(|g| g.len()));
        let largest = [
            terms_to.total,
            terms_from.total,
            state_counts.total,
            stats_counts.total,
            group_counts.total,
            planes_to.total,
            planes_from.total,
        ]
        .into_iter()
        .max()
        .unwrap_or(0);
        Ok(FlowSplit {
            ranks,
            groups: group_ranges,
            planes: plane_ranges,
            state_chunk,
            velocity_ranges,
            terms_chunk,
            terms_offsets,
            block,
            nz,
            terms_to,
            terms_from,
            planes_to,
            planes_from,
            state_counts,
            velocity_counts,
            stats_counts,
            group_counts,
            send: vec![0.0; largest],
            receive: vec![0.0; largest],
        })
    }

    /// This rank's groups.
    pub fn my_groups(&self) -> Range<usize> {
        self.groups[self.ranks.rank].clone()
    }

    /// This rank's planes.
    pub fn my_planes(&self) -> Range<usize> {
        self.planes[self.ranks.rank].clone()
    }

    /// Hand each rank N of this rank's planes in that rank's groups, and take theirs in this
    /// rank's groups: afterwards this rank's groups hold every plane. (This rank's planes in
    /// its own groups are in place already.)
    pub fn exchange_terms(&mut self, terms: &mut [Complex64]) {
        let me = self.ranks.rank;
        let mut at = 0;
        for (_, groups) in others(&self.groups, me) {
            for g in groups.clone() {
                for k in 0..3 {
                    let planes = term_planes(&self.planes[me], k);
                    let start = g * self.terms_chunk + self.terms_offsets[k];
                    at = pack(&terms[start + planes.start * self.block..start + planes.end * self.block], &mut self.send, at);
                }
            }
        }
        self.ranks.all_to_all(&self.send, &self.terms_to, &mut self.receive, &self.terms_from);
        let mut at = 0;
        for (_, planes) in others(&self.planes, me) {
            for g in self.groups[me].clone() {
                for k in 0..3 {
                    let planes = term_planes(planes, k);
                    let start = g * self.terms_chunk + self.terms_offsets[k];
                    at = unpack(&self.receive, at, &mut terms[start + planes.start * self.block..start + planes.end * self.block]);
                }
            }
        }
    }

    /// Gather every rank's groups of the velocity (u, v, w), so that every rank holds the
    /// whole velocity.
    pub fn share_velocity(&mut self, state: &mut [Complex64]) {
        let mut at = 0;
        for g in self.my_groups() {
            for r in &self.velocity_ranges {
                at = pack(&state[g * self.state_chunk + r.start..g * self.state_chunk + r.end], &mut self.send, at);
            }
        }
        self.ranks.all_gather(&self.send[..at], &mut self.receive, &self.velocity_counts);
        let me = self.ranks.rank;
        for (r, groups) in others(&self.groups, me) {
            let mut at = self.velocity_counts.of(r).start;
            for g in groups.clone() {
                for v in &self.velocity_ranges {
                    at = unpack(&self.receive, at, &mut state[g * self.state_chunk + v.start..g * self.state_chunk + v.end]);
                }
            }
        }
    }

    /// Between substeps: hand each rank u, v and w of this rank's groups on the planes its
    /// physical pass reads (`velocity_planes`), and take the other ranks' groups on this rank's.
    pub fn share_velocity_planes(&mut self, state: &mut [Complex64]) {
        let me = self.ranks.rank;
        let (chunk, block, nz) = (self.state_chunk, self.block, self.nz);
        // u, v and w start at these offsets of a group's chunk: u and v together, w after.
        let starts = [self.velocity_ranges[0].start, self.velocity_ranges[0].start + nz * block, self.velocity_ranges[1].start];
        let spans = |g: usize, planes: &Range<usize>| {
            let [centres, faces] = velocity_planes(planes, nz);
            [(starts[0], centres.clone()), (starts[1], centres), (starts[2], faces)]
                .map(|(start, z)| g * chunk + start + z.start * block..g * chunk + start + z.end * block)
        };
        let mut at = 0;
        for (_, planes) in others(&self.planes, me) {
            for g in self.groups[me].clone() {
                for span in spans(g, planes) {
                    at = pack(&state[span], &mut self.send, at);
                }
            }
        }
        self.ranks.all_to_all(&self.send, &self.planes_to, &mut self.receive, &self.planes_from);
        let mut at = 0;
        for (_, groups) in others(&self.groups, me) {
            for g in groups.clone() {
                for span in spans(g, &self.planes[me]) {
                    at = unpack(&self.receive, at, &mut state[span]);
                }
            }
        }
    }

    /// Gather every rank's groups of the whole state (for a checkpoint), so that every rank
    /// holds it.
    pub fn share_state(&mut self, state: &mut [Complex64]) {
        let mine = self.my_groups();
        let local = &state[mine.start * self.state_chunk..mine.end * self.state_chunk];
        let n = pack(local, &mut self.send, 0);
        self.ranks.all_gather(&self.send[..n], &mut self.receive, &self.state_counts);
        unpack(&self.receive, 0, &mut state[..self.state_counts.total / 2]);
    }

    /// Gather each rank's per-plane values (rate, index of the first bad value or −1, the value).
    pub fn share_plane_stats(&mut self, stats: &mut [[f64; 3]]) {
        let mine = self.my_planes();
        let n = 3 * mine.len();
        self.send[..n].iter_mut().zip(stats[mine].iter().flatten()).for_each(|(a, &b)| *a = b);
        self.ranks.all_gather(&self.send[..n], &mut self.receive, &self.stats_counts);
        for (s, v) in stats.iter_mut().zip(self.receive.chunks_exact(3)) {
            s.copy_from_slice(v);
        }
    }

    /// Gather each rank's per-group values.
    pub fn share_per_group(&mut self, values: &mut [f64]) {
        let mine = self.my_groups();
        let n = mine.len();
        self.send[..n].copy_from_slice(&values[mine]);
        self.ranks.all_gather(&self.send[..n], &mut self.receive, &self.group_counts);
        values.copy_from_slice(&self.receive[..values.len()]);
    }

    /// The bytes this rank sends in one RK3 step (three substeps of N out, two of the
    /// velocity's planes out and one of its whole groups to every other rank), for the README's
    /// scaling model.
    pub fn bytes_sent_per_step(&self) -> usize {
        let velocity = self.velocity_counts.of(self.ranks.rank).len() * (self.ranks.size - 1);
        8 * (3 * self.terms_to.total + 2 * self.planes_to.total + velocity)
    }
}

/// Each other rank's share of `shares` (indexed by rank), with its rank: what goes to or comes
/// from another rank (a rank's own share is in place already).
fn others<T>(shares: &[T], me: usize) -> impl Iterator<Item = (usize, &T)> {
    shares.iter().enumerate().filter(move |&(r, _)| r != me)
}

/// Complex values as their (re, im) pairs, without a copy: `Complex<f64>` is `repr(C)`.
fn floats(values: &[Complex64]) -> &[f64] {
    // SAFETY: Complex<f64> is repr(C) { re: f64, im: f64 }, so n of them are 2n f64 in order.
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast::<f64>(), 2 * values.len()) }
}

fn floats_mut(values: &mut [Complex64]) -> &mut [f64] {
    // SAFETY: as in `floats`.
    unsafe { std::slice::from_raw_parts_mut(values.as_mut_ptr().cast::<f64>(), 2 * values.len()) }
}

fn pack(values: &[Complex64], out: &mut [f64], at: usize) -> usize {
    let n = 2 * values.len();
    out[at..at + n].copy_from_slice(floats(values));
    at + n
}

fn unpack(from: &[f64], at: usize, values: &mut [Complex64]) -> usize {
    let n = 2 * values.len();
    floats_mut(values).copy_from_slice(&from[at..at + n]);
    at + n
}
