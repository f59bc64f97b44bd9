//! One Fourier mode (k_x, k_y = 0) of the Navier–Stokes equations linearised about a
//! parallel base flow U(z): the same staggered grid, RK3–Crank–Nicolson scheme and projection
//! as the full solver, on the problem with a published answer (Orr–Sommerfeld; issue 3,
//! test 5). Advection by U and the production −w dU/dz are explicit; viscous terms implicit.
//! Pressure is incremental: each predictor carries the last substep's pressure gradient, the
//! projection finds only the increment φ, and p ← p + φ/(Δt (γ_k + ζ_k)). Without it the
//! splitting error makes pressure-coupled modes first order in Δt.

use super::grid::VerticalGrid;
use super::projection::{project, Mode, ProjectionScratch};
use super::rk3::{ALPHA, GAMMA, ZETA};
use super::tridiagonal;
use rustfft::num_complex::Complex64;

/// One Fourier mode of the linearised solver (the Orr–Sommerfeld checks).
pub struct LinearMode {
    /// The vertical grid.
    pub grid: VerticalGrid,
    /// k_x (1/m).
    pub kx: f64,
    /// ν (m²/s).
    pub viscosity: f64,
    /// U and dU/dz at cell centres, U at faces.
    base_centre: Vec<f64>,
    shear_centre: Vec<f64>,
    base_face: Vec<f64>,
    /// The mode's velocity.
    pub mode: Mode,
    d2_centre: (Vec<f64>, Vec<f64>, Vec<f64>),
    d2_face: (Vec<f64>, Vec<f64>, Vec<f64>),
    previous_u: Vec<Complex64>,
    previous_w: Vec<Complex64>,
    /// The pressure (per unit density) of the last substep, carried into the next predictor.
    pressure: Vec<Complex64>,
    projection: ProjectionScratch,
    work: Work,
}

struct Work {
    explicit_u: Vec<Complex64>,
    explicit_w: Vec<Complex64>,
    rhs: Vec<Complex64>,
    lower: Vec<f64>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
    thomas: Vec<f64>,
}

fn zero() -> Complex64 {
    Complex64::new(0.0, 0.0)
}

impl LinearMode {
    /// `base(z)` returns (U, dU/dz); `mode` holds the initial perturbation (projected here).
    pub fn new(grid: VerticalGrid, kx: f64, viscosity: f64, base: impl Fn(f64) -> (f64, f64), mode: Mode) -> Self {
        let n = grid.cells();
        let base_centre = grid.centres.iter().map(|&z| base(z).0).collect();
        let shear_centre = grid.centres.iter().map(|&z| base(z).1).collect();
        let base_face = grid.faces.iter().map(|&z| base(z).0).collect();
        let d2_centre = grid.second_derivative();
        let d2_face = grid.face_second_derivative();
        let mut projection = ProjectionScratch::new(n);
        let mut mode = mode;
        project(&grid, &mut mode, &mut projection);
        LinearMode {
            kx,
            viscosity,
            base_centre,
            shear_centre,
            base_face,
            mode,
            d2_centre,
            d2_face,
            previous_u: vec![zero(); n],
            previous_w: vec![zero(); n + 1],
            pressure: vec![zero(); n],
            projection,
            work: Work {
                explicit_u: vec![zero(); n],
                explicit_w: vec![zero(); n + 1],
                rhs: vec![zero(); n + 1],
                lower: vec![0.0; n + 1],
                diagonal: vec![0.0; n + 1],
                upper: vec![0.0; n + 1],
                thomas: vec![0.0; n + 1],
            },
            grid,
        }
    }

    /// Kinetic energy of the mode, Σ Δz |u|² over cells plus Σ δz |w|² over interior faces.
    pub fn energy(&self) -> f64 {
        let g = &self.grid;
        let cells: f64 = self.mode.u.iter().zip(&g.widths).map(|(u, dz)| u.norm_sqr() * dz).sum();
        let faces: f64 = (1..g.cells()).map(|j| self.mode.w[j].norm_sqr() * (g.centres[j] - g.centres[j - 1])).sum();
        cells + faces
    }

    /// Advance by one RK3 step of `dt`.
    pub fn step(&mut self, dt: f64) {
        let n = self.grid.cells();
        let i = Complex64::i();
        let kx = self.kx;
        for k in 0..3 {
            let alpha = ALPHA[k] * dt * self.viscosity;
            // Explicit terms of this substep: −i k_x U u − w dU/dz (w averaged to the centre),
            // and −i k_x U w on the faces.
            let w = &mut self.work;
            for c in 0..n {
                w.explicit_u[c] =
                    -i * kx * self.base_centre[c] * self.mode.u[c] - 0.5 * (self.mode.w[c] + self.mode.w[c + 1]) * self.shear_centre[c];
            }
            for j in 0..=n {
                w.explicit_w[j] = -i * kx * self.base_face[j] * self.mode.w[j];
            }
            let (nu, nw) = (&w.explicit_u, &w.explicit_w);
            // The old pressure gradient acts over this substep's span of time.
            let span = dt * (GAMMA[k] + ZETA[k]);
            let p = &self.pressure;
            let z = &self.grid.centres;
            // u: (I − αΔtν(D2 − k²)) u* = (I + αΔtν(D2 − k²)) u + Δt (γ N + ζ N_prev).
            let (a, b, c) = &self.d2_centre;
            for r in 0..n {
                let lap = (b[r] - kx * kx) * self.mode.u[r]
                    + if r > 0 { a[r] * self.mode.u[r - 1] } else { zero() }
                    + if r + 1 < n { c[r] * self.mode.u[r + 1] } else { zero() };
                w.rhs[r] = self.mode.u[r] + lap * alpha + (nu[r] * GAMMA[k] + self.previous_u[r] * ZETA[k]) * dt - i * kx * p[r] * span;
                w.lower[r] = -alpha * a[r];
                w.diagonal[r] = 1.0 - alpha * (b[r] - kx * kx);
                w.upper[r] = -alpha * c[r];
            }
            tridiagonal::solve(&w.lower[..n], &w.diagonal[..n], &w.upper[..n], &mut w.rhs[..n], &mut w.thomas[..n]);
            self.mode.u.copy_from_slice(&w.rhs[..n]);
            // w on the interior faces 1 … n − 1.
            let (a, b, c) = &self.d2_face;
            for j in 1..n {
                let lap = (b[j] - kx * kx) * self.mode.w[j] + a[j] * self.mode.w[j - 1] + c[j] * self.mode.w[j + 1];
                w.rhs[j] = self.mode.w[j] + lap * alpha + (nw[j] * GAMMA[k] + self.previous_w[j] * ZETA[k]) * dt
                    - (p[j] - p[j - 1]) * (span / (z[j] - z[j - 1]));
                w.lower[j] = -alpha * a[j];
                w.diagonal[j] = 1.0 - alpha * (b[j] - kx * kx);
                w.upper[j] = -alpha * c[j];
            }
            tridiagonal::solve(&w.lower[1..n], &w.diagonal[1..n], &w.upper[1..n], &mut w.rhs[1..n], &mut w.thomas[1..n]);
            self.mode.w[1..n].copy_from_slice(&w.rhs[1..n]);
            project(&self.grid, &mut self.mode, &mut self.projection);
            for (p, phi) in self.pressure.iter_mut().zip(self.projection.potential()) {
                *p += phi / span;
            }
            self.previous_u.copy_from_slice(&w.explicit_u);
            self.previous_w.copy_from_slice(&w.explicit_w);
        }
    }
}
