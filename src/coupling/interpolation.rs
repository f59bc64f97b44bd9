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
