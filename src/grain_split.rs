//! The grains' work split over ranks (issue 13), for DEM scenes. Every rank keeps every grain
//! and the same neighbour lists (rebuilt from the same synchronised state), but integrates and
//! forces only the grains it owns: those in its slab of the periodic x axis when the lists were
//! built. A grain another rank owns is a ghost here when it shares a listed pair with a grain
//! owned here; its state arrives from its owner in every substep (`ghost_exchange`), so each
//! owned grain's contacts see what they would see on one rank. Ownership changes only when the
//! lists are rebuilt, and before a rebuild (and before a record or a checkpoint) every rank
//! gathers every grain's state and contact histories from its owner (`sync`).
//!
//! Each pair term is computed by the same arithmetic on the same inputs as on one rank, and
//! every sum over a grain's contacts runs in the same slot order, so the arrays have the same bits
//! on any rank count.

use crate::neighbours::{NeighbourLists, Rows};
use crate::ranks::{Counts, Ranks};
use glam::DVec3;

/// Who owns which grain, which grains each rank ghosts, and the exchange buffers.
#[derive(Clone, Debug)]
pub struct GrainSplit {
    /// This rank and the rank count.
    pub ranks: Ranks,
    /// The owning rank of each grain slot.
    pub owner: Vec<u32>,
    /// Owned here, by slot.
    pub owned: Vec<bool>,
    /// The slots owned here, ascending.
    pub owned_slots: Vec<u32>,
    /// The slots whose contacts are evaluated here: owned and ghosts, ascending.
    pub evaluated: Vec<u32>,
    /// The owned slots each rank ghosts, rank after rank (ascending within each).
    send: Vec<u32>,
    send_counts: Counts,
    /// The ghosts here, by owning rank (ascending within each).
    receive: Vec<u32>,
    receive_counts: Counts,
    /// The neighbour-list build the split was made for.
    pub build: u64,
    out: Vec<f64>,
    back: Vec<f64>,
    /// Three values from every rank (`from_every_rank`).
    three_counts: Counts,
    three: Vec<f64>,
    /// Owned grains per rank, and the layouts and buffers of `sync_per_grain` (by width, made
    /// again at each `assign`), kept so that a sync in a time step allocates nothing.
    owned_per_rank: Vec<usize>,
    per_grain_counts: Vec<(usize, Counts)>,
    local: Vec<f64>,
    all: Vec<f64>,
    cursor: Vec<usize>,
    /// The per-grain values a caller packs for `sync_per_grain` (by slot).
    pub values: Vec<f64>,
    /// One flag per slot that travels with the ghosts' state: asleep (1) or not (0), with
    /// quiescence. Its owner sets it for the grains it sends; the ghost exchange fills it in for
    /// the ghosts.
    pub flags: Vec<f64>,
}

/// Values per grain in a ghost exchange: position, velocity, angular velocity and its flag.
const GHOST_VALUES: usize = 10;

impl GrainSplit {
    /// An empty split for `grains` grains over `ranks`; `assign` fills it.
    pub fn new(ranks: Ranks, grains: usize) -> GrainSplit {
        GrainSplit {
            ranks,
            owner: vec![0; grains],
            owned: vec![false; grains],
            owned_slots: Vec::new(),
            evaluated: Vec::new(),
            send: Vec::new(),
            send_counts: Counts::default(),
            receive: Vec::new(),
            receive_counts: Counts::default(),
            build: u64::MAX,
            out: Vec::new(),
            back: Vec::new(),
            three_counts: Counts::new(vec![3; ranks.size]),
            three: vec![0.0; 3 * ranks.size],
            owned_per_rank: vec![0; ranks.size],
            per_grain_counts: Vec::new(),
            local: Vec::new(),
            all: Vec::new(),
            cursor: vec![0; ranks.size],
            values: Vec::new(),
            flags: vec![0.0; grains],
        }
    }

    /// Three numbers from every rank, rank after rank (the contact statistics of each step).
    pub fn from_every_rank(&mut self, mine: [f64; 3]) -> &[f64] {
        self.ranks.all_gather(&mine, &mut self.three, &self.three_counts);
        &self.three
    }

    /// Owners from the positions (slabs of equal length along the periodic x axis), then each
    /// rank's ghosts from the lists. Every rank computes the same split from the same state.
    pub fn assign(&mut self, positions: &[DVec3], lx: f64, lists: &NeighbourLists) {
        let (me, size) = (self.ranks.rank as u32, self.ranks.size);
        for (owner, p) in self.owner.iter_mut().zip(positions) {
            *owner = ((p.x / lx * size as f64) as usize).min(size - 1) as u32;
        }
        for (owned, &o) in self.owned.iter_mut().zip(&self.owner) {
            *owned = o == me;
        }
        self.owned_slots.clear();
        self.owned_slots.extend((0..positions.len() as u32).filter(|&i| self.owned[i as usize]));
        self.owned_per_rank.fill(0);
        for &o in &self.owner {
            self.owned_per_rank[o as usize] += 1;
        }
        self.per_grain_counts.clear();
        // (rank, slot) for every grain a rank ghosts: a partner of one of its grains that another
        // rank owns.
        let mut ghosts: Vec<(u32, u32)> = Vec::new();
        let rows = &lists.grains;
        for i in 0..positions.len() {
            for &j in &rows.index[rows.range(i)] {
                let (oi, oj) = (self.owner[i], self.owner[j as usize]);
                if oi != oj {
                    ghosts.push((oi, j));
                    ghosts.push((oj, i as u32));
                }
            }
        }
        ghosts.sort_unstable();
        ghosts.dedup();
        let mine: Vec<u32> = ghosts.iter().filter(|g| g.0 == me).map(|g| g.1).collect();
        self.evaluated.clear();
        self.evaluated.extend(self.owned_slots.iter().chain(&mine));
        self.evaluated.sort_unstable();
        // What each rank sends: its owned slots in the other's ghosts, by receiving rank.
        self.send.clear();
        let mut send_counts = vec![0; size];
        for &(r, slot) in &ghosts {
            if self.owner[slot as usize] == me {
                self.send.push(slot);
                send_counts[r as usize] += GHOST_VALUES;
            }
        }
        let mut receive: Vec<(u32, u32)> = mine.iter().map(|&s| (self.owner[s as usize], s)).collect();
        receive.sort_unstable();
        let mut receive_counts = vec![0; size];
        for &(r, _) in &receive {
            receive_counts[r as usize] += GHOST_VALUES;
        }
        self.receive = receive.into_iter().map(|(_, s)| s).collect();
        self.send_counts = Counts::new(send_counts);
        self.receive_counts = Counts::new(receive_counts);
        self.out.resize(self.send.len() * GHOST_VALUES, 0.0);
        self.back.resize(self.receive.len() * GHOST_VALUES, 0.0);
        self.build = lists.builds;
    }

    /// The ghosts here, by owning rank.
    pub fn ghosts(&self) -> &[u32] {
        &self.receive
    }

    /// The ghosts' positions, velocities, angular velocities and flags from their owners into
    /// the kernels' arrays (by slot).
    pub fn ghost_exchange(&mut self, positions: &mut [DVec3], velocities: &mut [DVec3], angular_velocities: &mut [DVec3]) {
        for (k, &s) in self.send.iter().enumerate() {
            let s = s as usize;
            let out = &mut self.out[k * GHOST_VALUES..(k + 1) * GHOST_VALUES];
            for (c, v) in [positions[s], velocities[s], angular_velocities[s]].iter().enumerate() {
                out[3 * c..3 * c + 3].copy_from_slice(&v.to_array());
            }
            out[9] = self.flags[s];
        }
        self.ranks.all_to_all(&self.out, &self.send_counts, &mut self.back, &self.receive_counts);
        for (k, &s) in self.receive.iter().enumerate() {
            let s = s as usize;
            let back = &self.back[k * GHOST_VALUES..(k + 1) * GHOST_VALUES];
            positions[s] = DVec3::from_slice(&back[0..3]);
            velocities[s] = DVec3::from_slice(&back[3..6]);
            angular_velocities[s] = DVec3::from_slice(&back[6..9]);
            self.flags[s] = back[9];
        }
    }

    /// Every grain's `values` (per slot, `width` each) from its owner to every rank.
    pub fn sync_per_grain(&mut self, values: &mut [f64], width: usize) {
        let k = match self.per_grain_counts.iter().position(|(w, _)| *w == width) {
            Some(k) => k,
            None => {
                self.per_grain_counts.push((width, Counts::new(self.owned_per_rank.iter().map(|&n| n * width))));
                self.per_grain_counts.len() - 1
            }
        };
        let counts = &self.per_grain_counts[k].1;
        self.local.clear();
        for &s in &self.owned_slots {
            self.local.extend_from_slice(&values[s as usize * width..(s as usize + 1) * width]);
        }
        self.all.resize(counts.total, 0.0);
        self.ranks.all_gather(&self.local, &mut self.all, counts);
        // Rank r's values are its owned slots in ascending order.
        for (r, at) in self.cursor.iter_mut().enumerate() {
            *at = counts.of(r).start;
        }
        for (s, &o) in self.owner.iter().enumerate() {
            let at = &mut self.cursor[o as usize];
            values[s * width..(s + 1) * width].copy_from_slice(&self.all[*at..*at + width]);
            *at += width;
        }
    }

    /// The tangential histories of every row from the rank that owns the row's grain (which
    /// evaluated every pair of the row), so that every rank holds every current history.
    pub fn sync_histories(&mut self, lists: &mut NeighbourLists) {
        for rows in [&mut lists.grains, &mut lists.bed] {
            sync_rows(self, rows);
        }
        let n = self.owner.len();
        let mut fixed = vec![0.0; 6 * n];
        for s in 0..n {
            fixed[6 * s..6 * s + 3].copy_from_slice(&lists.wall_history[s].to_array());
            fixed[6 * s + 3..6 * s + 6].copy_from_slice(&lists.lid_history[s].to_array());
        }
        self.sync_per_grain(&mut fixed, 6);
        for s in 0..n {
            lists.wall_history[s] = DVec3::from_slice(&fixed[6 * s..6 * s + 3]);
            lists.lid_history[s] = DVec3::from_slice(&fixed[6 * s + 3..6 * s + 6]);
        }
    }
}

/// `sync_histories` of one set of rows: each rank's owned rows, rank by rank.
fn sync_rows(split: &GrainSplit, rows: &mut Rows) {
    sync_slots(
        split,
        &rows.start,
        &mut rows.history,
        3,
        |h, out| out.copy_from_slice(&h.to_array()),
        |h, from| *h = DVec3::from_slice(from),
    );
}

/// Per-slot values of the rows whose slots start at `start` (one row per grain), from the
/// rank that owns each row's grain, `width` values a slot.
pub fn sync_slots<T>(
    split: &GrainSplit,
    start: &[u32],
    slots: &mut [T],
    width: usize,
    write: impl Fn(&T, &mut [f64]),
    read: impl Fn(&mut T, &[f64]),
) {
    let size = split.ranks.size;
    let range = |i: usize| start[i] as usize..start[i + 1] as usize;
    let mut counts = vec![0usize; size];
    for (i, &o) in split.owner.iter().enumerate() {
        counts[o as usize] += width * range(i).len();
    }
    let counts = Counts::new(counts);
    let mut local = vec![0.0; counts.of(split.ranks.rank).len()];
    let mut at = 0;
    for &i in &split.owned_slots {
        for slot in &slots[range(i as usize)] {
            write(slot, &mut local[at..at + width]);
            at += width;
        }
    }
    let mut all = vec![0.0; counts.total];
    split.ranks.all_gather(&local, &mut all, &counts);
    let mut at: Vec<usize> = (0..size).map(|r| counts.of(r).start).collect();
    for (i, &o) in split.owner.iter().enumerate() {
        let o = o as usize;
        for slot in &mut slots[range(i)] {
            read(slot, &all[at[o]..at[o] + width]);
            at[o] += width;
        }
    }
}
