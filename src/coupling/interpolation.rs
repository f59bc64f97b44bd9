//! Sixth-order Lagrange interpolation of a grid field at a point (PAPER.md: the fluid
//! velocity at each grain centre): six nodes per direction, periodic and uniform in x and y,
//! on the stretched nodes in z with the stencil shifted to one side near the wall and the top
//! so that it never leaves the grid. Exact for polynomials of degree ≤ 5 along each direction.

/// The six weights and first node of a stencil along one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    /// Index of the first node (for a periodic direction, before wrapping).
    pub first: isize,
    /// Lagrange weights of the six nodes.
    pub weights: [f64; 6],
}

/// Lagrange weights of the nodes `nodes` (six) at `x`.
fn lagrange(nodes: &[f64; 6], x: f64) -> [f64; 6] {
    std::array::from_fn(|k| {
        let mut w = 1.0;
        for (j, &xj) in nodes.iter().enumerate() {
            if j != k {
                w *= (x - xj) / (nodes[k] - xj);
            }
        }
        w
    })
}

/// Weights of the derivative at `x` of the Lagrange interpolant on `nodes`:
/// L_k'(x) = Σ_{i≠k} 1/(x_k − x_i) Π_{m≠i,k} (x − x_m)/(x_k − x_m), free of division by
/// x − x_m so that it holds on the nodes too. Exact for polynomials of degree ≤ 5.
fn lagrange_derivative(nodes: &[f64; 6], x: f64) -> [f64; 6] {
    std::array::from_fn(|k| {
        let mut sum = 0.0;
        for (i, &xi) in nodes.iter().enumerate() {
            if i == k {
                continue;
            }
            let mut term = 1.0 / (nodes[k] - xi);
            for (m, &xm) in nodes.iter().enumerate() {
                if m != i && m != k {
                    term *= (x - xm) / (nodes[k] - xm);
                }
            }
            sum += term;
        }
        sum
    })
}

/// The stencil at `x` on the periodic uniform grid x_i = i h (i ∈ ℤ, wrapped by the caller):
/// nodes i₀ − 2 … i₀ + 3 with i₀ = ⌊x/h⌋, so the point lies in the middle interval.
pub fn periodic_stencil(x: f64, spacing: f64) -> Stencil {
    periodic(x, spacing, false)
}

/// `periodic_stencil` for the derivative d/dx.
pub fn periodic_derivative_stencil(x: f64, spacing: f64) -> Stencil {
    periodic(x, spacing, true)
}

fn periodic(x: f64, spacing: f64, derivative: bool) -> Stencil {
    let s = x / spacing;
    let i0 = s.floor();
    let xi = s - i0;
    let nodes = [-2.0, -1.0, 0.0, 1.0, 2.0, 3.0];
    let weights = if derivative { lagrange_derivative(&nodes, xi).map(|w| w / spacing) } else { lagrange(&nodes, xi) };
    Stencil { first: i0 as isize - 2, weights }
}

/// The stencil at `z` on the increasing nodes `nodes` (at least six): the six consecutive
/// nodes centred on the interval holding z, shifted inwards near the ends (one-sided there).
pub fn stretched_stencil(z: f64, nodes: &[f64]) -> Stencil {
    stretched(z, nodes, false)
}

/// `stretched_stencil` for the derivative d/dz.
pub fn stretched_derivative_stencil(z: f64, nodes: &[f64]) -> Stencil {
    stretched(z, nodes, true)
}

fn stretched(z: f64, nodes: &[f64], derivative: bool) -> Stencil {
    let n = nodes.len();
    let interval = nodes.partition_point(|&node| node <= z).saturating_sub(1);
    let first = interval.saturating_sub(2).min(n - 6);
    let local: [f64; 6] = std::array::from_fn(|k| nodes[first + k]);
    let weights = if derivative { lagrange_derivative(&local, z) } else { lagrange(&local, z) };
    Stencil { first: first as isize, weights }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact for every polynomial of degree ≤ 5, inside and next to both ends of a
    /// stretched grid.
    #[test]
    fn stretched_stencil_is_exact_for_quintics() {
        let nodes: Vec<f64> = (0..=20).map(|k| 1.0 - (1.6 * (1.0 - k as f64 / 20.0)).tanh() / 1.6f64.tanh()).collect();
        let p = |z: f64| 0.3 - 1.2 * z + 2.0 * z.powi(2) - 0.7 * z.powi(3) + 1.1 * z.powi(4) - 0.9 * z.powi(5);
        for z in [0.0, 0.001, 0.02, 0.31, 0.5, 0.77, 0.999, 1.0] {
            let s = stretched_stencil(z, &nodes);
            let value: f64 = (0..6).map(|k| s.weights[k] * p(nodes[s.first as usize + k])).sum();
            assert!((value - p(z)).abs() < 1e-12, "z = {z}: {value} vs {}", p(z));
        }
    }

    /// Sixth order on a smooth periodic function: the error falls ~64-fold per halving of h.
    #[test]
    fn periodic_stencil_is_sixth_order() {
        let f = |x: f64| (std::f64::consts::TAU * x).sin() + 0.3 * (2.0 * std::f64::consts::TAU * x).cos();
        let error = |n: usize| {
            let h = 1.0 / n as f64;
            (0..97)
                .map(|k| {
                    let x = 0.0103 * k as f64;
                    let s = periodic_stencil(x, h);
                    let value: f64 = (0..6).map(|j| s.weights[j] * f((s.first + j as isize) as f64 * h)).sum();
                    (value - f(x)).abs()
                })
                .fold(0.0, f64::max)
        };
        let (e1, e2, e3) = (error(16), error(32), error(64));
        let (o1, o2) = ((e1 / e2).log2(), (e2 / e3).log2());
        assert!(o1 > 5.7 && o2 > 5.8, "orders {o1}, {o2} (errors {e1:e}, {e2:e}, {e3:e})");
    }
}

/// The fluid velocity of a flow field at points, by sixth-order Lagrange interpolation: u and
/// v from the cell centres (with the no-slip wall, and a no-slip top, as nodes of value zero),
/// w from the faces (zero at the wall and the top). Fields are [z][y][x] as the solver
/// writes them.
pub struct VelocityInterpolator {
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    /// z nodes of u and v: (wall,) centres (, top), and whether the first/last is a wall.
    centre_nodes: Vec<f64>,
    wall_below: bool,
    wall_above: bool,
    faces: Vec<f64>,
}

impl VelocityInterpolator {
    /// `no_slip_top`: the top is a wall (closed channel); otherwise a free-slip lid, where u
    /// and v are not prescribed and the stencil is one-sided from the centres.
    pub fn new(nx: usize, ny: usize, lx: f64, ly: f64, centres: &[f64], faces: &[f64], no_slip_top: bool) -> Self {
        let mut centre_nodes = vec![faces[0]];
        centre_nodes.extend_from_slice(centres);
        if no_slip_top {
            centre_nodes.push(*faces.last().expect("faces"));
        }
        VelocityInterpolator {
            nx,
            ny,
            dx: lx / nx as f64,
            dy: ly / ny as f64,
            centre_nodes,
            wall_below: true,
            wall_above: no_slip_top,
            faces: faces.to_vec(),
        }
    }

    /// (u, v, w) at `point`; x and y may lie outside [0, L) (periodic).
    pub fn velocity(&self, u: &[f64], v: &[f64], w: &[f64], point: [f64; 3]) -> [f64; 3] {
        let (sx, sy) = (periodic_stencil(point[0], self.dx), periodic_stencil(point[1], self.dy));
        let (sz, sf) = (stretched_stencil(point[2], &self.centre_nodes), stretched_stencil(point[2], &self.faces));
        self.evaluate(u, v, w, [sx, sy], sz, sf)
    }

    /// The velocity gradient at `point`, g[i][k] = ∂u_i/∂x_k, by differentiating the same
    /// interpolants (exact for polynomials of degree ≤ 5 along each direction, fifth order on
    /// smooth fields). For plug-in forces that need the vorticity or the fluid acceleration.
    pub fn gradient(&self, u: &[f64], v: &[f64], w: &[f64], point: [f64; 3]) -> [[f64; 3]; 3] {
        let (sx, sy) = (periodic_stencil(point[0], self.dx), periodic_stencil(point[1], self.dy));
        let (dx, dy) = (periodic_derivative_stencil(point[0], self.dx), periodic_derivative_stencil(point[1], self.dy));
        let (sz, sf) = (stretched_stencil(point[2], &self.centre_nodes), stretched_stencil(point[2], &self.faces));
        let (dz, df) = (stretched_derivative_stencil(point[2], &self.centre_nodes), stretched_derivative_stencil(point[2], &self.faces));
        let columns =
            [self.evaluate(u, v, w, [dx, sy], sz, sf), self.evaluate(u, v, w, [sx, dy], sz, sf), self.evaluate(u, v, w, [sx, sy], dz, df)];
        std::array::from_fn(|i| std::array::from_fn(|k| columns[k][i]))
    }

    /// Σ of the stencils' weights times the field: u, v on the centre nodes (`centres`), w on
    /// the faces (`faces`).
    fn evaluate(&self, u: &[f64], v: &[f64], w: &[f64], [sx, sy]: [Stencil; 2], centres: Stencil, faces: Stencil) -> [f64; 3] {
        let plane = self.nx * self.ny;
        let columns: [usize; 6] = std::array::from_fn(|a| (sx.first + a as isize).rem_euclid(self.nx as isize) as usize);
        let rows: [usize; 6] = std::array::from_fn(|b| (sy.first + b as isize).rem_euclid(self.ny as isize) as usize * self.nx);
        let horizontal = |field: &[f64], k: usize| -> f64 {
            let base = k * plane;
            let mut sum = 0.0;
            for (b, &row) in rows.iter().enumerate() {
                let mut line = 0.0;
                for (a, &column) in columns.iter().enumerate() {
                    line += sx.weights[a] * field[base + row + column];
                }
                sum += sy.weights[b] * line;
            }
            sum
        };
        let cells = self.centre_nodes.len() - usize::from(self.wall_below) - usize::from(self.wall_above);
        let mut uv = [0.0, 0.0];
        for c in 0..6 {
            let node = centres.first as usize + c;
            if (self.wall_below && node == 0) || node > cells - 1 + usize::from(self.wall_below) {
                continue;
            }
            let k = node - usize::from(self.wall_below);
            uv[0] += centres.weights[c] * horizontal(u, k);
            uv[1] += centres.weights[c] * horizontal(v, k);
        }
        let w_value = (0..6).map(|c| faces.weights[c] * horizontal(w, faces.first as usize + c)).sum();
        [uv[0], uv[1], w_value]
    }
}

#[cfg(test)]
mod field_tests {
    use super::*;

    /// A field made of a quintic in z times a trigonometric polynomial in x, y that the
    /// periodic stencil resolves well: exact in z, sixth order in x and y.
    #[test]
    fn interpolates_staggered_fields_with_wall_nodes() {
        let (lx, ly, h) = (0.12, 0.06, 0.04);
        let n = 16;
        let faces: Vec<f64> = (0..=n).map(|k| h * (1.0 - (1.5 * (1.0 - k as f64 / n as f64)).tanh() / 1.5f64.tanh())).collect();
        let centres: Vec<f64> = faces.windows(2).map(|f| 0.5 * (f[0] + f[1])).collect();
        let profile = |z: f64| z * (2.0 * h - z) * (1.0 + z / h + (z / h).powi(3)); // zero at the wall
        let w_profile = |z: f64| z * (h - z) * (1.0 + 2.0 * z / h); // zero at the wall and the lid
        let error = |nx: usize, amplitude: f64| {
            let ny = nx / 2;
            let interp = VelocityInterpolator::new(nx, ny, lx, ly, &centres, &faces, false);
            let horizontal =
                |x: f64, y: f64| 1.0 + amplitude * (std::f64::consts::TAU * x / lx).sin() * (std::f64::consts::TAU * y / ly).cos();
            let sample = |zs: &[f64], p: &dyn Fn(f64) -> f64| {
                let mut f = Vec::new();
                for &z in zs {
                    for j in 0..ny {
                        for i in 0..nx {
                            f.push(p(z) * horizontal(i as f64 * lx / nx as f64, j as f64 * ly / ny as f64));
                        }
                    }
                }
                f
            };
            let (u, w) = (sample(&centres, &profile), sample(&faces, &w_profile));
            let v: Vec<f64> = u.iter().map(|x| -0.5 * x).collect();
            let mut worst: f64 = 0.0;
            for k in 0..40 {
                let p = [0.013 + 0.0071 * k as f64, 0.004 + 0.0093 * k as f64, h * (0.001 + 0.0249 * k as f64)];
                let [a, b, c] = interp.velocity(&u, &v, &w, p);
                let hz = horizontal(p[0], p[1]);
                worst =
                    worst.max((a - profile(p[2]) * hz).abs() / (profile(h) * 1.3)).max((b + 0.5 * profile(p[2]) * hz).abs() / profile(h));
                worst = worst.max((c - w_profile(p[2]) * hz).abs() / (w_profile(0.6 * h) * 1.3));
            }
            worst
        };
        // Uniform in x and y: exact (the quintic in z, the wall node included).
        let flat = error(16, 0.0);
        assert!(flat < 1e-13, "{flat:e}");
        // Measured 1.9e-4 and 3.2e-6: order 5.8.
        let (e1, e2) = (error(16, 0.3), error(32, 0.3));
        assert!(e2 < 1e-5 && (e1 / e2).log2() > 5.5, "errors {e1:e}, {e2:e}");
    }
}

#[cfg(test)]
mod gradient_tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn derivative_stencils_are_exact_for_quintics() {
        let nodes: Vec<f64> = (0..=20).map(|k| 1.0 - (1.6 * (1.0 - k as f64 / 20.0)).tanh() / 1.6f64.tanh()).collect();
        let dp = |z: f64| -1.2 + 4.0 * z - 2.1 * z.powi(2) + 4.4 * z.powi(3) - 4.5 * z.powi(4);
        let p = |z: f64| 0.3 - 1.2 * z + 2.0 * z.powi(2) - 0.7 * z.powi(3) + 1.1 * z.powi(4) - 0.9 * z.powi(5);
        for z in [0.0, 0.001, 0.02, 0.31, 0.5, 0.77, 0.999, 1.0] {
            let s = stretched_derivative_stencil(z, &nodes);
            let value: f64 = (0..6).map(|k| s.weights[k] * p(nodes[s.first as usize + k])).sum();
            assert!((value - dp(z)).abs() < 1e-10, "z = {z}: {value} vs {}", dp(z));
        }
        // On the periodic grid, a node itself and a point between nodes.
        for x in [0.3, 0.37] {
            let s = periodic_derivative_stencil(x, 0.1);
            let value: f64 = (0..6).map(|k| s.weights[k] * p((s.first + k as isize) as f64 * 0.1)).sum();
            assert!((value - dp(x)).abs() < 1e-10, "x = {x}: {value} vs {}", dp(x));
        }
    }

    /// u = P(z) H(x, y), v = −u/2, w = Q(z) H with P, Q polynomials vanishing at the wall
    /// (Q at the lid too): ∂/∂z exact on a flat H, and fifth-order convergence in x and y.
    #[test]
    fn gradient_is_exact_in_z_and_fifth_order_in_x_and_y() {
        let (lx, ly, h) = (0.12, 0.06, 0.04);
        let n = 16;
        let faces: Vec<f64> = (0..=n).map(|k| h * (1.0 - (1.5 * (1.0 - k as f64 / n as f64)).tanh() / 1.5f64.tanh())).collect();
        let centres: Vec<f64> = faces.windows(2).map(|f| 0.5 * (f[0] + f[1])).collect();
        let p = |z: f64| z * (2.0 * h - z) * (1.0 + z / h + (z / h).powi(3));
        let dp = |z: f64| 2.0 * (h - z) * (1.0 + z / h + (z / h).powi(3)) + z * (2.0 * h - z) * (1.0 / h + 3.0 * z * z / h.powi(3));
        let q = |z: f64| z * (h - z) * (1.0 + 2.0 * z / h);
        let dq = |z: f64| (h - 2.0 * z) * (1.0 + 2.0 * z / h) + z * (h - z) * 2.0 / h;
        let error = |nx: usize, a: f64| {
            let ny = nx / 2;
            let interp = VelocityInterpolator::new(nx, ny, lx, ly, &centres, &faces, false);
            let (kx, ky) = (TAU / lx, TAU / ly);
            let hz = |x: f64, y: f64| 1.0 + a * (kx * x).sin() * (ky * y).cos();
            let dh = |x: f64, y: f64| [a * kx * (kx * x).cos() * (ky * y).cos(), -a * ky * (kx * x).sin() * (ky * y).sin()];
            let sample = |zs: &[f64], f: &dyn Fn(f64) -> f64| -> Vec<f64> {
                let mut out = Vec::new();
                for &z in zs {
                    for j in 0..ny {
                        for i in 0..nx {
                            out.push(f(z) * hz(i as f64 * lx / nx as f64, j as f64 * ly / ny as f64));
                        }
                    }
                }
                out
            };
            let (u, w) = (sample(&centres, &p), sample(&faces, &q));
            let v: Vec<f64> = u.iter().map(|x| -0.5 * x).collect();
            let mut worst: f64 = 0.0;
            for k in 0..40 {
                let pt = [0.013 + 0.0071 * k as f64, 0.004 + 0.0093 * k as f64, h * (0.001 + 0.0249 * k as f64)];
                let g = interp.gradient(&u, &v, &w, pt);
                let (hv, [hx, hy]) = (hz(pt[0], pt[1]), dh(pt[0], pt[1]));
                let z = pt[2];
                let exact = [
                    [p(z) * hx, p(z) * hy, dp(z) * hv],
                    [-0.5 * p(z) * hx, -0.5 * p(z) * hy, -0.5 * dp(z) * hv],
                    [q(z) * hx, q(z) * hy, dq(z) * hv],
                ];
                let scale = dp(0.0) * (1.0 + a * kx * h);
                for i in 0..3 {
                    for c in 0..3 {
                        worst = worst.max((g[i][c] - exact[i][c]).abs() / scale);
                    }
                }
            }
            worst
        };
        let flat = error(16, 0.0);
        assert!(flat < 1e-11, "{flat:e}");
        let (e1, e2, e3) = (error(16, 0.3), error(32, 0.3), error(64, 0.3));
        let (o1, o2) = ((e1 / e2).log2(), (e2 / e3).log2());
        assert!(o1 > 4.7 && o2 > 4.9 && e3 < 1e-5, "orders {o1:.2}, {o2:.2} (errors {e1:e}, {e2:e}, {e3:e})");
    }
}
