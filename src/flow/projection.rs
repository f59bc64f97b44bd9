//! The pressure projection of one Fourier mode (k_x, k_y): u, v and p at cell centres,
//! w on faces with w = 0 at the wall and the top. The Poisson operator is built from the same
//! discrete divergence D and gradient G as the projection, D G − k², so the projected field
//! is divergence-free to round-off (issue 3, "Pressure").

use super::grid::VerticalGrid;
use super::tridiagonal;
use rustfft::num_complex::Complex64;

/// One mode's velocity: `u`, `v` per cell, `w` per face (n + 1, the two ends zero).
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// k_x (1/m).
    pub kx: f64,
    /// k_y (1/m).
    pub ky: f64,
    /// u per cell.
    pub u: Vec<Complex64>,
    /// v per cell.
    pub v: Vec<Complex64>,
    /// w per face.
    pub w: Vec<Complex64>,
}

/// i k_x û + i k_y v̂ + (ŵ_{k+1} − ŵ_k)/Δz_k at each cell.
pub fn divergence(grid: &VerticalGrid, mode: &Mode, out: &mut [Complex64]) {
    let i = Complex64::i();
    for (k, d) in out.iter_mut().enumerate().take(grid.cells()) {
        *d = i * mode.kx * mode.u[k] + i * mode.ky * mode.v[k] + (mode.w[k + 1] - mode.w[k]) / grid.widths[k];
    }
}

/// Reusable work arrays (allocated once per grid).
pub struct ProjectionScratch {
    lower: Vec<f64>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
    pressure: Vec<Complex64>,
    thomas: Vec<f64>,
}

impl ProjectionScratch {
    /// The potential φ of the last projection (u ← u − ∇φ), per cell.
    pub fn potential(&self) -> &[Complex64] {
        &self.pressure
    }

    /// Scratch for `cells` cells.
    pub fn new(cells: usize) -> Self {
        ProjectionScratch {
            lower: vec![0.0; cells],
            diagonal: vec![0.0; cells],
            upper: vec![0.0; cells],
            pressure: vec![Complex64::new(0.0, 0.0); cells],
            thomas: vec![0.0; cells],
        }
    }
}

/// Solve (D G − k²) p = D·u and set u ← u − ∇p; returns nothing, leaves p in the scratch.
/// The k = 0 mode's operator is singular (p is defined up to a constant): p_0 = 0 replaces
/// its first equation, which the others imply.
pub fn project(grid: &VerticalGrid, mode: &mut Mode, scratch: &mut ProjectionScratch) {
    let n = grid.cells();
    let z = &grid.centres;
    let k2 = mode.kx * mode.kx + mode.ky * mode.ky;
    divergence(grid, mode, &mut scratch.pressure);
    for k in 0..n {
        // (G p)_{k+1/2} = (p_{k+1} − p_k)/(z_{k+1} − z_k) on interior faces, 0 on the two ends.
        let (down, up) = (if k > 0 { 1.0 / (z[k] - z[k - 1]) } else { 0.0 }, if k + 1 < n { 1.0 / (z[k + 1] - z[k]) } else { 0.0 });
        let w = 1.0 / grid.widths[k];
        scratch.lower[k] = down * w;
        scratch.upper[k] = up * w;
        scratch.diagonal[k] = -(down + up) * w - k2;
    }
    if k2 == 0.0 {
        scratch.diagonal[0] = 1.0;
        scratch.upper[0] = 0.0;
        scratch.pressure[0] = Complex64::new(0.0, 0.0);
    }
    tridiagonal::solve(&scratch.lower, &scratch.diagonal, &scratch.upper, &mut scratch.pressure, &mut scratch.thomas);
    let p = &scratch.pressure;
    let i = Complex64::i();
    for ((u, v), &pk) in mode.u.iter_mut().zip(mode.v.iter_mut()).zip(p.iter()) {
        *u -= i * mode.kx * pk;
        *v -= i * mode.ky * pk;
    }
    for k in 1..n {
        mode.w[k] -= (p[k] - p[k - 1]) / (z[k] - z[k - 1]);
    }
}
