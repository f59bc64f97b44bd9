//! Horizontal transforms of the pseudospectral solver: per z-plane, a real FFT along x and a
//! complex FFT along y (rustfft/realfft), planes in parallel, with the 2/3-rule dealiasing
//! and Nyquist modes kept at zero. Physical fields are [z][y][x] (x fastest); spectral ones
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
}

pub struct HorizontalTransform {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    pub lx: f64,
    pub ly: f64,
    forward_x: Arc<dyn RealToComplex<f64>>,
    inverse_x: Arc<dyn ComplexToReal<f64>>,
    forward_y: Arc<dyn Fft<f64>>,
    inverse_y: Arc<dyn Fft<f64>>,
    scratch: Vec<Mutex<PlaneScratch>>,
}

impl HorizontalTransform {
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

    /// Zero the modes beyond the 2/3 rule (|m| > n_x/3 or |n| > n_y/3) and the Nyquist modes.
    pub fn dealias(&self, spectral: &mut [Complex64]) {
        let (ny, mx) = (self.ny, self.nx / 2 + 1);
        let (cut_x, cut_y) = (self.nx / 3, self.ny / 3);
        spectral.par_chunks_mut(self.plane_len()).for_each(|plane| {
            for y in 0..ny {
                let signed = if y <= ny / 2 { y } else { ny - y };
                for m in 0..mx {
                    if m > cut_x || signed > cut_y || m == self.nx / 2 || (ny % 2 == 0 && y == ny / 2) {
                        plane[y * mx + m] = Complex64::new(0.0, 0.0);
                    }
                }
            }
        });
    }
}

/// The Fourier modes the solver keeps: k_x columns m ≤ n_x/3 and k_y rows |n| ≤ n_y/3, Nyquist
/// left out (the 2/3 rule). Solver state is stored for these modes only, column by column
/// ("mode-major"): mode q = i n_rows + j holds column `columns[i]`, row `rows[j]`, and each
/// field of a mode is a contiguous run of values in z.
#[derive(Clone, Debug)]
pub struct ModeSet {
    pub columns: Vec<usize>,
    pub rows: Vec<usize>,
}

impl ModeSet {
    pub fn new(nx: usize, ny: usize) -> Self {
        let columns = (0..=nx / 3).filter(|&m| 2 * m != nx || nx == 0).collect();
        let rows = (0..ny).filter(|&n| n.min(ny - n) <= ny / 3 && 2 * n != ny).collect();
        ModeSet { columns, rows }
    }

    pub fn len(&self) -> usize {
        self.columns.len() * self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl HorizontalTransform {
    /// The modes kept after dealiasing.
    pub fn modes(&self) -> ModeSet {
        ModeSet::new(self.nx, self.ny)
    }

    /// Inverse transform of planes `planes` of a mode-major field: the value of mode q at
    /// plane z is `data[q * stride + offset + z]`. `physical` holds `planes.len()` planes and
    /// `staging` at least as many complex planes. Modes outside the set are zero.
    ///
    /// Each task takes a block of `Z_BLOCK` planes: it copies the block's values of every mode
    /// (one cache line per mode) into its staging planes, then transforms each plane in y and
    /// x while the plane is in cache.
    #[allow(clippy::too_many_arguments)]
    pub fn to_physical(
        &self,
        modes: &ModeSet,
        data: &[Complex64],
        stride: usize,
        offset: usize,
        planes: Range<usize>,
        physical: &mut [f64],
        staging: &mut [Complex64],
    ) {
        let (nx, ny, mx, pl) = (self.nx, self.ny, self.nx / 2 + 1, self.plane_len());
        let norm = 1.0 / (nx * ny) as f64;
        let rows = modes.rows.len();
        let staging = &mut staging[..planes.len() * pl];
        staging.par_chunks_mut(Z_BLOCK * pl).zip(physical.par_chunks_mut(Z_BLOCK * nx * ny)).enumerate().for_each(|(b, (stage, field))| {
            let z0 = planes.start + b * Z_BLOCK;
            let depth = stage.len() / pl;
            for (i, &m) in modes.columns.iter().enumerate() {
                for (j, &n) in modes.rows.iter().enumerate() {
                    let source = &data[(i * rows + j) * stride + offset + z0..][..depth];
                    for (dz, value) in source.iter().enumerate() {
                        stage[dz * pl + n * mx + m] = *value;
                    }
                }
            }
            let s = &mut *self.scratch[z0].lock().expect("one block per task");
            for (plane, field) in stage.chunks_mut(pl).zip(field.chunks_mut(nx * ny)) {
                for &m in &modes.columns {
                    s.column.fill(Complex64::new(0.0, 0.0));
                    for &n in &modes.rows {
                        s.column[n] = plane[n * mx + m];
                    }
                    self.inverse_y.process_with_scratch(&mut s.column, &mut s.fft_scratch);
                    for (y, c) in s.column.iter().enumerate() {
                        plane[y * mx + m] = *c;
                    }
                }
                let first_dropped = modes.columns.last().map_or(0, |m| m + 1);
                for y in 0..ny {
                    let row = &mut plane[y * mx..(y + 1) * mx];
                    row[first_dropped..].fill(Complex64::new(0.0, 0.0));
                    row[0].im = 0.0;
                    self.inverse_x
                        .process_with_scratch(row, &mut field[y * nx..(y + 1) * nx], &mut s.real_scratch)
                        .expect("lengths fixed at planning");
                    field[y * nx..(y + 1) * nx].iter_mut().for_each(|v| *v *= norm);
                }
            }
        });
    }

    /// Forward transform of `physical` (`planes.len()` planes) into planes `planes` of a
    /// mode-major field (layout as in `to_physical`); modes outside the set are dropped.
    /// `staging` holds `planes.len()` complex planes between the transforms (in x and y, per
    /// plane) and the scatter into the modes (per group of four k_x columns, which share a
    /// cache line of the staging planes).
    #[allow(clippy::too_many_arguments)]
    pub fn to_spectral(
        &self,
        modes: &ModeSet,
        physical: &[f64],
        planes: Range<usize>,
        data: &mut [Complex64],
        stride: usize,
        offset: usize,
        staging: &mut [Complex64],
    ) {
        let (nx, ny, mx, pl) = (self.nx, self.ny, self.nx / 2 + 1, self.plane_len());
        let staging = &mut staging[..planes.len() * pl];
        staging.par_chunks_mut(pl).zip(physical.par_chunks(nx * ny)).zip(planes.clone().into_par_iter()).for_each(|((plane, field), z)| {
            let s = &mut *self.scratch[z].lock().expect("one plane per task");
            for y in 0..ny {
                s.row.copy_from_slice(&field[y * nx..(y + 1) * nx]);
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
        let rows = modes.rows.len();
        data.par_chunks_mut(M_BLOCK * rows * stride).zip(modes.columns.par_chunks(M_BLOCK)).for_each(|(block, columns)| {
            // z outermost: the staging plane is read row by row, and the modes' lines being
            // written (one per mode and plane) stay in cache from one plane to the next.
            for z in planes.clone() {
                let plane = &staging[(z - planes.start) * pl..][..pl];
                for (j, &n) in modes.rows.iter().enumerate() {
                    let line = &plane[n * mx..];
                    for (ii, &m) in columns.iter().enumerate() {
                        block[(ii * rows + j) * stride + offset + z] = line[m];
                    }
                }
            }
        });
    }
}

/// Planes per task of the inverse transform: one cache line of z values per mode.
const Z_BLOCK: usize = 4;
/// k_x columns per task of the forward scatter: one cache line of a staging row.
const M_BLOCK: usize = 4;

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

    #[test]
    fn dealiasing_keeps_two_thirds() {
        let t = HorizontalTransform::new(12, 12, 1, 1.0, 1.0);
        let mut spectral = vec![Complex64::new(1.0, 1.0); t.plane_len()];
        t.dealias(&mut spectral);
        let mx = 7;
        let kept = |m: usize, n: usize| spectral[n * mx + m] != Complex64::new(0.0, 0.0);
        assert!(kept(4, 4) && kept(0, 8) && kept(4, 0));
        assert!(!kept(5, 0) && !kept(0, 5) && !kept(0, 7) && !kept(6, 0) && !kept(0, 6));
    }
}
