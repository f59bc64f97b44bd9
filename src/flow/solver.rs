//! The carrier-phase solver (PAPER.md Eqs. 1–2; issue 3): incompressible Navier–Stokes in a
//! channel periodic in x and y, pseudospectral in x–y with the 2/3 rule, second-order finite
//! differences on the stretched staggered grid in z, the RK3–Crank–Nicolson scheme of `rk3`
//! with the viscous terms implicit (the horizontal −k² exactly, z by the tridiagonal
//! operator), and an incremental pressure projection per mode at every substep.
//!
//! State is spectral and mode-major: for each kept mode (`ModeSet`) one record of contiguous
//! columns u, v, p, the last explicit terms N_u, N_v (per cell) and w, N_w (per face). The
//! transforms gather and scatter those columns, so every z operation (Helmholtz, Poisson)
//! runs on contiguous memory, one k_x column of modes per task.
//!
//! Advection is in divergence form, N = −∇·(u u), with the products formed in physical space:
//! uu, uv, vv and w² at cell centres (w averaged from the faces), uw and vw on the faces (u, v
//! interpolated linearly in z). Nine horizontal transforms per substep: u, v, w back; six
//! products forward.

use super::grid::{Top, VerticalGrid};
use super::projection::{divergence_columns, project_columns, ProjectionScratch};
use super::rk3::{ALPHA, GAMMA, ZETA};
use super::spectral::{HorizontalTransform, ModeSet};
use super::startup::MeanFlow;
use super::tridiagonal;
use rayon::prelude::*;
use rustfft::num_complex::Complex64;

/// The streamwise drive of the flow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Forcing {
    /// A constant pressure gradient −(1/ρ) ∂p/∂x = G (m/s²).
    PressureGradient(f64),
    /// The gradient adjusted at every substep so that the bulk velocity stays at U (m/s).
    BulkVelocity(f64),
}

/// The box and the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelGeometry {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    pub lx: f64,
    pub ly: f64,
    pub height: f64,
    /// γ of the tanh stretching in z (0: uniform).
    pub stretching: f64,
    pub top: Top,
}

/// How each step's Δt is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepRule {
    Fixed(f64),
    /// Δt = target / (advection rate of the state at the start of the step), at most `max`.
    Cfl {
        target: f64,
        max: f64,
    },
}

/// The RK3 scheme is stable for advection while Δt |λ| ≤ √3 (the imaginary-axis limit of the
/// third-order Runge–Kutta stability region).
pub const CFL_LIMIT: f64 = 1.732_050_807_568_877;

/// Why the flow stopped: the step, the time, where and the numbers.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("flow step {step} (t = {time:.6e} s): {what}")]
pub struct FlowFailure {
    pub step: u64,
    pub time: f64,
    pub what: String,
}

/// Offsets of the columns in one mode's state record.
#[derive(Clone, Copy, Debug)]
struct StateLayout {
    nz: usize,
}

impl StateLayout {
    const U: usize = 0;
    fn v(self) -> usize {
        self.nz
    }
    fn w(self) -> usize {
        5 * self.nz
    }
    fn stride(self) -> usize {
        7 * self.nz + 2
    }
    /// Products record: uu, uv, vv, ww per cell, uw, vw per face.
    fn product_offset(self, k: usize) -> usize {
        if k < 4 {
            k * self.nz
        } else {
            4 * self.nz + (k - 4) * (self.nz + 1)
        }
    }
    fn product_stride(self) -> usize {
        6 * self.nz + 2
    }
    /// Body-force record: f_x, f_y per cell, f_z per face.
    fn body_stride(self) -> usize {
        3 * self.nz + 1
    }
}

/// The columns of one mode, split out of its record.
struct ModeColumns<'a> {
    u: &'a mut [Complex64],
    v: &'a mut [Complex64],
    p: &'a mut [Complex64],
    nu: &'a mut [Complex64],
    nv: &'a mut [Complex64],
    w: &'a mut [Complex64],
    nw: &'a mut [Complex64],
}

fn split_record(record: &mut [Complex64], nz: usize) -> ModeColumns<'_> {
    let (u, r) = record.split_at_mut(nz);
    let (v, r) = r.split_at_mut(nz);
    let (p, r) = r.split_at_mut(nz);
    let (nu, r) = r.split_at_mut(nz);
    let (nv, r) = r.split_at_mut(nz);
    let (w, nw) = r.split_at_mut(nz + 1);
    ModeColumns { u, v, p, nu, nv, w, nw }
}

/// Work arrays of one task (one k_x column of modes), allocated once.
struct ModeScratch {
    explicit_u: Vec<Complex64>,
    explicit_v: Vec<Complex64>,
    explicit_w: Vec<Complex64>,
    rhs: Vec<Complex64>,
    lower: Vec<f64>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
    thomas: Vec<f64>,
    divergence: Vec<Complex64>,
    projection: ProjectionScratch,
    max_divergence: f64,
}

impl ModeScratch {
    fn new(nz: usize) -> Self {
        let c = Complex64::new(0.0, 0.0);
        ModeScratch {
            explicit_u: vec![c; nz],
            explicit_v: vec![c; nz],
            explicit_w: vec![c; nz + 1],
            rhs: vec![c; nz + 1],
            lower: vec![0.0; nz + 1],
            diagonal: vec![0.0; nz + 1],
            upper: vec![0.0; nz + 1],
            thomas: vec![0.0; nz + 1],
            divergence: vec![c; nz],
            projection: ProjectionScratch::new(nz),
            max_divergence: 0.0,
        }
    }
}

/// Physical-space fields of one substep, [plane][y][x].
struct Physical {
    u: Vec<f64>,
    v: Vec<f64>,
    /// w on all n + 1 faces; the two ends stay zero.
    w: Vec<f64>,
    /// uu, uv, vv, ww at the n centres.
    centre_products: [Vec<f64>; 4],
    /// uw, vw on the n − 1 interior faces.
    face_products: [Vec<f64>; 2],
}

/// Per-plane results of the physical pass, reduced in plane order so that they do not depend
/// on the thread count.
#[derive(Clone, Copy, Debug, Default)]
struct PlaneStats {
    rate: f64,
    first_bad: Option<(usize, f64)>,
}

/// The vertical operators shared by every mode.
struct Operators {
    grid: VerticalGrid,
    d2_centre: (Vec<f64>, Vec<f64>, Vec<f64>),
    d2_face: (Vec<f64>, Vec<f64>, Vec<f64>),
    viscosity: f64,
}

pub struct ChannelFlow {
    pub geometry: ChannelGeometry,
    pub viscosity: f64,
    pub forcing: Forcing,
    pub transform: HorizontalTransform,
    pub modes: ModeSet,
    operators: Operators,
    layout: StateLayout,
    state: Vec<Complex64>,
    products: Vec<Complex64>,
    body_force: Option<Vec<Complex64>>,
    physical: Physical,
    plane_stats: Vec<PlaneStats>,
    staging: Vec<Complex64>,
    scratch: Vec<ModeScratch>,
    bulk_weights: Vec<f64>,
    /// The mean pressure gradient of the last substep (m/s²).
    pub pressure_gradient: f64,
    /// max(|u| k_x,max + |v| k_y,max + |w|/Δz) of the state at the start of the last step (1/s).
    pub advection_rate: f64,
    pub time: f64,
    pub step: u64,
    pub last_dt: f64,
}

fn zero() -> Complex64 {
    Complex64::new(0.0, 0.0)
}

impl ChannelFlow {
    /// A fluid at rest on the given grid.
    pub fn new(geometry: ChannelGeometry, viscosity: f64, forcing: Forcing) -> Self {
        let ChannelGeometry { nx, ny, nz, lx, ly, height, stretching, top } = geometry;
        let grid = VerticalGrid::stretched(nz, height, stretching, top);
        let transform = HorizontalTransform::new(nx, ny, nz + 1, lx, ly);
        let modes = transform.modes();
        let layout = StateLayout { nz };
        let plane = nx * ny;
        let bulk_weights = grid.bulk_weights();
        let operators = Operators { d2_centre: grid.second_derivative(), d2_face: grid.face_second_derivative(), grid, viscosity };
        ChannelFlow {
            geometry,
            viscosity,
            forcing,
            state: vec![zero(); modes.len() * layout.stride()],
            products: vec![zero(); modes.len() * layout.product_stride()],
            body_force: None,
            physical: Physical {
                u: vec![0.0; nz * plane],
                v: vec![0.0; nz * plane],
                w: vec![0.0; (nz + 1) * plane],
                centre_products: std::array::from_fn(|_| vec![0.0; nz * plane]),
                face_products: std::array::from_fn(|_| vec![0.0; (nz - 1) * plane]),
            },
            plane_stats: vec![PlaneStats::default(); nz],
            staging: vec![zero(); nz * transform.plane_len()],
            scratch: (0..modes.columns.len()).map(|_| ModeScratch::new(nz)).collect(),
            bulk_weights,
            operators,
            layout,
            modes,
            transform,
            pressure_gradient: 0.0,
            advection_rate: 0.0,
            time: 0.0,
            step: 0,
            last_dt: 0.0,
        }
    }

    pub fn grid(&self) -> &VerticalGrid {
        &self.operators.grid
    }

    /// n_x n_y: the unnormalised forward transform scales a mean by this.
    fn norm(&self) -> f64 {
        (self.geometry.nx * self.geometry.ny) as f64
    }

    /// The discrete steady laminar profile of the forcing (exact on the grid: the solver
    /// keeps it steady to round-off), with v = w = 0 and p = 0.
    pub fn set_laminar(&mut self) {
        self.state.fill(zero());
        let mut mean = MeanFlow::at_rest(self.operators.grid.clone(), self.viscosity);
        match self.forcing {
            Forcing::PressureGradient(g) => mean.steady(g),
            Forcing::BulkVelocity(target) => {
                mean.steady(1.0);
                let scale = target / mean.bulk_velocity();
                mean.u.iter_mut().for_each(|u| *u *= scale);
            }
        }
        let norm = self.norm();
        for (k, u) in mean.u.iter().enumerate() {
            self.state[StateLayout::U + k] = Complex64::new(u * norm, 0.0);
        }
        self.pressure_gradient = match self.forcing {
            Forcing::PressureGradient(g) => g,
            Forcing::BulkVelocity(_) => self.wall_shear() * self.wall_count() / self.geometry.height,
        };
    }

    /// Replace the velocity by physical fields (u, v at centres, w on the n + 1 faces, each
    /// [plane][y][x]), dealiased and projected onto divergence-free fields; p = 0.
    pub fn set_velocity(&mut self, u: &[f64], v: &[f64], w: &[f64]) {
        let nz = self.geometry.nz;
        let plane = self.geometry.nx * self.geometry.ny;
        let (stride, l) = (self.layout.stride(), self.layout);
        self.state.fill(zero());
        let t = &self.transform;
        t.to_spectral(&self.modes, u, 0..nz, &mut self.state, stride, StateLayout::U, &mut self.staging);
        t.to_spectral(&self.modes, v, 0..nz, &mut self.state, stride, l.v(), &mut self.staging);
        t.to_spectral(&self.modes, &w[plane..nz * plane], 1..nz, &mut self.state, stride, l.w(), &mut self.staging);
        self.project_all();
    }

    /// Project every mode (used after setting a velocity from outside).
    fn project_all(&mut self) {
        let (nz, rows, stride) = (self.geometry.nz, self.modes.rows.len(), self.layout.stride());
        let (t, modes, grid) = (&self.transform, &self.modes, &self.operators.grid);
        self.state.par_chunks_mut(rows * stride).zip(self.scratch.par_iter_mut()).enumerate().for_each(|(i, (block, s))| {
            let kx = t.kx(modes.columns[i]);
            for (j, record) in block.chunks_mut(stride).enumerate() {
                let c = split_record(record, nz);
                project_columns(grid, kx, t.ky(modes.rows[j]), c.u, c.v, c.w, &mut s.projection);
                c.p.fill(zero());
            }
        });
    }

    /// The velocity in physical space: u and v at the n centres, w on the n + 1 faces.
    pub fn velocity(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (nz, plane) = (self.geometry.nz, self.geometry.nx * self.geometry.ny);
        let (mut u, mut v, mut w) = (vec![0.0; nz * plane], vec![0.0; nz * plane], vec![0.0; (nz + 1) * plane]);
        let (t, s, l) = (&self.transform, self.layout.stride(), self.layout);
        let mut staging = vec![zero(); nz * t.plane_len()];
        t.to_physical(&self.modes, &self.state, s, StateLayout::U, 0..nz, &mut u, &mut staging);
        t.to_physical(&self.modes, &self.state, s, l.v(), 0..nz, &mut v, &mut staging);
        t.to_physical(&self.modes, &self.state, s, l.w(), 1..nz, &mut w[plane..nz * plane], &mut staging);
        (u, v, w)
    }

    /// A body force per unit mass (m/s²) held until replaced: f_x, f_y at centres, f_z on the
    /// faces (the grains' feedback, PAPER.md Eq. 3). `None` removes it.
    pub fn set_body_force(&mut self, force: Option<(&[f64], &[f64], &[f64])>) {
        let Some((fx, fy, fz)) = force else {
            self.body_force = None;
            return;
        };
        let (nz, plane) = (self.geometry.nz, self.geometry.nx * self.geometry.ny);
        let stride = self.layout.body_stride();
        let mut spectral = self.body_force.take().unwrap_or_else(|| vec![zero(); self.modes.len() * stride]);
        let t = &self.transform;
        t.to_spectral(&self.modes, fx, 0..nz, &mut spectral, stride, 0, &mut self.staging);
        t.to_spectral(&self.modes, fy, 0..nz, &mut spectral, stride, nz, &mut self.staging);
        t.to_spectral(&self.modes, &fz[plane..nz * plane], 1..nz, &mut spectral, stride, 2 * nz, &mut self.staging);
        self.body_force = Some(spectral);
    }

    /// Seeded, divergence-free perturbations of the low modes (|m|, |n| ≤ 4) with an rms of
    /// about `amplitude` (m/s), shaped to vanish at walls, added to the current velocity.
    pub fn perturb(&mut self, amplitude: f64, seed: u64) {
        let mut rng = crate::rng::SplitMix64::new(seed);
        let (nz, rows, stride, l) = (self.geometry.nz, self.modes.rows.len(), self.layout.stride(), self.layout);
        let grid = &self.operators.grid;
        let (h, top) = (grid.height, grid.top);
        let envelope = |z: f64| match top {
            Top::NoSlip => 4.0 * z / h * (1.0 - z / h),
            Top::FreeSlip => (z / h) * (2.0 - z / h),
        };
        let ny = self.geometry.ny;
        let low: Vec<(usize, usize)> = (0..self.modes.columns.len())
            .flat_map(|i| (0..rows).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let (m, n) = (self.modes.columns[i], self.modes.rows[j]);
                (m, n) != (0, 0) && m <= 4 && n.min(ny - n) <= 4
            })
            .collect();
        // Each mode and its conjugate partner count twice in the rms; share the amplitude out.
        let per_mode = amplitude * self.norm() / (2.0 * low.len().max(1) as f64).sqrt();
        for (i, j) in low {
            let record = &mut self.state[(i * rows + j) * stride..(i * rows + j + 1) * stride];
            let mut random = || Complex64::new(rng.normal(), rng.normal()) * (per_mode / std::f64::consts::SQRT_2);
            let (a, b, c) = (random(), random(), random());
            for k in 0..nz {
                let e = envelope(grid.centres[k]);
                record[StateLayout::U + k] += a * e;
                record[l.v() + k] += b * e;
            }
            for k in 1..nz {
                record[l.w() + k] += c * envelope(grid.faces[k]);
            }
        }
        // The m = 0 column must stay Hermitian in k_y for the fields to be real.
        self.symmetrise_mean_column();
        self.project_all();
    }

    /// For k_x = 0, set mode −k_y to the conjugate of mode k_y.
    fn symmetrise_mean_column(&mut self) {
        let (rows, stride, ny) = (self.modes.rows.len(), self.layout.stride(), self.geometry.ny);
        for j in 0..rows {
            let n = self.modes.rows[j];
            if n == 0 || n > ny / 2 {
                continue;
            }
            let Some(partner) = self.modes.rows.iter().position(|&r| r == ny - n) else { continue };
            for k in 0..stride {
                self.state[partner * stride + k] = self.state[j * stride + k].conj();
            }
        }
    }

    /// The advection rate (1/s) of the current state: Δt times it is the CFL number.
    pub fn advection_rate_now(&mut self) -> f64 {
        self.explicit_terms()
    }

    /// Advance one RK3 step; returns Δt. On failure the state is that of the failed step's
    /// start where the failure was found before advancing (CFL, non-finite values).
    pub fn step(&mut self, rule: StepRule) -> Result<f64, FlowFailure> {
        let mut dt = 0.0;
        for k in 0..3 {
            let rate = self.explicit_terms();
            if k == 0 {
                self.check_finite()?;
                self.advection_rate = rate;
                dt = match rule {
                    StepRule::Fixed(dt) => dt,
                    StepRule::Cfl { target, max } => {
                        if rate > 0.0 {
                            (target / rate).min(max)
                        } else {
                            max
                        }
                    }
                };
                if rate * dt > CFL_LIMIT {
                    return Err(self.failure(format!(
                        "CFL {:.3} exceeds the RK3 stability limit √3 at Δt = {dt:e} s (advection rate {rate:.4e} 1/s); a Δt below {:e} s would be stable",
                        rate * dt,
                        CFL_LIMIT / rate
                    )));
                }
            }
            self.advance_modes(k, dt);
            self.hold_bulk_velocity(k, dt);
        }
        self.time += dt;
        self.step += 1;
        self.last_dt = dt;
        let divergence = self.max_divergence();
        if divergence * dt > 1e-8 {
            return Err(self.failure(format!(
                "divergence after projection {divergence:.3e} 1/s (relative volume change {:.3e} per step) exceeds 1e-8",
                divergence * dt
            )));
        }
        Ok(dt)
    }

    fn failure(&self, what: String) -> FlowFailure {
        FlowFailure { step: self.step, time: self.time, what }
    }

    fn check_finite(&self) -> Result<(), FlowFailure> {
        let Some((plane, (index, value))) = self.plane_stats.iter().enumerate().find_map(|(k, s)| s.first_bad.map(|b| (k, b))) else {
            return Ok(());
        };
        let (nx, g) = (self.geometry.nx, &self.geometry);
        let (x, y) = ((index % nx) as f64 * g.lx / nx as f64, (index / nx) as f64 * g.ly / g.ny as f64);
        Err(self.failure(format!(
            "non-finite velocity {value} in cell (i, j, k) = ({}, {}, {plane}) at (x, y, z) = ({x:.4e}, {y:.4e}, {:.4e}) m",
            index % nx,
            index / nx,
            self.operators.grid.centres[plane]
        )))
    }

    /// N = −∇·(u u) of the current state into the products record; returns the advection
    /// rate of the state (1/s) and records non-finite values per plane.
    fn explicit_terms(&mut self) -> f64 {
        let g = self.geometry;
        let (nz, plane) = (g.nz, g.nx * g.ny);
        let (t, modes, s, l) = (&self.transform, &self.modes, self.layout.stride(), self.layout);
        let Physical { u, v, w, centre_products, face_products } = &mut self.physical;
        t.to_physical(modes, &self.state, s, StateLayout::U, 0..nz, u, &mut self.staging);
        t.to_physical(modes, &self.state, s, l.v(), 0..nz, v, &mut self.staging);
        t.to_physical(modes, &self.state, s, l.w(), 1..nz, &mut w[plane..nz * plane], &mut self.staging);
        let (u, v, w) = (&*u, &*v, &*w);
        let grid = &self.operators.grid;
        let (kx_max, ky_max) = (t.kx(*modes.columns.last().unwrap_or(&0)), modes.rows.iter().map(|&n| t.ky(n).abs()).fold(0.0, f64::max));
        let [uu, uv, vv, ww] = centre_products;
        (uu.par_chunks_mut(plane), uv.par_chunks_mut(plane), vv.par_chunks_mut(plane), ww.par_chunks_mut(plane))
            .into_par_iter()
            .zip(self.plane_stats.par_iter_mut())
            .enumerate()
            .for_each(|(c, ((uu, uv, vv, ww), stats))| {
                let (u, v) = (&u[c * plane..(c + 1) * plane], &v[c * plane..(c + 1) * plane]);
                let (below, above) = (&w[c * plane..(c + 1) * plane], &w[(c + 1) * plane..(c + 2) * plane]);
                let inverse_dz = 1.0 / grid.widths[c];
                let mut rate: f64 = 0.0;
                let mut first_bad = None;
                for i in 0..plane {
                    let wc = 0.5 * (below[i] + above[i]);
                    uu[i] = u[i] * u[i];
                    uv[i] = u[i] * v[i];
                    vv[i] = v[i] * v[i];
                    ww[i] = wc * wc;
                    let r = u[i].abs() * kx_max + v[i].abs() * ky_max + wc.abs() * inverse_dz;
                    if !r.is_finite() && first_bad.is_none() {
                        first_bad = Some((
                            i,
                            if !u[i].is_finite() {
                                u[i]
                            } else if !v[i].is_finite() {
                                v[i]
                            } else {
                                wc
                            },
                        ));
                    }
                    rate = rate.max(r);
                }
                *stats = PlaneStats { rate, first_bad };
            });
        let [uw, vw] = face_products;
        uw.par_chunks_mut(plane).zip(vw.par_chunks_mut(plane)).enumerate().for_each(|(k, (uw, vw))| {
            let j = k + 1;
            let t = (grid.faces[j] - grid.centres[j - 1]) / (grid.centres[j] - grid.centres[j - 1]);
            let (u0, u1) = (&u[(j - 1) * plane..j * plane], &u[j * plane..(j + 1) * plane]);
            let (v0, v1) = (&v[(j - 1) * plane..j * plane], &v[j * plane..(j + 1) * plane]);
            let wf = &w[j * plane..(j + 1) * plane];
            for i in 0..plane {
                uw[i] = (u0[i] + t * (u1[i] - u0[i])) * wf[i];
                vw[i] = (v0[i] + t * (v1[i] - v0[i])) * wf[i];
            }
        });
        let ps = l.product_stride();
        for (k, field) in centre_products.iter().enumerate() {
            t.to_spectral(modes, field, 0..nz, &mut self.products, ps, l.product_offset(k), &mut self.staging);
        }
        for (k, field) in face_products.iter().enumerate() {
            t.to_spectral(modes, field, 1..nz, &mut self.products, ps, l.product_offset(4 + k), &mut self.staging);
        }
        self.plane_stats.iter().map(|s| s.rate).fold(0.0, f64::max)
    }

    /// The 27 horizontal transforms of one step and nothing else: the FFT floor of `step`
    /// (for `bedload bench --flow`; the products are overwritten).
    pub fn transforms_of_one_step(&mut self) {
        let g = self.geometry;
        let (nz, plane) = (g.nz, g.nx * g.ny);
        let (t, modes, s, l) = (&self.transform, &self.modes, self.layout.stride(), self.layout);
        let Physical { u, v, w, centre_products, face_products } = &mut self.physical;
        for _ in 0..3 {
            t.to_physical(modes, &self.state, s, StateLayout::U, 0..nz, u, &mut self.staging);
            t.to_physical(modes, &self.state, s, l.v(), 0..nz, v, &mut self.staging);
            t.to_physical(modes, &self.state, s, l.w(), 1..nz, &mut w[plane..nz * plane], &mut self.staging);
            let ps = l.product_stride();
            for (k, field) in centre_products.iter().enumerate() {
                t.to_spectral(modes, field, 0..nz, &mut self.products, ps, l.product_offset(k), &mut self.staging);
            }
            for (k, field) in face_products.iter().enumerate() {
                t.to_spectral(modes, field, 1..nz, &mut self.products, ps, l.product_offset(4 + k), &mut self.staging);
            }
        }
    }

    /// Substep k of every mode: predictor with implicit viscosity, projection, pressure update.
    fn advance_modes(&mut self, k: usize, dt: f64) {
        let (rows, stride, ps, bs) = (self.modes.rows.len(), self.layout.stride(), self.layout.product_stride(), self.layout.body_stride());
        let mean_forcing = match self.forcing {
            Forcing::PressureGradient(g) => g * self.norm(),
            Forcing::BulkVelocity(_) => 0.0,
        };
        let last = k == 2;
        let (t, modes, ops, body) = (&self.transform, &self.modes, &self.operators, self.body_force.as_deref());
        self.state
            .par_chunks_mut(rows * stride)
            .zip(self.products.par_chunks(rows * ps))
            .zip(self.scratch.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((block, products), s))| {
                let kx = t.kx(modes.columns[i]);
                s.max_divergence = 0.0;
                for j in 0..rows {
                    let q = i * rows + j;
                    let forcing = if q == 0 { mean_forcing } else { 0.0 };
                    let mode_body = body.map(|b| &b[q * bs..(q + 1) * bs]);
                    let record = &mut block[j * stride..(j + 1) * stride];
                    let ky = t.ky(modes.rows[j]);
                    advance_mode(ops, (kx, ky), record, &products[j * ps..(j + 1) * ps], mode_body, forcing, (k, dt), s);
                    if last {
                        let c = split_record(record, ops.grid.cells());
                        divergence_columns(&ops.grid, kx, ky, c.u, c.v, c.w, &mut s.divergence);
                        s.max_divergence = s.divergence.iter().map(|d| d.norm()).fold(s.max_divergence, f64::max);
                    }
                }
            });
    }

    /// Under `BulkVelocity(U)`, shift the mean streamwise velocity uniformly so that the bulk
    /// is U again: the impulse of a uniform pressure gradient over the substep.
    fn hold_bulk_velocity(&mut self, k: usize, dt: f64) {
        let Forcing::BulkVelocity(target) = self.forcing else { return };
        let norm = self.norm();
        let nz = self.geometry.nz;
        let weight_sum: f64 = self.bulk_weights.iter().sum();
        let shift = (target - self.bulk_velocity()) / weight_sum;
        for u in &mut self.state[StateLayout::U..StateLayout::U + nz] {
            u.re += shift * norm;
        }
        self.pressure_gradient = shift / (dt * (GAMMA[k] + ZETA[k]));
    }

    /// ∫ u dz / h of the mean streamwise velocity (m/s).
    pub fn bulk_velocity(&self) -> f64 {
        let nz = self.geometry.nz;
        let u = &self.state[StateLayout::U..StateLayout::U + nz];
        self.bulk_weights.iter().zip(u).map(|(w, u)| w * u.re).sum::<f64>() / self.norm()
    }

    /// The mean streamwise velocity at the cell centres (m/s).
    pub fn mean_profile(&self) -> Vec<f64> {
        let nz = self.geometry.nz;
        self.state[StateLayout::U..StateLayout::U + nz].iter().map(|u| u.re / self.norm()).collect()
    }

    fn wall_count(&self) -> f64 {
        match self.geometry.top {
            Top::NoSlip => 2.0,
            Top::FreeSlip => 1.0,
        }
    }

    /// The mean wall shear stress over density, ν d⟨u⟩/dn, averaged over the walls (m²/s²).
    pub fn wall_shear(&self) -> f64 {
        let u = self.mean_profile();
        let grid = &self.operators.grid;
        let (w0, w1) = grid.wall_gradient_weights();
        let bottom = w0 * u[0] + w1 * u[1];
        let shear = match grid.top {
            Top::FreeSlip => bottom,
            Top::NoSlip => {
                let n = u.len();
                let (d0, d1) = (grid.height - grid.centres[n - 1], grid.height - grid.centres[n - 2]);
                let top = d1 / (d0 * (d1 - d0)) * u[n - 1] - d0 / (d1 * (d1 - d0)) * u[n - 2];
                0.5 * (bottom + top)
            }
        };
        self.viscosity * shear
    }

    /// u* = √(τ_w/ρ) and Re_τ = u* δ/ν, δ the height of the open channel or the half height
    /// of the closed one.
    pub fn friction(&self) -> (f64, f64) {
        let u_star = self.wall_shear().max(0.0).sqrt();
        let delta = self.geometry.height / self.wall_count();
        (u_star, u_star * delta / self.viscosity)
    }

    /// ½⟨|u|²⟩ over the domain (m²/s²), by Parseval over the kept modes: cells for u and v,
    /// interior faces for w (as the linear solver's energy).
    pub fn kinetic_energy(&self) -> f64 {
        let (mean, fluctuations) = self.kinetic_energy_parts();
        mean + fluctuations
    }

    /// The kinetic energy of the horizontal mean (k = 0) and of the fluctuations (m²/s²).
    pub fn kinetic_energy_parts(&self) -> (f64, f64) {
        let (nz, rows, stride, l) = (self.geometry.nz, self.modes.rows.len(), self.layout.stride(), self.layout);
        let grid = &self.operators.grid;
        let mut parts = [0.0, 0.0];
        for (q, record) in self.state.chunks(stride).enumerate() {
            let weight = if self.modes.columns[q / rows] == 0 { 1.0 } else { 2.0 };
            let cells: f64 = (0..nz).map(|k| (record[k].norm_sqr() + record[l.v() + k].norm_sqr()) * grid.widths[k]).sum();
            let faces: f64 = (1..nz).map(|k| record[l.w() + k].norm_sqr() * (grid.centres[k] - grid.centres[k - 1])).sum();
            parts[usize::from(q != 0)] += weight * (cells + faces);
        }
        let scale = 0.5 / (self.norm() * self.norm() * grid.height);
        (parts[0] * scale, parts[1] * scale)
    }

    /// The largest Fourier amplitude of ∇·u after the last step (1/s).
    pub fn max_divergence(&self) -> f64 {
        2.0 * self.scratch.iter().map(|s| s.max_divergence).fold(0.0, f64::max) / self.norm()
    }

    /// Horizontal averages at the centres of the current state: ⟨u⟩, ⟨u'²⟩, ⟨v'²⟩, ⟨w'²⟩
    /// (w averaged from the faces) and ⟨u'w'⟩, added into `sums` (5 n_z values, in that order).
    pub fn accumulate_profiles(&self, sums: &mut [f64]) {
        let (nz, rows, stride, l) = (self.geometry.nz, self.modes.rows.len(), self.layout.stride(), self.layout);
        let n2 = self.norm() * self.norm();
        for (q, record) in self.state.chunks(stride).enumerate() {
            let weight = if self.modes.columns[q / rows] == 0 { 1.0 } else { 2.0 };
            for k in 0..nz {
                let (u, v) = (record[k], record[l.v() + k]);
                let w = 0.5 * (record[l.w() + k] + record[l.w() + k + 1]);
                if q == 0 {
                    sums[k] += u.re / self.norm();
                } else {
                    sums[nz + k] += weight * u.norm_sqr() / n2;
                    sums[2 * nz + k] += weight * v.norm_sqr() / n2;
                    sums[3 * nz + k] += weight * w.norm_sqr() / n2;
                    sums[4 * nz + k] += weight * (u * w.conj()).re / n2;
                }
            }
        }
    }

    /// The bits of the spectral state, to compare runs exactly.
    pub fn state_bits(&self) -> Vec<u64> {
        self.state.iter().flat_map(|c| [c.re.to_bits(), c.im.to_bits()]).collect()
    }
}

/// Substep (k, Δt) of one mode (k_x, k_y) (PAPER.md Eqs. 1–2 with the scheme of `rk3`):
/// (I − α_k Δt ν L) u* = (I + α_k Δt ν L) u + Δt (γ_k N + ζ_k N_prev) − (γ_k + ζ_k) Δt ∇p,
/// L = D2 − k², then the projection, p ← p + φ/((γ_k + ζ_k) Δt).
#[allow(clippy::too_many_arguments)]
fn advance_mode(
    ops: &Operators,
    (kx, ky): (f64, f64),
    record: &mut [Complex64],
    products: &[Complex64],
    body: Option<&[Complex64]>,
    mean_forcing: f64,
    (k, dt): (usize, f64),
    s: &mut ModeScratch,
) {
    let grid = &ops.grid;
    let nz = grid.cells();
    let c = split_record(record, nz);
    let i = Complex64::i();
    let (uu, rest) = products.split_at(nz);
    let (uv, rest) = rest.split_at(nz);
    let (vv, rest) = rest.split_at(nz);
    let (ww, rest) = rest.split_at(nz);
    let (uw, vw) = rest.split_at(nz + 1);
    let (dz, z) = (&grid.widths, &grid.centres);
    for r in 0..nz {
        s.explicit_u[r] = -(i * kx * uu[r] + i * ky * uv[r]) - (uw[r + 1] - uw[r]) / dz[r] + mean_forcing;
        s.explicit_v[r] = -(i * kx * uv[r] + i * ky * vv[r]) - (vw[r + 1] - vw[r]) / dz[r];
    }
    for j in 1..nz {
        s.explicit_w[j] = -(i * kx * uw[j] + i * ky * vw[j]) - (ww[j] - ww[j - 1]) / (z[j] - z[j - 1]);
    }
    if let Some(f) = body {
        for r in 0..nz {
            s.explicit_u[r] += f[r];
            s.explicit_v[r] += f[nz + r];
        }
        for j in 1..nz {
            s.explicit_w[j] += f[2 * nz + j];
        }
    }
    let k2 = kx * kx + ky * ky;
    let alpha = ALPHA[k] * dt * ops.viscosity;
    let span = dt * (GAMMA[k] + ZETA[k]);
    let (gamma, zeta) = (GAMMA[k] * dt, ZETA[k] * dt);

    // u and v at the centres share one matrix.
    let (a, b, cc) = &ops.d2_centre;
    for r in 0..nz {
        s.lower[r] = -alpha * a[r];
        s.diagonal[r] = 1.0 - alpha * (b[r] - k2);
        s.upper[r] = -alpha * cc[r];
    }
    for (field, explicit, previous, wavenumber) in [(&mut *c.u, &s.explicit_u, &mut *c.nu, kx), (&mut *c.v, &s.explicit_v, &mut *c.nv, ky)]
    {
        for r in 0..nz {
            let mut lap = (b[r] - k2) * field[r];
            if r > 0 {
                lap += a[r] * field[r - 1];
            }
            if r + 1 < nz {
                lap += cc[r] * field[r + 1];
            }
            s.rhs[r] = field[r] + lap * alpha + explicit[r] * gamma + previous[r] * zeta - i * wavenumber * c.p[r] * span;
        }
        tridiagonal::solve(&s.lower[..nz], &s.diagonal[..nz], &s.upper[..nz], &mut s.rhs[..nz], &mut s.thomas[..nz]);
        field.copy_from_slice(&s.rhs[..nz]);
        previous.copy_from_slice(explicit);
    }

    // w on the interior faces.
    let (a, b, cc) = &ops.d2_face;
    for j in 1..nz {
        let lap = (b[j] - k2) * c.w[j] + a[j] * c.w[j - 1] + cc[j] * c.w[j + 1];
        s.rhs[j] = c.w[j] + lap * alpha + s.explicit_w[j] * gamma + c.nw[j] * zeta - (c.p[j] - c.p[j - 1]) * (span / (z[j] - z[j - 1]));
        s.lower[j] = -alpha * a[j];
        s.diagonal[j] = 1.0 - alpha * (b[j] - k2);
        s.upper[j] = -alpha * cc[j];
    }
    if nz > 1 {
        tridiagonal::solve(&s.lower[1..nz], &s.diagonal[1..nz], &s.upper[1..nz], &mut s.rhs[1..nz], &mut s.thomas[1..nz]);
        c.w[1..nz].copy_from_slice(&s.rhs[1..nz]);
    }
    c.nw[1..nz].copy_from_slice(&s.explicit_w[1..nz]);

    project_columns(grid, kx, ky, c.u, c.v, c.w, &mut s.projection);
    for (p, phi) in c.p.iter_mut().zip(s.projection.potential()) {
        *p += phi / span;
    }
}
