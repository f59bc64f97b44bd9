//! The horizontal-mean (k_x = k_y = 0) streamwise momentum equation of the channel,
//! ∂u/∂t = G + ν ∂²u/∂z², advanced by the RK3–Crank–Nicolson scheme of `rk3`: the laminar
//! problems of issue 3 (steady profile, start-up) that verify the z operator and the time
//! scheme before the full solver uses them.

use super::grid::VerticalGrid;
use super::rk3::{ALPHA, GAMMA, ZETA};
use super::tridiagonal;

/// The mean flow alone: the start-up of the laminar channel (a check against the series solution).
pub struct MeanFlow {
    /// The vertical grid.
    pub grid: VerticalGrid,
    /// ν (m²/s).
    pub viscosity: f64,
    /// ⟨u⟩ per cell (m/s).
    pub u: Vec<f64>,
    d2: (Vec<f64>, Vec<f64>, Vec<f64>),
    rhs: Vec<f64>,
    lower: Vec<f64>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
    scratch: Vec<f64>,
}

impl MeanFlow {
    /// Water at rest.
    pub fn at_rest(grid: VerticalGrid, viscosity: f64) -> Self {
        let n = grid.cells();
        let d2 = grid.second_derivative();
        MeanFlow {
            grid,
            viscosity,
            u: vec![0.0; n],
            d2,
            rhs: vec![0.0; n],
            lower: vec![0.0; n],
            diagonal: vec![0.0; n],
            upper: vec![0.0; n],
            scratch: vec![0.0; n],
        }
    }

    /// One RK3 step of Δt under the pressure gradient G (forcing per unit mass, m/s²).
    pub fn step(&mut self, forcing: f64, dt: f64) {
        let n = self.u.len();
        let (a, b, c) = &self.d2;
        for k in 0..3 {
            let alpha = ALPHA[k] * dt * self.viscosity;
            // The forcing is constant, so both explicit terms are G.
            let explicit = dt * (GAMMA[k] + ZETA[k]) * forcing;
            for i in 0..n {
                let laplacian =
                    b[i] * self.u[i] + if i > 0 { a[i] * self.u[i - 1] } else { 0.0 } + if i + 1 < n { c[i] * self.u[i + 1] } else { 0.0 };
                self.rhs[i] = self.u[i] + alpha * laplacian + explicit;
                self.lower[i] = -alpha * a[i];
                self.diagonal[i] = 1.0 - alpha * b[i];
                self.upper[i] = -alpha * c[i];
            }
            tridiagonal::solve(&self.lower, &self.diagonal, &self.upper, &mut self.rhs, &mut self.scratch);
            self.u.copy_from_slice(&self.rhs);
        }
    }

    /// The steady state ν ∂²u/∂z² = −G, solved directly.
    pub fn steady(&mut self, forcing: f64) {
        let MeanFlow { d2: (a, b, c), u, viscosity, scratch, .. } = self;
        u.fill(-forcing / *viscosity);
        tridiagonal::solve(a, b, c, u, scratch);
    }

    /// U_b (m/s).
    pub fn bulk_velocity(&self) -> f64 {
        self.grid.bulk_average(&self.u)
    }
}

/// U_b(t) of the open channel started from rest under G (issue 3, test 2):
/// G h²/(3ν) − Σ_n 2G/(ν h² λ_n⁴) e^{−ν λ_n² t}, λ_n = (2n − 1)π/(2h).
pub fn startup_bulk_velocity(forcing: f64, viscosity: f64, height: f64, time: f64) -> f64 {
    let steady = forcing * height * height / (3.0 * viscosity);
    let transient: f64 = (1..2000)
        .map(|n| {
            let lambda = (2 * n - 1) as f64 * std::f64::consts::PI / (2.0 * height);
            2.0 * forcing / (viscosity * height * height * lambda.powi(4)) * (-viscosity * lambda * lambda * time).exp()
        })
        .sum();
    steady - transient
}
