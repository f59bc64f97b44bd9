//! The grains' feedback on the fluid (PAPER.md Eq. 3): the reaction of each grain's drag,
//! spread over the grid nodes around the grain with trilinear weights and divided by the
//! volume that each node stands for, on the staggered grid (u, v at cell centres, w on the
//! faces). The weights of a grain sum to one, so Σ_nodes F ΔV = −Σ_grains f exactly.

/// Nodes and weights along one direction: two nodes, their weights summing to one.
type Pair = ([usize; 2], [f64; 2]);

/// Periodic uniform nodes x_i = i h, i = 0 … n − 1.
fn periodic_pair(x: f64, spacing: f64, n: usize) -> Pair {
    let s = x / spacing;
    let i0 = s.floor();
    let t = s - i0;
    let i0 = (i0 as isize).rem_euclid(n as isize) as usize;
    ([i0, (i0 + 1) % n], [1.0 - t, t])
}

/// Increasing nodes; beyond the first or last node all the weight goes to it.
fn bounded_pair(z: f64, nodes: &[f64]) -> Pair {
    let n = nodes.len();
    if z <= nodes[0] {
        return ([0, 0], [1.0, 0.0]);
    }
    if z >= nodes[n - 1] {
        return ([n - 1, n - 1], [1.0, 0.0]);
    }
    let k = nodes.partition_point(|&node| node <= z) - 1;
    let t = (z - nodes[k]) / (nodes[k + 1] - nodes[k]);
    ([k, k + 1], [1.0 - t, t])
}

/// The grid a feedback field lives on, with the volume of each node's cell.
pub struct FeedbackGrid {
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    dx: f64,
    dy: f64,
    centres: Vec<f64>,
    /// Interior faces 1 … n − 1 (w is fixed at zero on the two end faces).
    interior_faces: Vec<f64>,
    /// Δz of each cell, and the spacing of the centres around each interior face.
    cell_heights: Vec<f64>,
    face_heights: Vec<f64>,
}

impl FeedbackGrid {
    /// The grid of the flow's cells (`centres`) and faces in z on an nx × ny × lx × ly box.
    pub fn new(nx: usize, ny: usize, lx: f64, ly: f64, centres: &[f64], faces: &[f64]) -> Self {
        let n = centres.len();
        FeedbackGrid {
            nx,
            ny,
            dx: lx / nx as f64,
            dy: ly / ny as f64,
            centres: centres.to_vec(),
            interior_faces: faces[1..n].to_vec(),
            cell_heights: faces.windows(2).map(|f| f[1] - f[0]).collect(),
            face_heights: centres.windows(2).map(|c| c[1] - c[0]).collect(),
        }
    }

    /// Add −f (the reaction on the fluid of a force f on a grain at `point`) times `scale`,
    /// per unit volume, into f_x, f_y (cells, [z][y][x]) and f_z (all n + 1 faces; the end
    /// faces receive nothing).
    pub fn deposit(&self, point: [f64; 3], force: [f64; 3], scale: f64, fx: &mut [f64], fy: &mut [f64], fz: &mut [f64]) {
        let (xs, ys) = (periodic_pair(point[0], self.dx, self.nx), periodic_pair(point[1], self.dy, self.ny));
        let plane = self.nx * self.ny;
        let area = self.dx * self.dy;
        let (zs, zf) = (bounded_pair(point[2], &self.centres), bounded_pair(point[2], &self.interior_faces));
        for b in 0..2 {
            for a in 0..2 {
                let column = ys.0[b] * self.nx + xs.0[a];
                let w_xy = xs.1[a] * ys.1[b] * scale;
                for c in 0..2 {
                    let k = zs.0[c];
                    let w = w_xy * zs.1[c] / (area * self.cell_heights[k]);
                    fx[k * plane + column] -= w * force[0];
                    fy[k * plane + column] -= w * force[1];
                    let j = zf.0[c];
                    let w = w_xy * zf.1[c] / (area * self.face_heights[j]);
                    fz[(j + 1) * plane + column] -= w * force[2];
                }
            }
        }
    }

    /// Σ F ΔV over the nodes of a deposited field: the total it stands for.
    pub fn total(&self, fx: &[f64], fy: &[f64], fz: &[f64]) -> [f64; 3] {
        let plane = self.nx * self.ny;
        let area = self.dx * self.dy;
        let mut t = [0.0; 3];
        for (k, h) in self.cell_heights.iter().enumerate() {
            t[0] += fx[k * plane..(k + 1) * plane].iter().sum::<f64>() * area * h;
            t[1] += fy[k * plane..(k + 1) * plane].iter().sum::<f64>() * area * h;
        }
        for (j, h) in self.face_heights.iter().enumerate() {
            t[2] += fz[(j + 1) * plane..(j + 2) * plane].iter().sum::<f64>() * area * h;
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Forces deposited anywhere (across the periodic seam, below the first centre, next to
    /// the lid) sum back to minus themselves; a grain on a node gives all to that node.
    #[test]
    fn deposits_conserve_the_total_force() {
        let faces: Vec<f64> = (0..=10).map(|k| 0.02 * (1.0 - (1.5 * (1.0 - k as f64 / 10.0)).tanh() / 1.5f64.tanh())).collect();
        let centres: Vec<f64> = faces.windows(2).map(|f| 0.5 * (f[0] + f[1])).collect();
        let grid = FeedbackGrid::new(8, 6, 0.012, 0.009, &centres, &faces);
        let (mut fx, mut fy, mut fz) = (vec![0.0; 10 * 48], vec![0.0; 10 * 48], vec![0.0; 11 * 48]);
        let points = [[0.0119, 0.0001, 0.0003], [0.006, 0.0045, 0.01], [0.0, 0.0, 0.0199], [0.0031, 0.0088, 0.0071]];
        let mut expected = [0.0; 3];
        for (k, p) in points.iter().enumerate() {
            let f = [1.0 + k as f64, -0.5 * k as f64, 0.25];
            grid.deposit(*p, f, 1.0, &mut fx, &mut fy, &mut fz);
            (0..3).for_each(|i| expected[i] -= f[i]);
        }
        let total = grid.total(&fx, &fy, &fz);
        for i in 0..3 {
            assert!((total[i] - expected[i]).abs() < 1e-12 * expected[i].abs().max(1.0), "{total:?} vs {expected:?}");
        }
        let (mut gx, mut gy, mut gz) = (vec![0.0; 10 * 48], vec![0.0; 10 * 48], vec![0.0; 11 * 48]);
        grid.deposit([0.0015 * 2.0, 0.0015, centres[4]], [1.0, 0.0, 0.0], 1.0, &mut gx, &mut gy, &mut gz);
        let node = 4 * 48 + 8 + 2;
        assert!((gx[node] + 1.0 / (0.0015 * 0.0015 * (faces[5] - faces[4]))).abs() < 1e-6 * gx[node].abs());
        assert_eq!(gx.iter().filter(|v| v.abs() > 1e-9 * gx[node].abs()).count(), 1);
        // A w node (face 4 of the stretched grid) stands for the volume between the centres
        // around it, Δx Δy (z_c4 − z_c3), the control volume of the solver's w equation.
        let (mut hx, mut hy, mut hz) = (vec![0.0; 10 * 48], vec![0.0; 10 * 48], vec![0.0; 11 * 48]);
        grid.deposit([0.0015 * 2.0, 0.0015, faces[4]], [0.0, 0.0, 1.0], 1.0, &mut hx, &mut hy, &mut hz);
        let face = 4 * 48 + 8 + 2;
        let volume = 0.0015 * 0.0015 * (centres[4] - centres[3]);
        assert!((hz[face] + 1.0 / volume).abs() < 1e-9 * hz[face].abs(), "{} vs {}", hz[face], -1.0 / volume);
        let (below, above, dual) = (faces[4] - faces[3], faces[5] - faces[4], centres[4] - centres[3]);
        assert!((dual / below - 1.0).abs() > 0.05 && (dual / above - 1.0).abs() > 0.05, "the check needs a stretched grid");
        assert_eq!(hz.iter().filter(|v| v.abs() > 1e-9 * hz[face].abs()).count(), 1);
    }
}
