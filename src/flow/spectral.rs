//! Horizontal transforms of the pseudospectral solver: per z-plane, a real FFT along x and a
//! complex FFT along y (rustfft/realfft), planes in parallel. The solver's transforms work on
//! the modes kept by the 2/3 rule (`ModeSet`); `forward` and `inverse` are the plain full
//! transforms that the tests compare them with. Physical fields are [z][y][x] (x fastest); spectral ones
//! [z][k_y][k_x] with k_x = 0 … n_x/2. The forward transform is unnormalised, the inverse
//! divides by n_x n_y, so inverse(forward(f)) = f.

use rayon::prelude::*;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::ops::Range;
use std::sync::{Arc, Mutex};

/// Work arrays for one plane (allocated once, one per plane, so that transforms allocate nothing).
struct PlaneScratch {
    row: Vec<f64>,
    column: Vec<Complex64>,
    real_scratch: Vec<Complex64>,
    fft_scratch: Vec<Complex64>,
    /// One complex plane for the inverse transform.
    plane: Vec<Complex64>,
}

/// The horizontal transforms between physical planes and kept modes.
pub struct HorizontalTransform {
    /// Points in x.
    pub nx: usize,
    /// Points in y.
    pub ny: usize,
    /// Planes.
    pub nz: usize,
    /// Box length (m).
    pub lx: f64,
    /// Box width (m).
    pub ly: f64,
    forward_x: Arc<dyn RealToComplex<f64>>,
    inverse_x: Arc<dyn ComplexToReal<f64>>,
    forward_y: Arc<dyn Fft<f64>>,
    inverse_y: Arc<dyn Fft<f64>>,
    scratch: Vec<Mutex<PlaneScratch>>,
}

impl HorizontalTransform {
    /// Plans for nx × ny planes, nz of them.
    pub fn new(nx: usize, ny: usize, nz: usize, lx: f64, ly: f64) -> Self {
        let mut real = RealFftPlanner::<f64>::new();
        let mut complex = FftPlanner::<f64>::new();
        let (forward_x, inverse_x) = (real.plan_fft_forward(nx), real.plan_fft_inverse(nx));
        let (forward_y, inverse_y) = (complex.plan_fft_forward(ny), complex.plan_fft_inverse(ny));
        let scratch_len = forward_x.get_scratch_len().max(inverse_x.get_scratch_len());
        let fft_len = forward_y.get_inplace_scratch_len().max(inverse_y.get_inplace_scratch_len());
        let scratch = (0..nz)
            .map(|_| {
                Mutex::new(PlaneScratch {
                    row: vec![0.0; nx],
                    column: vec![Complex64::new(0.0, 0.0); ny],
                    real_scratch: vec![Complex64::new(0.0, 0.0); scratch_len],
                    fft_scratch: vec![Complex64::new(0.0, 0.0); fft_len],
                    plane: vec![Complex64::new(0.0, 0.0); ny * (nx / 2 + 1)],
                })
            })
            .collect();
        HorizontalTransform { nx, ny, nz, lx, ly, forward_x, inverse_x, forward_y, inverse_y, scratch }
    }

    /// Complex values per plane: n_y (n_x/2 + 1).
    pub fn plane_len(&self) -> usize {
        self.ny * (self.nx / 2 + 1)
    }

    /// k_x of column m (rad/m).
    pub fn kx(&self, m: usize) -> f64 {
        std::f64::consts::TAU * m as f64 / self.lx
    }

    /// k_y of row n (rad/m), negative above n_y/2.
    pub fn ky(&self, n: usize) -> f64 {
        let signed = if n <= self.ny / 2 { n as f64 } else { n as f64 - self.ny as f64 };
        std::f64::consts::TAU * signed / self.ly
    }

    /// Physical planes to kept modes, by group.
    pub fn forward(&self, physical: &[f64], spectral: &mut [Complex64]) {
        let (nx, ny, mx) = (self.nx, self.ny, self.nx / 2 + 1);
        spectral.par_chunks_mut(self.plane_len()).zip(physical.par_chunks(nx * ny)).zip(self.scratch.par_iter()).for_each(
            |((plane, field), scratch)| {
                let s = &mut *scratch.lock().expect("one plane per thread");
                for y in 0..ny {
                    s.row.copy_from_slice(&field[y * nx..(y + 1) * nx]);
                    self.forward_x
                        .process_with_scratch(&mut s.row, &mut plane[y * mx..(y + 1) * mx], &mut s.real_scratch)
                        .expect("lengths fixed at planning");
                }
                transform_columns(plane, mx, &*self.forward_y, s);
            },
        );
    }

    /// The inverse transform; `spectral` is used as work space and left undefined.
    pub fn inverse(&self, spectral: &mut [Complex64], physical: &mut [f64]) {
        let (nx, ny, mx) = (self.nx, self.ny, self.nx / 2 + 1);
        let norm = 1.0 / (nx * ny) as f64;
        spectral.par_chunks_mut(self.plane_len()).zip(physical.par_chunks_mut(nx * ny)).zip(self.scratch.par_iter()).for_each(
            |((plane, field), scratch)| {
                let s = &mut *scratch.lock().expect("one plane per thread");
                transform_columns(plane, mx, &*self.inverse_y, s);
                for y in 0..ny {
                    let row = &mut plane[y * mx..(y + 1) * mx];
                    // A real signal's k_x = 0 and Nyquist coefficients are real; drop the round-off.
                    row[0].im = 0.0;
                    if nx % 2 == 0 {
                        row[mx - 1].im = 0.0;
                    }
                    self.inverse_x
                        .process_with_scratch(row, &mut field[y * nx..(y + 1) * nx], &mut s.real_scratch)
                        .expect("lengths fixed at planning");
                    field[y * nx..(y + 1) * nx].iter_mut().for_each(|v| *v *= norm);
                }
            },
        );
    }
}

/// The Fourier modes the solver keeps: k_x columns m ≤ n_x/3 and k_y rows |n| ≤ n_y/3, Nyquist
/// left out (the 2/3 rule).
///
/// Solver fields are stored by groups of `GROUP` consecutive kept columns: group g is one
/// contiguous chunk, and inside it a field holds [plane][row j][column c in the group]. A
/// plane of a group is then one contiguous block, so the transforms copy whole cache lines
/// and the z solves run over contiguous rows of modes. The last group is padded with
/// columns that stay zero.
#[derive(Clone, Debug)]
pub struct ModeSet {
    /// Kept k_x indices.
    pub columns: Vec<usize>,
    /// Kept k_y indices.
    pub rows: Vec<usize>,
}

/// Kept k_x columns per group.
pub const GROUP: usize = 4;

impl ModeSet {
    /// The modes kept by the 2/3 rule on an nx × ny grid.
    pub fn new(nx: usize, ny: usize) -> Self {
        let columns = (0..=nx / 3).filter(|&m| 2 * m != nx || nx == 0).collect();
        let rows = (0..ny).filter(|&n| n.min(ny - n) <= ny / 3 && 2 * n != ny).collect();
        ModeSet { columns, rows }
    }

    /// Kept modes (padding excluded).
    pub fn len(&self) -> usize {
        self.columns.len() * self.rows.len()
    }

    /// No mode kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Groups of `GROUP` columns.
    pub fn groups(&self) -> usize {
        self.columns.len().div_ceil(GROUP)
    }

    /// Values of one plane of one group: rows × GROUP.
    pub fn plane_block(&self) -> usize {
        self.rows.len() * GROUP
    }

    /// The kept column of slot c of group g, if not padding.
    pub fn column(&self, g: usize, c: usize) -> Option<usize> {
        self.columns.get(g * GROUP + c).copied()
    }
}

/// Where a field lives in grouped storage: each group is a chunk of `chunk` values and the
/// field's planes start at `offset` inside it.
#[derive(Clone, Copy, Debug)]
pub struct FieldSlot {
    /// Values per group.
    pub chunk: usize,
    /// Where the field starts in a group.
    pub offset: usize,
}

impl HorizontalTransform {
    /// The modes kept after dealiasing.
    pub fn modes(&self) -> ModeSet {
        ModeSet::new(self.nx, self.ny)
    }

    /// Inverse transform of planes `planes` of a grouped field (plane z of group g is the
    /// block at `g * chunk + offset + z * plane_block`). `physical` holds `planes.len()` planes.
    /// Modes outside the set are zero.
    pub fn to_physical(&self, modes: &ModeSet, data: &[Complex64], slot: FieldSlot, planes: Range<usize>, physical: &mut [f64]) {
        let (nx, ny, mx) = (self.nx, self.ny, self.nx / 2 + 1);
        let norm = 1.0 / (nx * ny) as f64;
        let block = modes.plane_block();
        let first_dropped = modes.columns.last().map_or(0, |m| m + 1);
        physical.par_chunks_mut(nx * ny).zip(planes.into_par_iter()).for_each(|(field, z)| {
            let s = &mut *self.scratch[z].lock().expect("one plane per task");
            for (k, &m) in modes.columns.iter().enumerate() {
                let (g, c) = (k / GROUP, k % GROUP);
                let values = &data[g * slot.chunk + slot.offset + z * block..][..block];
                s.column.fill(Complex64::new(0.0, 0.0));
                for (j, &n) in modes.rows.iter().enumerate() {
                    s.column[n] = values[j * GROUP + c];
                }
                self.inverse_y.process_with_scratch(&mut s.column, &mut s.fft_scratch);
                for (y, value) in s.column.iter().enumerate() {
                    s.plane[y * mx + m] = *value;
                }
            }
            for y in 0..ny {
                let row = &mut s.plane[y * mx..(y + 1) * mx];
                row[first_dropped..].fill(Complex64::new(0.0, 0.0));
                row[0].im = 0.0;
                self.inverse_x
                    .process_with_scratch(row, &mut field[y * nx..(y + 1) * nx], &mut s.real_scratch)
                    .expect("lengths fixed at planning");
                field[y * nx..(y + 1) * nx].iter_mut().for_each(|v| *v *= norm);
            }
        });
    }

    /// Forward transform of `physical` (`planes.len()` planes) into planes `planes` of a
    /// grouped field; modes outside the set are dropped, padding columns set to zero.
    /// `staging` holds `planes.len()` complex planes between the transforms (per plane) and
    /// the copy into the groups (per group).
    pub fn to_spectral(
        &self,
        modes: &ModeSet,
        physical: &[f64],
        planes: Range<usize>,
        data: &mut [Complex64],
        slot: FieldSlot,
        staging: &mut [Complex64],
    ) {
        let (nx, ny) = (self.nx, self.ny);
        let fill = |k: usize, y: usize, row: &mut [f64]| row.copy_from_slice(&physical[(k * ny + y) * nx..][..nx]);
        self.to_spectral_with(modes, planes, fill, data, slot, staging);
    }

    /// `to_spectral` of a field made row by row: `fill(k, y, row)` writes row y of the k-th
    /// plane of `planes`. The nonlinear products are formed this way, just before their
    /// transform, instead of being stored as fields.
    pub fn to_spectral_with(
        &self,
        modes: &ModeSet,
        planes: Range<usize>,
        fill: impl Fn(usize, usize, &mut [f64]) + Sync,
        data: &mut [Complex64],
        slot: FieldSlot,
        staging: &mut [Complex64],
    ) {
        let (ny, mx, pl) = (self.ny, self.nx / 2 + 1, self.plane_len());
        let staging = &mut staging[..planes.len() * pl];
        staging.par_chunks_mut(pl).zip(planes.clone().into_par_iter()).enumerate().for_each(|(k, (plane, z))| {
            let s = &mut *self.scratch[z].lock().expect("one plane per task");
            for y in 0..ny {
                fill(k, y, &mut s.row);
                self.forward_x
                    .process_with_scratch(&mut s.row, &mut plane[y * mx..(y + 1) * mx], &mut s.real_scratch)
                    .expect("lengths fixed at planning");
            }
            for &m in &modes.columns {
                for (y, c) in s.column.iter_mut().enumerate() {
                    *c = plane[y * mx + m];
                }
                self.forward_y.process_with_scratch(&mut s.column, &mut s.fft_scratch);
                for &n in &modes.rows {
                    plane[n * mx + m] = s.column[n];
                }
            }
        });
        let staging = &*staging;
        let block = modes.plane_block();
        data.par_chunks_mut(slot.chunk).enumerate().for_each(|(g, chunk)| {
            let columns: [Option<usize>; GROUP] = std::array::from_fn(|c| modes.column(g, c));
            for (k, z) in planes.clone().enumerate() {
                let plane = &staging[k * pl..(k + 1) * pl];
                let out = &mut chunk[slot.offset + z * block..][..block];
                for (j, &n) in modes.rows.iter().enumerate() {
                    for (c, column) in columns.iter().enumerate() {
                        out[j * GROUP + c] = column.map_or(Complex64::new(0.0, 0.0), |m| plane[n * mx + m]);
                    }
                }
            }
        });
    }
}

/// Apply `fft` along y to every k_x column of a plane (gathered, transformed, scattered back).
fn transform_columns(plane: &mut [Complex64], mx: usize, fft: &dyn Fft<f64>, s: &mut PlaneScratch) {
    for m in 0..mx {
        for (y, c) in s.column.iter_mut().enumerate() {
            *c = plane[y * mx + m];
        }
        fft.process_with_scratch(&mut s.column, &mut s.fft_scratch);
        for (y, c) in s.column.iter().enumerate() {
            plane[y * mx + m] = *c;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn field(t: &HorizontalTransform, f: impl Fn(f64, f64, usize) -> f64) -> Vec<f64> {
        let mut v = Vec::with_capacity(t.nx * t.ny * t.nz);
        for z in 0..t.nz {
            for y in 0..t.ny {
                for x in 0..t.nx {
                    v.push(f(x as f64 * t.lx / t.nx as f64, y as f64 * t.ly / t.ny as f64, z));
                }
            }
        }
        v
    }

    /// Round trip, and a spectral derivative that is exact for a resolved trigonometric field.
    #[test]
    fn round_trip_and_exact_derivatives() {
        let t = HorizontalTransform::new(32, 24, 3, 0.12, 0.06);
        let f = |x: f64, y: f64, z: usize| 0.5 + (TAU * 3.0 * x / 0.12).cos() * (TAU * 2.0 * y / 0.06).sin() * (1.0 + z as f64);
        let u = field(&t, f);
        let mut spectral = vec![Complex64::new(0.0, 0.0); t.plane_len() * t.nz];
        t.forward(&u, &mut spectral);
        let mut back = vec![0.0; u.len()];
        let mut copy = spectral.clone();
        t.inverse(&mut copy, &mut back);
        assert!(u.iter().zip(&back).all(|(a, b)| (a - b).abs() < 1e-14));
        // ∂/∂x ↔ i k_x.
        let mx = t.nx / 2 + 1;
        for (k, c) in spectral.iter_mut().enumerate() {
            *c *= Complex64::new(0.0, t.kx(k % mx));
        }
        t.inverse(&mut spectral, &mut back);
        let exact =
            field(&t, |x, y, z| -(TAU * 3.0 / 0.12) * (TAU * 3.0 * x / 0.12).sin() * (TAU * 2.0 * y / 0.06).sin() * (1.0 + z as f64));
        let scale = TAU * 3.0 / 0.12 * 3.0;
        assert!(exact.iter().zip(&back).all(|(a, b)| (a - b).abs() < 1e-12 * scale));
    }

    /// The grouped transforms agree with the plain ones on the kept modes, zero the others,
    /// and invert each other on a dealiased field.
    #[test]
    fn grouped_transforms_match_and_invert() {
        let (nx, ny, nz) = (12, 10, 3);
        let t = HorizontalTransform::new(nx, ny, nz, 1.0, 0.7);
        let modes = t.modes();
        let u = field(&t, |x, y, z| {
            (TAU * x).sin() * (TAU * 3.0 * y / 0.7).cos() + 0.3 * (TAU * 6.0 * x).cos() + z as f64 * (TAU * 2.0 * y / 0.7).sin()
        });
        let chunk = nz * modes.plane_block();
        let slot = FieldSlot { chunk, offset: 0 };
        let mut grouped = vec![Complex64::new(0.0, 0.0); modes.groups() * chunk];
        let mut staging = vec![Complex64::new(0.0, 0.0); nz * t.plane_len()];
        t.to_spectral(&modes, &u, 0..nz, &mut grouped, slot, &mut staging);
        let mut plain = vec![Complex64::new(0.0, 0.0); nz * t.plane_len()];
        t.forward(&u, &mut plain);
        let mx = nx / 2 + 1;
        for z in 0..nz {
            for (k, &m) in modes.columns.iter().enumerate() {
                for (j, &n) in modes.rows.iter().enumerate() {
                    let g = grouped[(k / GROUP) * chunk + z * modes.plane_block() + j * GROUP + k % GROUP];
                    assert!((g - plain[z * t.plane_len() + n * mx + m]).norm() < 1e-12);
                }
            }
        }
        // Back: the field without its m = 6 (beyond n_x/3 = 4) part.
        let mut back = vec![0.0; u.len()];
        t.to_physical(&modes, &grouped, slot, 0..nz, &mut back);
        let kept = field(&t, |x, y, z| (TAU * x).sin() * (TAU * 3.0 * y / 0.7).cos() + z as f64 * (TAU * 2.0 * y / 0.7).sin());
        assert!(kept.iter().zip(&back).all(|(a, b)| (a - b).abs() < 1e-13));
    }
}
