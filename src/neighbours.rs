//! Verlet neighbour lists built from cell lists, for grain–grain and grain–bed contacts.
//!
//! The grain list is a *half* list: pair (i, j) with i < j is listed once, in row i, so its
//! contact is evaluated once. Rows are compact (CSR) and filled in parallel;
//! each is sorted by neighbour index, and the tangential history of a pair is carried from
//! the old row to the new one by merging. A reverse index (for each grain j, the slots of
//! the pairs (i, j) with i < j, in slot order) lets each grain gather the reactions of its
//! pairs in a fixed order, so that forces have the same bits for any number of threads.

use crate::checkpoint::{Checkpoint, CheckpointError, Checkpointed};
use glam::DVec3;
use rayon::prelude::*;

/// Periodic in x and y, bounded in z by the wall (z = 0) and the lid (z = lz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox {
    /// Box length (m).
    pub lx: f64,
    /// Box width (m).
    pub ly: f64,
    /// Height of the lid (m).
    pub lz: f64,
}

impl PeriodicBox {
    /// Minimum-image separation in x and y. Written with comparisons so that d and −d map to
    /// exact negations of each other, which keeps pair forces antisymmetric to the last bit.
    #[inline(always)]
    pub fn minimum_image(&self, mut d: DVec3) -> DVec3 {
        let (hx, hy) = (0.5 * self.lx, 0.5 * self.ly);
        if d.x > hx {
            d.x -= self.lx;
        } else if d.x < -hx {
            d.x += self.lx;
        }
        if d.y > hy {
            d.y -= self.ly;
        } else if d.y < -hy {
            d.y += self.ly;
        }
        d
    }

    /// Wrap a position into [0, lx) × [0, ly).
    #[inline(always)]
    pub fn wrap(&self, mut p: DVec3) -> DVec3 {
        if p.x >= self.lx {
            p.x -= self.lx;
        } else if p.x < 0.0 {
            p.x += self.lx;
        }
        if p.y >= self.ly {
            p.y -= self.ly;
        } else if p.y < 0.0 {
            p.y += self.ly;
        }
        // A grain that moves more than half a box in one step stops the run before this
        // matters (integrate_first_half), so one shift always suffices.
        p
    }
}

/// Most neighbour centres within `cutoff` of a grain, for spheres of radius `min_radius`
/// that overlap little: the volume of the sphere of radius cutoff + r at the densest
/// packing (0.7405), plus a margin for overlapping grains.
pub fn neighbour_capacity(min_radius: f64, cutoff: f64) -> usize {
    let ratio = (cutoff + min_radius) / min_radius;
    (0.7405 * ratio.powi(3)).ceil() as usize + 8
}

/// Grain rows of the fixed bed: centres of hemispheres within `cutoff` in a plane.
pub fn bed_capacity(min_radius: f64, bed_radius: f64, cutoff: f64) -> usize {
    // Disc packing of bed spheres (radius ≥ bed_radius) in a circle of radius cutoff + r_b.
    let ratio = (cutoff + bed_radius) / bed_radius.max(min_radius * 0.25);
    (0.9069 * ratio * ratio).ceil() as usize + 4
}

/// The row that a grain's neighbours are written to could not hold them all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeighbourOverflow {
    /// The grain (slot).
    pub grain: usize,
    /// Candidates found.
    pub count: usize,
    /// Room in its row.
    pub capacity: usize,
    /// In the bed list (else the grain list).
    pub bed: bool,
}

/// Compact rows (CSR): row i holds slots `start[i]..start[i + 1]`, each with its neighbour,
/// its row and the tangential history of its pair. Slots follow the rows, which follow the
/// grains' places in space, so a pass over slots walks memory in order.
#[derive(Clone, Debug, Default)]
pub struct Rows {
    /// Row starts, rows + 1 of them.
    pub start: Vec<u32>,
    /// Neighbour of each slot.
    pub index: Vec<u32>,
    /// Row of each slot.
    pub row_of: Vec<u32>,
    /// Tangential history of each slot's pair (m).
    pub history: Vec<DVec3>,
    /// Only for the half grain list (empty for the bed): see `build_reverse`.
    pub reverse_start: Vec<u32>,
    /// The slots of each grain as the partner, by `reverse_start`.
    pub reverse_slots: Vec<u32>,
    reverse_fill: Vec<u32>,
    counts: Vec<u32>,
}

impl Rows {
    fn empty(rows: usize) -> Self {
        Rows { start: vec![0; rows + 1], ..Default::default() }
    }

    /// The slots of row i.
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i] as usize..self.start[i + 1] as usize
    }

    /// Row i's neighbours and histories.
    pub fn row(&self, i: usize) -> (&[u32], &[DVec3]) {
        let r = self.range(i);
        (&self.index[r.clone()], &self.history[r])
    }

    /// The tangential history ξ of the pair (i, j) as seen from i, if listed. In a half
    /// list the pair lives in row min(i, j), and ξ_ji = −ξ_ij.
    pub fn history_of(&self, i: usize, j: usize) -> Option<DVec3> {
        let (row, other, sign) = if i < j || self.reverse_start.is_empty() { (i, j, 1.0) } else { (j, i, -1.0) };
        let (idx, hist) = self.row(row);
        idx.iter().position(|&k| k as usize == other).map(|k| sign * hist[k])
    }

    /// Index the slots by their second grain: `reverse(j)` lists the slots whose neighbour
    /// is j, in increasing slot order.
    fn build_reverse(&mut self, grains: usize) {
        self.reverse_start.clear();
        self.reverse_start.resize(grains + 1, 0);
        for &j in &self.index {
            self.reverse_start[j as usize + 1] += 1;
        }
        for j in 0..grains {
            self.reverse_start[j + 1] += self.reverse_start[j];
        }
        self.reverse_slots.resize(self.index.len(), 0);
        self.reverse_fill.clear();
        self.reverse_fill.extend_from_slice(&self.reverse_start[..grains]);
        for (slot, &j) in self.index.iter().enumerate() {
            self.reverse_slots[self.reverse_fill[j as usize] as usize] = slot as u32;
            self.reverse_fill[j as usize] += 1;
        }
    }

    /// The slots of the pairs (i, j), i < j, that grain j takes part in as the second grain.
    pub fn reverse(&self, j: usize) -> &[u32] {
        &self.reverse_slots[self.reverse_start[j] as usize..self.reverse_start[j + 1] as usize]
    }
}

/// Uniform cells over the grains' bounding box (z) and the periodic box (x, y).
#[derive(Clone, Debug, Default)]
struct Cells {
    size_x: f64,
    size_y: f64,
    size_z: f64,
    nx: usize,
    ny: usize,
    nz: usize,
    z_origin: f64,
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
    /// The next free place in each cell while binning (kept to avoid an allocation per build).
    fill: Vec<u32>,
}

impl Cells {
    fn coordinate(&self, p: DVec3) -> (usize, usize, usize) {
        let cx = ((p.x / self.size_x) as usize).min(self.nx - 1);
        let cy = ((p.y / self.size_y) as usize).min(self.ny - 1);
        let cz = (((p.z - self.z_origin) / self.size_z).max(0.0) as usize).min(self.nz - 1);
        (cx, cy, cz)
    }

    fn flat(&self, cx: usize, cy: usize, cz: usize) -> usize {
        (cz * self.ny + cy) * self.nx + cx
    }

    /// Counting sort of the points into cells; items keep increasing index within a cell.
    fn bin(&mut self, positions: &[DVec3]) {
        let ncells = self.nx * self.ny * self.nz;
        self.start.clear();
        self.start.resize(ncells + 1, 0);
        self.cell_of.resize(positions.len(), 0);
        for (i, &p) in positions.iter().enumerate() {
            let (cx, cy, cz) = self.coordinate(p);
            let c = self.flat(cx, cy, cz);
            self.cell_of[i] = c as u32;
            self.start[c + 1] += 1;
        }
        for c in 0..ncells {
            self.start[c + 1] += self.start[c];
        }
        self.items.resize(positions.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..ncells]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.items[self.fill[c as usize] as usize] = i as u32;
            self.fill[c as usize] += 1;
        }
    }

    /// Visit the (up to 27, periodic in x, y) cells around a cell.
    #[inline]
    fn for_each_neighbour_cell(&self, (cx, cy, cz): (usize, usize, usize), mut visit: impl FnMut(&[u32])) {
        let (xs, nxs) = wrapped_range(cx, self.nx);
        let (ys, nys) = wrapped_range(cy, self.ny);
        let z_lo = cz.saturating_sub(1);
        let z_hi = (cz + 1).min(self.nz - 1);
        for z in z_lo..=z_hi {
            for &y in &ys[..nys] {
                for &x in &xs[..nxs] {
                    let c = self.flat(x, y, z);
                    visit(&self.items[self.start[c] as usize..self.start[c + 1] as usize]);
                }
            }
        }
    }
}

/// Neighbouring cell indices along one periodic axis, without duplicates when n < 3, in
/// increasing order; the second value is how many there are.
fn wrapped_range(c: usize, n: usize) -> ([usize; 3], usize) {
    match n {
        1 => ([0, 0, 0], 1),
        2 => ([0, 1, 0], 2),
        _ => {
            let mut v = [(c + n - 1) % n, c, (c + 1) % n];
            v.sort_unstable();
            (v, 3)
        }
    }
}

/// The fixed bed: sphere centres (on or near the wall) and radii.
#[derive(Clone, Debug, Default)]
pub struct BedGeometry {
    /// Centres (m).
    pub centres: Vec<DVec3>,
    /// Radii (m).
    pub radii: Vec<f64>,
    /// The largest radius (m).
    pub max_radius: f64,
}

/// All contact candidates and their histories, with what is needed to rebuild them.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    /// Verlet skin (m).
    pub skin: f64,
    /// Most candidates a grain may have before the lists call it a runaway overlap.
    pub grain_capacity: usize,
    /// Most bed candidates a grain may have.
    pub bed_capacity: usize,
    /// Grain–grain candidates (half list).
    pub grains: Rows,
    /// Grain–bed candidates.
    pub bed: Rows,
    /// Tangential history against the wall (z = 0) and against the lid (z = lz), per grain.
    pub wall_history: Vec<DVec3>,
    /// Against the lid.
    pub lid_history: Vec<DVec3>,
    /// Σ over steps since the last build of the largest one-step displacement: a bound on
    /// how far any grain has moved since then (m).
    pub drift_bound: f64,
    built: bool,
    old: Rows,
    old_bed: Rows,
    cells: Cells,
    bed_cells: Cells,
    /// Builds so far.
    pub builds: u64,
    /// Changes of the rows so far in this process (builds and restores), for what is derived
    /// from them once per change (`contact_forces`); not checkpointed.
    generation: u64,
}

impl NeighbourLists {
    /// Empty lists for `grains` grains of radii in [min_radius, max_radius].
    pub fn new(grains: usize, min_radius: f64, max_radius: f64, skin: f64, bed: &BedGeometry) -> Self {
        let bed_min_radius = bed.radii.iter().cloned().fold(f64::INFINITY, f64::min);
        NeighbourLists {
            skin,
            grain_capacity: neighbour_capacity(min_radius, 2.0 * max_radius + skin),
            bed_capacity: if bed.centres.is_empty() {
                0
            } else {
                bed_capacity(min_radius, bed_min_radius, max_radius + bed.max_radius + skin)
            },
            grains: Rows::empty(grains),
            bed: Rows::empty(grains),
            wall_history: vec![DVec3::ZERO; grains],
            lid_history: vec![DVec3::ZERO; grains],
            drift_bound: 0.0,
            built: false,
            old: Rows::empty(grains),
            old_bed: Rows::empty(grains),
            cells: Cells::default(),
            bed_cells: Cells::default(),
            builds: 0,
            generation: 0,
        }
    }

    /// Add one step's largest grain displacement to the drift bound.
    pub fn note_step(&mut self, largest_displacement: f64) {
        self.drift_bound += largest_displacement;
    }

    /// Changes of the rows so far in this process: a value derived from the rows holds while
    /// this one does.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// True when some grain may have moved more than half the skin since the last build,
    /// so that a pair now in contact might be missing from the lists. The bound is
    /// conservative: it costs no pass over the grains, at the price of an occasional
    /// early rebuild.
    pub fn needs_rebuild(&self) -> bool {
        !self.built || self.drift_bound > 0.5 * self.skin
    }

    /// Whether `needs_rebuild` will hold once a step's largest displacement is noted.
    pub fn rebuilds_after(&self, largest_displacement: f64) -> bool {
        !self.built || self.drift_bound + largest_displacement > 0.5 * self.skin
    }

    /// Rebuild both lists, carrying the tangential history of pairs that stay listed.
    pub fn rebuild(
        &mut self,
        positions: &[DVec3],
        radii: &[f64],
        periodic: &PeriodicBox,
        bed: &BedGeometry,
    ) -> Result<(), NeighbourOverflow> {
        let max_radius = radii.iter().cloned().fold(0.0, f64::max);
        let cutoff = 2.0 * max_radius + self.skin;
        setup_cells(&mut self.cells, periodic, cutoff, positions.iter().map(|p| p.z));
        self.cells.bin(positions);
        std::mem::swap(&mut self.grains, &mut self.old);
        let skin = self.skin;
        let cells = &self.cells;
        fill_rows(&mut self.grains, &self.old, positions.len(), self.grain_capacity, |i, push| {
            let p = positions[i];
            cells.for_each_neighbour_cell(cells.coordinate(p), |items| {
                for &j in items {
                    let j = j as usize;
                    if j <= i {
                        continue;
                    }
                    let reach = radii[i] + radii[j] + skin;
                    if periodic.minimum_image(p - positions[j]).length_squared() < reach * reach {
                        push(j as u32);
                    }
                }
            });
        })
        .map_err(|(grain, count, capacity)| NeighbourOverflow { grain, count, capacity, bed: false })?;
        self.grains.build_reverse(positions.len());

        if !bed.centres.is_empty() {
            let bed_cutoff = max_radius + bed.max_radius + skin;
            if self.bed_cells.items.len() != bed.centres.len() {
                setup_cells(&mut self.bed_cells, periodic, bed_cutoff, bed.centres.iter().map(|p| p.z));
                self.bed_cells.bin(&bed.centres);
            }
            std::mem::swap(&mut self.bed, &mut self.old_bed);
            let bed_cells = &self.bed_cells;
            let bed_top = bed.centres.iter().map(|c| c.z).fold(f64::NEG_INFINITY, f64::max) + bed.max_radius;
            fill_rows(&mut self.bed, &self.old_bed, positions.len(), self.bed_capacity, |i, push| {
                let p = positions[i];
                if p.z - radii[i] - skin > bed_top {
                    return;
                }
                let probe = DVec3::new(p.x, p.y, p.z.min(bed_top));
                bed_cells.for_each_neighbour_cell(bed_cells.coordinate(probe), |items| {
                    for &k in items {
                        let k = k as usize;
                        let reach = radii[i] + bed.radii[k] + skin;
                        if periodic.minimum_image(p - bed.centres[k]).length_squared() < reach * reach {
                            push(k as u32);
                        }
                    }
                });
            })
            .map_err(|(grain, count, capacity)| NeighbourOverflow { grain, count, capacity, bed: true })?;
        }
        self.drift_bound = 0.0;
        self.built = true;
        self.builds += 1;
        self.generation += 1;
        Ok(())
    }
}

fn setup_cells(cells: &mut Cells, periodic: &PeriodicBox, cutoff: f64, z: impl Iterator<Item = f64>) {
    let (z_min, z_max) = z.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| (a.min(z), b.max(z)));
    let (z_min, z_max) = if z_min.is_finite() { (z_min, z_max) } else { (0.0, 0.0) };
    cells.nx = ((periodic.lx / cutoff) as usize).max(1);
    cells.ny = ((periodic.ly / cutoff) as usize).max(1);
    cells.size_x = periodic.lx / cells.nx as f64;
    cells.size_y = periodic.ly / cells.ny as f64;
    cells.size_z = cutoff;
    cells.z_origin = z_min;
    cells.nz = (((z_max - z_min) / cutoff) as usize + 1).max(1);
}

/// Fill every row with `candidates` (two parallel passes: count, then fill), sort each row,
/// and copy the histories of surviving pairs from `old`. Allocates only when the lists grow,
/// and a list of row blocks, at each rebuild (not at each step).
fn fill_rows(
    rows: &mut Rows,
    old: &Rows,
    grains: usize,
    capacity: usize,
    candidates: impl Fn(usize, &mut dyn FnMut(u32)) + Sync,
) -> Result<(), (usize, usize, usize)> {
    rows.counts.resize(grains, 0);
    rows.counts.par_iter_mut().enumerate().with_min_len(256).try_for_each(|(i, count)| {
        let mut n = 0usize;
        candidates(i, &mut |_| n += 1);
        *count = n as u32;
        if n > capacity {
            Err((i, n, capacity))
        } else {
            Ok(())
        }
    })?;
    rows.start.resize(grains + 1, 0);
    rows.start[0] = 0;
    for i in 0..grains {
        rows.start[i + 1] = rows.start[i] + rows.counts[i];
    }
    let total = rows.start[grains] as usize;
    rows.index.resize(total, 0);
    rows.row_of.resize(total, 0);
    rows.history.resize(total, DVec3::ZERO);

    // Blocks of rows own disjoint runs of slots, so they can be filled in parallel.
    const BLOCK: usize = 512;
    let mut blocks = Vec::with_capacity(grains / BLOCK + 1);
    let (mut index, mut row_of, mut history) = (&mut rows.index[..], &mut rows.row_of[..], &mut rows.history[..]);
    for first in (0..grains).step_by(BLOCK) {
        let last = (first + BLOCK).min(grains);
        let len = (rows.start[last] - rows.start[first]) as usize;
        let (i, rest_i) = index.split_at_mut(len);
        let (r, rest_r) = row_of.split_at_mut(len);
        let (h, rest_h) = history.split_at_mut(len);
        blocks.push((first, last, i, r, h));
        (index, row_of, history) = (rest_i, rest_r, rest_h);
    }
    let start = &rows.start;
    blocks.into_par_iter().for_each(|(first, last, index, row_of, history)| {
        let base = start[first] as usize;
        for i in first..last {
            let slots = start[i] as usize - base..start[i + 1] as usize - base;
            let row = &mut index[slots.clone()];
            let mut n = 0;
            candidates(i, &mut |j| {
                row[n] = j;
                n += 1;
            });
            row.sort_unstable();
            row_of[slots.clone()].fill(i as u32);
            // Merge with the old sorted row to carry the history of surviving pairs.
            let (old_index, old_history) = if i + 1 < old.start.len() { old.row(i) } else { (&[][..], &[][..]) };
            let mut k_old = 0;
            for (k, &j) in row.iter().enumerate() {
                while k_old < old_index.len() && old_index[k_old] < j {
                    k_old += 1;
                }
                history[slots.start + k] = if k_old < old_index.len() && old_index[k_old] == j { old_history[k_old] } else { DVec3::ZERO };
            }
        }
    });
    Ok(())
}

impl Rows {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        let int = |v: &[u32]| v.iter().map(|&i| i as u64).collect::<Vec<_>>();
        c.put_integers(&format!("{prefix}.start"), int(&self.start));
        c.put_integers(&format!("{prefix}.index"), int(&self.index));
        c.put_integers(&format!("{prefix}.row_of"), int(&self.row_of));
        c.put_integers(&format!("{prefix}.reverse_start"), int(&self.reverse_start));
        c.put_integers(&format!("{prefix}.reverse_slots"), int(&self.reverse_slots));
        c.put_vectors(&format!("{prefix}.history"), &self.history);
    }

    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.start = c.indices(&format!("{prefix}.start"))?;
        self.index = c.indices(&format!("{prefix}.index"))?;
        self.row_of = c.indices(&format!("{prefix}.row_of"))?;
        self.reverse_start = c.indices(&format!("{prefix}.reverse_start"))?;
        self.reverse_slots = c.indices(&format!("{prefix}.reverse_slots"))?;
        self.history = c.vectors(&format!("{prefix}.history"), Some(self.index.len()))?;
        // The lists index the grain and bed arrays unchecked in the contact pass: refuse any
        // that does not fit the scene rather than read out of bounds later.
        let rows = self.start.len().saturating_sub(1);
        let consistent = self.start.windows(2).all(|w| w[0] <= w[1])
            && self.start.last().is_some_and(|&e| e as usize == self.index.len())
            && self.row_of.len() == self.index.len()
            && self.row_of.iter().all(|&r| (r as usize) < rows.max(1));
        if !consistent {
            return Err(CheckpointError::Entry { name: prefix.into(), message: "inconsistent neighbour rows".into() });
        }
        Ok(())
    }
}

impl Checkpointed for NeighbourLists {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        self.grains.save(c, &format!("{prefix}.grains"));
        self.bed.save(c, &format!("{prefix}.bed"));
        c.put_vectors(&format!("{prefix}.wall_history"), &self.wall_history);
        c.put_vectors(&format!("{prefix}.lid_history"), &self.lid_history);
        c.put_floats(&format!("{prefix}.drift_bound"), [self.drift_bound]);
        c.put_integers(&format!("{prefix}.built_and_builds"), [self.built as u64, self.builds]);
    }

    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        let n = self.wall_history.len();
        self.grains.restore(c, &format!("{prefix}.grains"))?;
        self.bed.restore(c, &format!("{prefix}.bed"))?;
        for rows in [&self.grains, &self.bed] {
            if rows.start.len() != n + 1 {
                return Err(CheckpointError::Entry {
                    name: prefix.into(),
                    message: format!("lists of {} grains, the scene has {n}", rows.start.len() - 1),
                });
            }
        }
        if self.grains.index.iter().any(|&j| j as usize >= n) {
            return Err(CheckpointError::Entry { name: prefix.into(), message: "a neighbour beyond the scene's grains".into() });
        }
        c.vectors_into(&format!("{prefix}.wall_history"), &mut self.wall_history)?;
        c.vectors_into(&format!("{prefix}.lid_history"), &mut self.lid_history)?;
        self.drift_bound = c.float(&format!("{prefix}.drift_bound"))?;
        let b = c.integers(&format!("{prefix}.built_and_builds"))?;
        (self.built, self.builds) = (b.first() == Some(&1), b.get(1).copied().unwrap_or(0));
        self.generation += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn lists_match_brute_force_with_periodic_images() {
        let periodic = PeriodicBox { lx: 0.01, ly: 0.006, lz: 0.01 };
        let mut seed = 3;
        let positions: Vec<DVec3> =
            (0..400).map(|_| DVec3::new(lcg(&mut seed) * 0.01, lcg(&mut seed) * 0.006, lcg(&mut seed) * 0.004)).collect();
        let radii = vec![4e-4; positions.len()];
        let bed = BedGeometry::default();
        let mut lists = NeighbourLists::new(positions.len(), 4e-4, 4e-4, 1e-4, &bed);
        lists.rebuild(&positions, &radii, &periodic, &bed).unwrap();
        for i in 0..positions.len() {
            let mut expected: Vec<u32> = (0..positions.len())
                .filter(|&j| j > i && periodic.minimum_image(positions[i] - positions[j]).length() < 9e-4)
                .map(|j| j as u32)
                .collect();
            expected.sort();
            assert_eq!(lists.grains.row(i).0, &expected[..], "row {i}");
        }
        for j in 0..positions.len() {
            let mut expected: Vec<u32> = Vec::new();
            for i in 0..j {
                let start = lists.grains.range(i).start;
                if let Some(k) = lists.grains.row(i).0.iter().position(|&n| n as usize == j) {
                    expected.push((start + k) as u32);
                }
            }
            assert_eq!(lists.grains.reverse(j), &expected[..], "reverse {j}");
        }
    }

    #[test]
    fn history_survives_a_rebuild() {
        let periodic = PeriodicBox { lx: 0.01, ly: 0.01, lz: 0.01 };
        let positions = vec![DVec3::new(0.0001, 0.005, 0.001), DVec3::new(0.0098, 0.005, 0.001), DVec3::new(0.005, 0.005, 0.001)];
        let radii = vec![4e-4; 3];
        let bed = BedGeometry::default();
        let mut lists = NeighbourLists::new(3, 4e-4, 4e-4, 1e-4, &bed);
        lists.rebuild(&positions, &radii, &periodic, &bed).unwrap();
        assert_eq!(lists.grains.row(0).0, &[1]);
        let first = lists.grains.range(0).start;
        lists.grains.history[first] = DVec3::new(1.0, 2.0, 3.0);
        lists.rebuild(&positions, &radii, &periodic, &bed).unwrap();
        assert_eq!(lists.grains.history_of(0, 1), Some(DVec3::new(1.0, 2.0, 3.0)));
        assert_eq!(lists.builds, 2);
    }

    #[test]
    fn minimum_image_is_antisymmetric() {
        let b = PeriodicBox { lx: 0.12, ly: 0.06, lz: 0.04 };
        let d = DVec3::new(0.0700000001, -0.0300000001, 0.001);
        assert_eq!(b.minimum_image(d), -b.minimum_image(-d));
    }
}
