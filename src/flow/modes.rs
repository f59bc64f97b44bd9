//! The z operations of one group of Fourier modes (see `spectral::ModeSet`): a field of the
//! group is [plane][mode k] with K modes per plane, so every loop below runs over a
//! contiguous row of modes with the z coefficients fixed, and vectorises.
//!
//! One substep (PAPER.md Eqs. 1–2 with the scheme of `rk3`), per mode (k_x, k_y):
//! (I − α_k Δt ν L) u* = (I + α_k Δt ν L) u + Δt (γ_k N + ζ_k N_prev) − (γ_k + ζ_k) Δt ∇p,
//! L = D2 − k², N = −∇·(u u) + F, then the projection u ← u* − ∇φ with (D G − k²) φ = D·u*
//! and p ← p + φ/((γ_k + ζ_k) Δt) (incremental pressure, second order in Δt).

use super::grid::VerticalGrid;
use super::rk3::{ALPHA, GAMMA, ZETA};
use rustfft::num_complex::Complex64;

/// The constant vertical operators: rows (a, b, c) of D2 at the centres and on the faces,
/// and of the Poisson operator D G.
pub struct Operators {
    /// The vertical grid.
    pub grid: VerticalGrid,
    /// D2 at the centres.
    pub d2_centre: (Vec<f64>, Vec<f64>, Vec<f64>),
    /// D2 on the faces.
    pub d2_face: (Vec<f64>, Vec<f64>, Vec<f64>),
    /// The Poisson operator D G.
    pub poisson: (Vec<f64>, Vec<f64>, Vec<f64>),
    /// ν (m²/s).
    pub viscosity: f64,
}

impl Operators {
    /// The operators of `grid`.
    pub fn new(grid: VerticalGrid, viscosity: f64) -> Self {
        let n = grid.cells();
        let z = &grid.centres;
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            // (G p) on interior faces, zero on the two ends; D back to the cells.
            let down = if k > 0 { 1.0 / (z[k] - z[k - 1]) } else { 0.0 };
            let up = if k + 1 < n { 1.0 / (z[k + 1] - z[k]) } else { 0.0 };
            let w = 1.0 / grid.widths[k];
            a[k] = down * w;
            c[k] = up * w;
            b[k] = -(down + up) * w;
        }
        Operators { d2_centre: grid.second_derivative(), d2_face: grid.face_second_derivative(), poisson: (a, b, c), grid, viscosity }
    }
}

/// The wavenumbers of a group's K modes, and which one (if any) is the mean mode k = 0.
pub struct Wavenumbers {
    /// k_x of each mode (1/m).
    pub kx: Vec<f64>,
    /// k_y of each mode (1/m).
    pub ky: Vec<f64>,
    /// k² of each mode (1/m²).
    pub k2: Vec<f64>,
    /// The mean mode's place, if the group holds it.
    pub mean: Option<usize>,
}

/// A group's fields, split out of its chunk: u, v, p, N_u, N_v per cell plane, w, N_w per
/// face plane.
pub struct GroupFields<'a> {
    /// u per cell plane.
    pub u: &'a mut [Complex64],
    /// v per cell plane.
    pub v: &'a mut [Complex64],
    /// p per cell plane.
    pub p: &'a mut [Complex64],
    /// N_u per cell plane.
    pub nu: &'a mut [Complex64],
    /// N_v per cell plane.
    pub nv: &'a mut [Complex64],
    /// w per face plane.
    pub w: &'a mut [Complex64],
    /// N_w per face plane.
    pub nw: &'a mut [Complex64],
}

/// Offsets of the fields in a group's state chunk, and the chunk size, for K modes per plane.
pub fn state_offsets(nz: usize, k: usize) -> ([usize; 7], usize) {
    let cells = nz * k;
    let faces = (nz + 1) * k;
    ([0, cells, 2 * cells, 3 * cells, 4 * cells, 5 * cells, 5 * cells + faces], 5 * cells + 2 * faces)
}

/// Offsets of uu, uv, vv, ww (cells) and uw, vw (faces) in a group's product chunk.
pub fn product_offsets(nz: usize, k: usize) -> ([usize; 6], usize) {
    let cells = nz * k;
    let faces = (nz + 1) * k;
    ([0, cells, 2 * cells, 3 * cells, 4 * cells, 4 * cells + faces], 4 * cells + 2 * faces)
}

/// uu, uv, vv, ww (cells) and uw, vw (faces) of a group's product chunk, for `nz` cells and `k`
/// modes.
pub fn product_fields(chunk: &[Complex64], nz: usize, k: usize) -> [&[Complex64]; 6] {
    let (offsets, _) = product_offsets(nz, k);
    std::array::from_fn(|i| &chunk[offsets[i]..offsets[i] + if i < 4 { nz * k } else { (nz + 1) * k }])
}

/// The fields of a group's chunk, for `nz` cells and `k` modes.
pub fn split_fields(chunk: &mut [Complex64], nz: usize, k: usize) -> GroupFields<'_> {
    let cells = nz * k;
    let faces = (nz + 1) * k;
    let (u, r) = chunk.split_at_mut(cells);
    let (v, r) = r.split_at_mut(cells);
    let (p, r) = r.split_at_mut(cells);
    let (nu, r) = r.split_at_mut(cells);
    let (nv, r) = r.split_at_mut(cells);
    let (w, nw) = r.split_at_mut(faces);
    GroupFields { u, v, p, nu, nv, w, nw: &mut nw[..faces] }
}

/// Work arrays of one group, allocated once.
pub struct GroupScratch {
    /// Thomas factors: 1/pivot and the eliminated upper coefficient, per plane and mode.
    pivot: Vec<f64>,
    upper: Vec<f64>,
    /// The Poisson factors, which do not depend on Δt (computed once).
    poisson_pivot: Vec<f64>,
    poisson_upper: Vec<f64>,
    /// The old values of the plane below, while a field is overwritten plane by plane.
    below: Vec<Complex64>,
    current: Vec<Complex64>,
    phi: Vec<Complex64>,
    /// The largest squared divergence the last projection left.
    pub max_divergence_squared: f64,
}

impl GroupScratch {
    /// Scratch for one group.
    pub fn new(ops: &Operators, waves: &Wavenumbers) -> Self {
        let (nz, k) = (ops.grid.cells(), waves.k2.len());
        let mut s = GroupScratch {
            pivot: vec![0.0; (nz + 1) * k],
            upper: vec![0.0; (nz + 1) * k],
            poisson_pivot: vec![0.0; nz * k],
            poisson_upper: vec![0.0; nz * k],
            below: vec![Complex64::new(0.0, 0.0); k],
            current: vec![Complex64::new(0.0, 0.0); k],
            phi: vec![Complex64::new(0.0, 0.0); nz * k],
            max_divergence_squared: 0.0,
        };
        poisson(ops).factor(&waves.k2, &mut s.poisson_pivot, &mut s.poisson_upper);
        let (a, b, c) = &ops.poisson;
        if let Some(m) = waves.mean {
            // The k = 0 operator is singular (φ up to a constant): φ_0 = 0 replaces its
            // first equation, which the others imply.
            s.poisson_pivot[m] = 1.0;
            s.poisson_upper[m] = 0.0;
            for z in 1..nz {
                let i = z * k + m;
                s.poisson_pivot[i] = 1.0 / (b[z] - a[z] * s.poisson_upper[i - k]);
                s.poisson_upper[i] = if z + 1 < nz { c[z] * s.poisson_pivot[i] } else { 0.0 };
            }
        }
        s
    }
}

/// K tridiagonal systems with rows (σ a_z, δ + σ b_z + κ k²_m, σ c_z), z = 0 … n − 1: the
/// Helmholtz operator I − αL (σ = −α, δ = 1, κ = α) or the Poisson operator (1, 0, −1).
struct Banded<'a> {
    a: &'a [f64],
    b: &'a [f64],
    c: &'a [f64],
    sigma: f64,
    delta: f64,
    kappa: f64,
}

impl Banded<'_> {
    /// Thomas elimination: `pivot` gets 1/pivot and `upper` the eliminated c, per plane and mode.
    fn factor(&self, k2: &[f64], pivot: &mut [f64], upper: &mut [f64]) {
        let (n, k) = (self.b.len(), k2.len());
        for z in 0..n {
            let row_p = &mut pivot[z * k..(z + 1) * k];
            let diagonal = self.delta + self.sigma * self.b[z];
            let cz = if z + 1 < n { self.sigma * self.c[z] } else { 0.0 };
            if z == 0 {
                for m in 0..k {
                    row_p[m] = 1.0 / (diagonal + self.kappa * k2[m]);
                    upper[m] = cz * row_p[m];
                }
            } else {
                let az = self.sigma * self.a[z];
                let (previous, row_u) = upper[(z - 1) * k..(z + 1) * k].split_at_mut(k);
                for m in 0..k {
                    row_p[m] = 1.0 / (diagonal + self.kappa * k2[m] - az * previous[m]);
                    row_u[m] = cz * row_p[m];
                }
            }
        }
    }

    /// Solve the factored systems for `rhs` ([plane][mode], n planes) in place.
    fn substitute(&self, pivot: &[f64], upper: &[f64], rhs: &mut [Complex64], k: usize) {
        let n = self.b.len();
        for m in 0..k {
            rhs[m] *= pivot[m];
        }
        for z in 1..n {
            let az = self.sigma * self.a[z];
            let (previous, row) = rhs[(z - 1) * k..(z + 1) * k].split_at_mut(k);
            let p = &pivot[z * k..(z + 1) * k];
            for m in 0..k {
                row[m] = (row[m] - previous[m] * az) * p[m];
            }
        }
        for z in (0..n.saturating_sub(1)).rev() {
            let (row, next) = rhs[z * k..(z + 2) * k].split_at_mut(k);
            let u = &upper[z * k..(z + 1) * k];
            for m in 0..k {
                row[m] -= next[m] * u[m];
            }
        }
    }
}

/// The k = 0 mode's response to a unit mean gradient, with its buffers (one per solver, so a
/// step allocates nothing).
#[derive(Clone, Debug)]
pub struct MeanGradientResponse {
    pivot: Vec<f64>,
    upper: Vec<f64>,
    /// r_z, the mean u that a unit mean gradient adds in the substep (m/s per m/s²), by cell.
    pub response: Vec<Complex64>,
}

impl MeanGradientResponse {
    /// Buffers for `nz` cells.
    pub fn new(nz: usize) -> Self {
        MeanGradientResponse { pivot: vec![0.0; nz], upper: vec![0.0; nz], response: vec![Complex64::new(0.0, 0.0); nz] }
    }

    /// The mean streamwise velocity that a mean pressure gradient G = 1 adds over substep `k`
    /// of a step `dt`: the k = 0 mode's implicit system (I − αL) r = Δt (γ_k + ζ_k), with the
    /// walls' conditions in L, as `advance_group` solves it for a constant gradient. The
    /// response is linear, so the gradient that holds a bulk velocity is found after the
    /// substep and added as G r: the forcing acts inside the implicit step, the wall keeps its
    /// condition and the steady state does not depend on Δt.
    pub fn solve(&mut self, ops: &Operators, k: usize, dt: f64) -> &[Complex64] {
        let alpha = ALPHA[k] * dt * ops.viscosity;
        let (a, b, c) = &ops.d2_centre;
        let helmholtz = Banded { a, b, c, sigma: -alpha, delta: 1.0, kappa: alpha };
        helmholtz.factor(&[0.0], &mut self.pivot, &mut self.upper);
        self.response.fill(Complex64::new(dt * (GAMMA[k] + ZETA[k]), 0.0));
        helmholtz.substitute(&self.pivot, &self.upper, &mut self.response, 1);
        &self.response
    }
}

fn poisson(ops: &Operators) -> Banded<'_> {
    let (a, b, c) = &ops.poisson;
    Banded { a, b, c, sigma: 1.0, delta: 0.0, kappa: -1.0 }
}

/// Where a substep's advection N = −∇·(u u) comes from.
#[derive(Clone, Copy)]
pub enum Advection<'a> {
    /// uu, uv, vv, ww (cells) and uw, vw (faces) of the group: N is formed from them here
    /// (`advection_from_products`).
    Products([&'a [Complex64]; 6]),
    /// N_u, N_v (cells) and N_w (faces) of the group, formed from its products by the ranks
    /// that own the planes (`flow::split`), with the same arithmetic.
    Terms([&'a [Complex64]; 3]),
}

/// N of one mode from its products, the advection of PAPER.md Eq. 1 in divergence form
/// (`flow::solver`): −i (k_x p_x + k_y p_y) − (p_z,above −
/// p_z,below)/Δz, with (p_x, p_y, p_z) = (uu, uv, uw) for N_u and (uv, vv, vw) for N_v at a
/// centre (uw, vw on the faces above and below it, Δz its width), and (uw, vw, ww) for N_w on a
/// face (ww at the centres above and below it, Δz their spacing).
#[inline(always)]
fn advection(along_x: Complex64, along_y: Complex64, above: Complex64, below: Complex64, kx: f64, ky: f64, inverse_dz: f64) -> Complex64 {
    -(Complex64::i() * (along_x * kx + along_y * ky)) - (above - below) * inverse_dz
}

/// N of field `f` (0: u, 1: v at centre plane z; 2: w on face z) of mode m of a group, from its
/// products (`Advection::Products`); `row` = z K, `inverse_dz` the plane's 1/Δz.
#[inline(always)]
pub fn advection_from_products(p: &[&[Complex64]; 6], waves: &Wavenumbers, f: usize, row: usize, m: usize, inverse_dz: f64) -> Complex64 {
    let [uu, uv, vv, ww, uw, vw] = p;
    let (kx, ky, k) = (waves.kx[m], waves.ky[m], waves.k2.len());
    match f {
        0 => advection(uu[row + m], uv[row + m], uw[row + k + m], uw[row + m], kx, ky, inverse_dz),
        1 => advection(uv[row + m], vv[row + m], vw[row + k + m], vw[row + m], kx, ky, inverse_dz),
        _ => advection(uw[row + m], vw[row + m], ww[row + m], ww[row - k + m], kx, ky, inverse_dz),
    }
}

/// The explicit terms and their constant parts for one substep.
pub struct Substep<'a> {
    /// The substep (0, 1, 2).
    pub k: usize,
    /// The whole step's Δt (s).
    pub dt: f64,
    /// The group's advection, or what it is formed from.
    pub advection: Advection<'a>,
    /// f_x, f_y (cells), f_z (faces) of this group, if a body force is held.
    pub body: Option<[&'a [Complex64]; 3]>,
    /// The mean pressure gradient (times n_x n_y) added to the k = 0 mode's N_u.
    pub mean_forcing: f64,
}

impl Substep<'_> {
    /// (α_k Δt ν, γ_k Δt, ζ_k Δt, (γ_k + ζ_k) Δt) of this substep (`rk3`).
    fn coefficients(&self, viscosity: f64) -> (f64, f64, f64, f64) {
        (ALPHA[self.k] * self.dt * viscosity, GAMMA[self.k] * self.dt, ZETA[self.k] * self.dt, self.dt * (GAMMA[self.k] + ZETA[self.k]))
    }
}

/// The predictor's right-hand side of u (F = 0) or v (F = 1) at the centres, in place, plane by
/// plane, keeping the old plane below for the Laplacian; N of each mode into `previous`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn predict_centres<const F: usize>(
    ops: &Operators,
    waves: &Wavenumbers,
    s: &Substep,
    field: &mut [Complex64],
    previous: &mut [Complex64],
    p: &[Complex64],
    scratch: &mut GroupScratch,
    advection: &impl Fn(usize, usize, usize, f64) -> Complex64,
) {
    let (nz, k, i, zero) = (ops.grid.cells(), waves.k2.len(), Complex64::i(), Complex64::new(0.0, 0.0));
    let (alpha, gamma, zeta, span) = s.coefficients(ops.viscosity);
    let (a, b, c) = &ops.d2_centre;
    let wave = if F == 0 { &waves.kx } else { &waves.ky };
    scratch.below.fill(zero);
    for z in 0..nz {
        let row = z * k;
        scratch.current.copy_from_slice(&field[row..row + k]);
        let inverse_dz = 1.0 / ops.grid.widths[z];
        for m in 0..k {
            let old = field[row + m];
            let above = if z + 1 < nz { field[row + k + m] } else { zero };
            let lap = old * (b[z] - waves.k2[m]) + scratch.below[m] * a[z] + above * c[z];
            let mut explicit = advection(F, row, m, inverse_dz);
            if let Some(body) = &s.body {
                explicit += body[F][row + m];
            }
            field[row + m] = old + lap * alpha + explicit * gamma + previous[row + m] * zeta - i * wave[m] * p[row + m] * span;
            previous[row + m] = explicit;
        }
        std::mem::swap(&mut scratch.below, &mut scratch.current);
    }
}

/// Substep `s.k` of every mode of a group: predictor, projection, pressure update; the
/// largest |∇·u|² after the projection when `measure` is set.
pub fn advance_group(ops: &Operators, waves: &Wavenumbers, f: GroupFields, s: &Substep, scratch: &mut GroupScratch, measure: bool) {
    // One body per source of N, so that neither pays a branch per mode.
    match s.advection {
        Advection::Products(p) => advance_with(ops, waves, f, s, scratch, measure, |f, row, m, inverse_dz| {
            advection_from_products(&p, waves, f, row, m, inverse_dz)
        }),
        Advection::Terms(t) => advance_with(ops, waves, f, s, scratch, measure, |f, row, m, _| t[f][row + m]),
    }
}

#[inline(always)]
fn advance_with(
    ops: &Operators,
    waves: &Wavenumbers,
    f: GroupFields,
    s: &Substep,
    scratch: &mut GroupScratch,
    measure: bool,
    advection: impl Fn(usize, usize, usize, f64) -> Complex64,
) {
    let nz = ops.grid.cells();
    let k = waves.k2.len();
    let (alpha, gamma, zeta, span) = s.coefficients(ops.viscosity);
    let zc = &ops.grid.centres;
    let zero = Complex64::new(0.0, 0.0);

    predict_centres::<0>(ops, waves, s, f.u, f.nu, f.p, scratch, &advection);
    predict_centres::<1>(ops, waves, s, f.v, f.nv, f.p, scratch, &advection);
    let (a, b, c) = &ops.d2_centre;
    if let Some(m) = waves.mean {
        // The constant mean gradient is in both explicit terms (γ N + ζ N_prev); N_prev is
        // stored without it.
        for z in 0..nz {
            f.u[z * k + m] += s.mean_forcing * (gamma + zeta);
        }
    }
    let helmholtz = Banded { a, b, c, sigma: -alpha, delta: 1.0, kappa: alpha };
    let (pivot, upper) = (&mut scratch.pivot[..nz * k], &mut scratch.upper[..nz * k]);
    helmholtz.factor(&waves.k2, pivot, upper);
    helmholtz.substitute(pivot, upper, f.u, k);
    helmholtz.substitute(pivot, upper, f.v, k);

    // w on the interior faces 1 … n − 1.
    let (a, b, c) = &ops.d2_face;
    scratch.below.fill(zero);
    for j in 1..nz {
        let row = j * k;
        scratch.current.copy_from_slice(&f.w[row..row + k]);
        let inverse_spacing = 1.0 / (zc[j] - zc[j - 1]);
        for m in 0..k {
            let old = f.w[row + m];
            let lap = old * (b[j] - waves.k2[m]) + scratch.below[m] * a[j] + f.w[row + k + m] * c[j];
            let mut explicit = advection(2, row, m, inverse_spacing);
            if let Some(body) = &s.body {
                explicit += body[2][row + m];
            }
            f.w[row + m] =
                old + lap * alpha + explicit * gamma + f.nw[row + m] * zeta - (f.p[row + m] - f.p[row - k + m]) * (span * inverse_spacing);
            f.nw[row + m] = explicit;
        }
        std::mem::swap(&mut scratch.below, &mut scratch.current);
    }
    if nz > 1 {
        let rows = nz - 1;
        let helmholtz = Banded { a: &a[1..nz], b: &b[1..nz], c: &c[1..nz], sigma: -alpha, delta: 1.0, kappa: alpha };
        let (pivot, upper) = (&mut scratch.pivot[..rows * k], &mut scratch.upper[..rows * k]);
        helmholtz.factor(&waves.k2, pivot, upper);
        helmholtz.substitute(pivot, upper, &mut f.w[k..nz * k], k);
    }

    project(ops, waves, f.u, f.v, f.w, scratch);
    for (p, phi) in f.p.iter_mut().zip(&scratch.phi) {
        *p += phi / span;
    }
    if measure {
        scratch.max_divergence_squared = max_divergence_squared(ops, waves, f.u, f.v, f.w);
    }
}

/// u ← u − ∇φ with (D G − k²) φ = D·u; φ is left in the scratch.
pub fn project(
    ops: &Operators,
    waves: &Wavenumbers,
    u: &mut [Complex64],
    v: &mut [Complex64],
    w: &mut [Complex64],
    scratch: &mut GroupScratch,
) {
    let nz = ops.grid.cells();
    let k = waves.k2.len();
    let i = Complex64::i();
    let zc = &ops.grid.centres;
    for (z, dz) in ops.grid.widths.iter().enumerate() {
        let row = z * k;
        let inverse_dz = 1.0 / dz;
        for m in 0..k {
            scratch.phi[row + m] = i * (u[row + m] * waves.kx[m] + v[row + m] * waves.ky[m]) + (w[row + k + m] - w[row + m]) * inverse_dz;
        }
    }
    if let Some(m) = waves.mean {
        scratch.phi[m] = Complex64::new(0.0, 0.0);
    }
    poisson(ops).substitute(&scratch.poisson_pivot, &scratch.poisson_upper, &mut scratch.phi, k);
    let phi = &scratch.phi;
    for z in 0..nz {
        let row = z * k;
        for m in 0..k {
            u[row + m] -= i * waves.kx[m] * phi[row + m];
            v[row + m] -= i * waves.ky[m] * phi[row + m];
        }
    }
    for j in 1..nz {
        let row = j * k;
        let inverse_spacing = 1.0 / (zc[j] - zc[j - 1]);
        for m in 0..k {
            w[row + m] -= (phi[row + m] - phi[row - k + m]) * inverse_spacing;
        }
    }
}

/// max |i k_x u + i k_y v + (w_{z+1} − w_z)/Δz_z|² over the group.
pub fn max_divergence_squared(ops: &Operators, waves: &Wavenumbers, u: &[Complex64], v: &[Complex64], w: &[Complex64]) -> f64 {
    let nz = ops.grid.cells();
    let k = waves.k2.len();
    let i = Complex64::i();
    let mut largest: f64 = 0.0;
    for z in 0..nz {
        let row = z * k;
        let inverse_dz = 1.0 / ops.grid.widths[z];
        for m in 0..k {
            let d = i * (u[row + m] * waves.kx[m] + v[row + m] * waves.ky[m]) + (w[row + k + m] - w[row + m]) * inverse_dz;
            largest = largest.max(d.norm_sqr());
        }
    }
    largest
}
