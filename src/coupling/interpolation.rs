//! Sixth-order Lagrange interpolation of a grid field at a point (PAPER.md: the fluid
//! velocity at each grain centre): six nodes per direction, periodic and uniform in x and y,
//! on the stretched nodes in z with the stencil shifted to one side near the wall and the top
//! so that it never leaves the grid. Exact for polynomials of degree ≤ 5 along each direction.

/// The six weights and first node of a stencil along one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    /// Index of the first node (for a periodic direction, before wrapping).
    pub first: isize,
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

/// The stencil at `x` on the periodic uniform grid x_i = i h (i ∈ ℤ, wrapped by the caller):
/// nodes i₀ − 2 … i₀ + 3 with i₀ = ⌊x/h⌋, so the point lies in the middle interval.
pub fn periodic_stencil(x: f64, spacing: f64) -> Stencil {
    let s = x / spacing;
    let i0 = s.floor();
    let xi = s - i0;
    let nodes = [-2.0, -1.0, 0.0, 1.0, 2.0, 3.0];
    Stencil { first: i0 as isize - 2, weights: lagrange(&nodes, xi) }
}

/// The stencil at `z` on the increasing nodes `nodes` (at least six): the six consecutive
/// nodes centred on the interval holding z, shifted inwards near the ends (one-sided there).
pub fn stretched_stencil(z: f64, nodes: &[f64]) -> Stencil {
    let n = nodes.len();
    let interval = nodes.partition_point(|&node| node <= z).saturating_sub(1);
    let first = interval.saturating_sub(2).min(n - 6);
    let local: [f64; 6] = std::array::from_fn(|k| nodes[first + k]);
    Stencil { first: first as isize, weights: lagrange(&local, z) }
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
        let sz = stretched_stencil(point[2], &self.centre_nodes);
        let mut uv = [0.0, 0.0];
        for c in 0..6 {
            let node = sz.first as usize + c;
            // The wall nodes carry zero velocity.
            if (self.wall_below && node == 0) || node > cells - 1 + usize::from(self.wall_below) {
                continue;
            }
            let k = node - usize::from(self.wall_below);
            uv[0] += sz.weights[c] * horizontal(u, k);
            uv[1] += sz.weights[c] * horizontal(v, k);
        }
        let sf = stretched_stencil(point[2], &self.faces);
        let w_value = (0..6).map(|c| sf.weights[c] * horizontal(w, sf.first as usize + c)).sum();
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
