//! The vertical grid: n_z cells between the wall (z = 0) and the top (z = h), clustered at
//! the wall (and at the top for a closed channel) by a tanh map; u, v and p live at cell
//! centres, w on the faces. Second-order finite differences in flux form.

/// The top boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Top {
    /// Rigid lid: w = 0, ∂u/∂z = ∂v/∂z = 0 (the open channel of PAPER.md).
    FreeSlip,
    /// A second wall (closed channel, for comparison with channel DNS).
    NoSlip,
}

#[derive(Clone, Debug, PartialEq)]
/// The stretched vertical grid: faces, centres and widths.
pub struct VerticalGrid {
    /// Depth h (m).
    pub height: f64,
    /// n + 1 faces, 0 … h.
    pub faces: Vec<f64>,
    /// n cell centres, midway between faces.
    pub centres: Vec<f64>,
    /// n cell widths Δz_k.
    pub widths: Vec<f64>,
    /// The lid's condition.
    pub top: Top,
}

impl VerticalGrid {
    /// Faces z_k = h (1 − tanh(γ(1 − ξ))/tanh γ), ξ = k/n, clustered at the wall (γ → 0 is
    /// uniform); for a no-slip top, z_k = (h/2)(1 + tanh(γ(2ξ − 1))/tanh γ), clustered at both.
    pub fn stretched(cells: usize, height: f64, gamma: f64, top: Top) -> Self {
        let faces: Vec<f64> = (0..=cells)
            .map(|k| {
                let xi = k as f64 / cells as f64;
                if gamma.abs() < 1e-12 {
                    height * xi
                } else {
                    match top {
                        Top::FreeSlip => height * (1.0 - (gamma * (1.0 - xi)).tanh() / gamma.tanh()),
                        Top::NoSlip => 0.5 * height * (1.0 + (gamma * (2.0 * xi - 1.0)).tanh() / gamma.tanh()),
                    }
                }
            })
            .collect();
        let centres = faces.windows(2).map(|f| 0.5 * (f[0] + f[1])).collect();
        let widths = faces.windows(2).map(|f| f[1] - f[0]).collect();
        VerticalGrid { height, faces, centres, widths, top }
    }

    /// Cells n.
    pub fn cells(&self) -> usize {
        self.centres.len()
    }

    /// The rows (a, b, c) of ∂²/∂z² on cell-centred values, with u = 0 at a wall and zero flux
    /// at a free-slip top: (D2 u)_k = a_k u_{k−1} + b_k u_k + c_k u_{k+1}. Interior fluxes are
    /// secant slopes between centres; a wall flux is the slope at the wall of the parabola
    /// through the wall value and the first two centres, so that quadratics are exact on a
    /// uniform grid.
    pub fn second_derivative(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.cells();
        let z = &self.centres;
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            let w = 1.0 / self.widths[k];
            if k + 1 < n {
                let up = 1.0 / (z[k + 1] - z[k]);
                b[k] -= up * w;
                c[k] += up * w;
            } else if self.top == Top::NoSlip {
                // Flux at the top wall, mirrored from the bottom closure.
                let (d0, d1) = (self.height - z[k], self.height - z[k - 1]);
                b[k] -= d1 / (d0 * (d1 - d0)) * w;
                a[k] += d0 / (d1 * (d1 - d0)) * w;
            }
            if k > 0 {
                let down = 1.0 / (z[k] - z[k - 1]);
                b[k] -= down * w;
                a[k] += down * w;
            } else {
                // du/dz at z = 0 from the parabola through (0, 0), (z0, u0), (z1, u1).
                let (z0, z1) = (z[0], z[1]);
                b[k] -= z1 / (z0 * (z1 - z0)) * w;
                c[k] += z0 / (z1 * (z1 - z0)) * w;
            }
        }
        (a, b, c)
    }

    /// ∫₀ʰ u dz / h for cell-centred values, with the midpoint rule's curvature correction
    /// Δz²/24 u″ so that quadratics integrate exactly.
    pub fn bulk_average(&self, u: &[f64]) -> f64 {
        let (a, b, c) = self.second_derivative();
        let n = self.cells();
        (0..n)
            .map(|k| {
                let curvature = b[k] * u[k] + if k > 0 { a[k] * u[k - 1] } else { 0.0 } + if k + 1 < n { c[k] * u[k + 1] } else { 0.0 };
                self.widths[k] * (u[k] + self.widths[k].powi(2) / 24.0 * curvature)
            })
            .sum::<f64>()
            / self.height
    }

    /// ∂²/∂z² on the interior faces 1 … n − 1 of face values, with w = 0 on the two end faces.
    pub fn face_second_derivative(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.cells();
        let (mut a, mut b, mut c) = (vec![0.0; n + 1], vec![0.0; n + 1], vec![0.0; n + 1]);
        for j in 1..n {
            let spacing = 1.0 / (self.centres[j] - self.centres[j - 1]);
            let (up, down) = (1.0 / self.widths[j], 1.0 / self.widths[j - 1]);
            a[j] = down * spacing;
            c[j] = up * spacing;
            b[j] = -(up + down) * spacing;
        }
        (a, b, c)
    }

    /// Weights w_k with `bulk_average(u) = Σ w_k u_k` (the average is linear in u).
    pub fn bulk_weights(&self) -> Vec<f64> {
        let n = self.cells();
        (0..n)
            .map(|k| {
                let mut unit = vec![0.0; n];
                unit[k] = 1.0;
                self.bulk_average(&unit)
            })
            .collect()
    }

    /// du/dz at the wall z = 0 from the parabola through the wall value 0 and the first two
    /// centres (the closure of `second_derivative`): the pair (w0, w1) with du/dz = w0 u0 + w1 u1.
    pub fn wall_gradient_weights(&self) -> (f64, f64) {
        let (z0, z1) = (self.centres[0], self.centres[1]);
        (z1 / (z0 * (z1 - z0)), -z0 / (z1 * (z1 - z0)))
    }
}
