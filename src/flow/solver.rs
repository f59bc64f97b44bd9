//! The carrier-phase solver (PAPER.md Eqs. 1–2; issue 3): incompressible Navier–Stokes in a
//! channel periodic in x and y, pseudospectral in x–y with the 2/3 rule, second-order finite
//! differences on the stretched staggered grid in z, the RK3–Crank–Nicolson scheme of `rk3`
//! with the viscous terms implicit (the horizontal −k² exactly, z by the tridiagonal
//! operator), and an incremental pressure projection per mode at every substep.
//!
//! State is spectral, stored by groups of k_x columns (`ModeSet`): per group one chunk with
//! u, v, p, the last explicit terms N_u, N_v (per cell plane) and w, N_w (per face plane),
//! each [plane][mode]. The transforms copy whole planes of a group, and the z operations
//! (`modes`) run one group per task over contiguous rows of modes.
//!
//! Advection is in divergence form, N = −∇·(u u), with the products formed in physical space:
//! uu, uv, vv and w² at cell centres (w averaged from the faces), uw and vw on the faces (u, v
//! interpolated linearly in z). Nine horizontal transforms per substep: u, v, w back; six
//! products forward.

use super::grid::{Top, VerticalGrid};
use super::modes::{
    advance_group, advection_from_products, product_fields, product_offsets, project, split_fields, state_offsets, Advection, GroupScratch,
    MeanGradientResponse, Operators, Substep, Wavenumbers,
};
use super::spectral::{FieldSlot, HorizontalTransform, ModeSet, GROUP};
use super::split::{product_planes, term_planes, velocity_planes, FlowSplit};
use super::startup::MeanFlow;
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
    /// Fourier modes in x.
    pub nx: usize,
    /// Fourier modes in y.
    pub ny: usize,
    /// Cells in z.
    pub nz: usize,
    /// Box length (m).
    pub lx: f64,
    /// Box width (m).
    pub ly: f64,
    /// Depth h (m).
    pub height: f64,
    /// γ of the tanh stretching in z (0: uniform).
    pub stretching: f64,
    /// The lid's condition.
    pub top: Top,
}

/// How each step's Δt is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepRule {
    /// A fixed Δt (s).
    Fixed(f64),
    /// Δt = target / (advection rate of the state at the start of the step), at most `max`.
    Cfl {
        /// The CFL number aimed at.
        target: f64,
        /// The largest Δt (s).
        max: f64,
    },
}

impl StepRule {
    /// The Δt of a step that starts at this advection rate (1/s).
    pub fn step_for(self, rate: f64) -> f64 {
        match self {
            StepRule::Fixed(dt) => dt,
            StepRule::Cfl { target, max } => {
                if rate > 0.0 {
                    (target / rate).min(max)
                } else {
                    max
                }
            }
        }
    }
}

/// The RK3 scheme is stable for advection while Δt |λ| ≤ √3 (the imaginary-axis limit of the
/// third-order Runge–Kutta stability region).
pub const CFL_LIMIT: f64 = 1.732_050_807_568_877;

/// Why the flow stopped: the step, the time, where and the numbers.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("flow step {step} (t = {time:.6e} s): {what}")]
pub struct FlowFailure {
    /// Flow step.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// What went wrong, with the numbers.
    pub what: String,
}

/// Physical-space velocity of one substep, [plane][y][x].
struct Physical {
    u: Vec<f64>,
    v: Vec<f64>,
    /// w on all n + 1 faces; the two ends stay zero.
    w: Vec<f64>,
}

/// Per-plane results of the physical pass, reduced in plane order so that they do not depend
/// on the thread count.
#[derive(Clone, Copy, Debug, Default)]
struct PlaneStats {
    rate: f64,
    first_bad: Option<(usize, f64)>,
}

impl PlaneStats {
    /// As plain numbers for the ranks' exchange: the rate, the index of the first bad value
    /// (−1 for none) and that value.
    fn encode(&self) -> [f64; 3] {
        let (index, value) = self.first_bad.map_or((-1.0, 0.0), |(i, v)| (i as f64, v));
        [self.rate, index, value]
    }

    fn decode([rate, index, value]: [f64; 3]) -> PlaneStats {
        PlaneStats { rate, first_bad: (index >= 0.0).then_some((index as usize, value)) }
    }
}

/// The channel-flow solver: pseudospectral in x–y, finite differences in z, RK3 (PAPER.md Eqs. 1–2).
pub struct ChannelFlow {
    /// The box and the grid.
    pub geometry: ChannelGeometry,
    /// ν (m²/s).
    pub viscosity: f64,
    /// How the flow is driven.
    pub forcing: Forcing,
    /// The horizontal FFTs.
    pub transform: HorizontalTransform,
    /// The kept Fourier modes.
    pub modes: ModeSet,
    operators: Operators,
    /// Modes per plane of a group (rows × GROUP).
    block: usize,
    state: Vec<Complex64>,
    state_offsets: [usize; 7],
    state_chunk: usize,
    products: Vec<Complex64>,
    product_offsets: [usize; 6],
    product_chunk: usize,
    /// N_u, N_v (cells) and N_w (faces) per group, on several ranks only (`split`).
    terms: Vec<Complex64>,
    body_force: Option<Vec<Complex64>>,
    waves: Vec<Wavenumbers>,
    scratch: Vec<GroupScratch>,
    physical: Physical,
    plane_stats: Vec<PlaneStats>,
    staging: Vec<Complex64>,
    bulk_weights: Vec<f64>,
    mean_response: MeanGradientResponse,
    /// The mean pressure gradient of the last substep (m/s²).
    pub pressure_gradient: f64,
    /// max(|u| k_x,max + |v| k_y,max + |w|/Δz) of the state at the start of the last step (1/s).
    pub advection_rate: f64,
    /// Simulated time (s).
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// Δt of the last step (s).
    pub last_dt: f64,
    /// The work split over ranks (`distribute`); `None` on one rank.
    split: Option<FlowSplit>,
    /// Scratch of the ranks' exchanges: the plane statistics and the per-group divergence.
    plane_values: Vec<[f64; 3]>,
    group_values: Vec<f64>,
}

fn zero() -> Complex64 {
    Complex64::new(0.0, 0.0)
}

const U: usize = 0;
const V: usize = 1;
const W: usize = 5;

impl ChannelFlow {
    /// A fluid at rest on the given grid.
    pub fn new(geometry: ChannelGeometry, viscosity: f64, forcing: Forcing) -> Self {
        let ChannelGeometry { nx, ny, nz, lx, ly, height, stretching, top } = geometry;
        let grid = VerticalGrid::stretched(nz, height, stretching, top);
        let transform = HorizontalTransform::new(nx, ny, nz + 1, lx, ly);
        let modes = transform.modes();
        let block = modes.plane_block();
        let (state_offsets, state_chunk) = state_offsets(nz, block);
        let (product_offsets, product_chunk) = product_offsets(nz, block);
        let plane = nx * ny;
        let bulk_weights = grid.bulk_weights();
        let operators = Operators::new(grid, viscosity);
        let waves: Vec<Wavenumbers> = (0..modes.groups())
            .map(|g| {
                let mut w = Wavenumbers { kx: vec![0.0; block], ky: vec![0.0; block], k2: vec![0.0; block], mean: None };
                for (j, &n) in modes.rows.iter().enumerate() {
                    for c in 0..GROUP {
                        let q = j * GROUP + c;
                        // Padding columns get a nonzero k so that their (zero) systems stay regular.
                        let (kx, ky) = modes.column(g, c).map_or((1.0, 0.0), |m| (transform.kx(m), transform.ky(n)));
                        w.kx[q] = kx;
                        w.ky[q] = ky;
                        w.k2[q] = kx * kx + ky * ky;
                        if modes.column(g, c) == Some(0) && n == 0 {
                            w.mean = Some(q);
                        }
                    }
                }
                w
            })
            .collect();
        let scratch = waves.iter().map(|w| GroupScratch::new(&operators, w)).collect();
        let groups = modes.groups();
        ChannelFlow {
            geometry,
            viscosity,
            forcing,
            state: vec![zero(); groups * state_chunk],
            state_offsets,
            state_chunk,
            products: vec![zero(); groups * product_chunk],
            product_offsets,
            product_chunk,
            terms: Vec::new(),
            body_force: None,
            waves,
            scratch,
            physical: Physical { u: vec![0.0; nz * plane], v: vec![0.0; nz * plane], w: vec![0.0; (nz + 1) * plane] },
            plane_stats: vec![PlaneStats::default(); nz],
            staging: vec![zero(); nz * transform.plane_len()],
            bulk_weights,
            mean_response: MeanGradientResponse::new(nz),
            operators,
            block,
            modes,
            transform,
            pressure_gradient: match forcing {
                Forcing::PressureGradient(g) => g,
                Forcing::BulkVelocity(_) => 0.0,
            },
            advection_rate: 0.0,
            time: 0.0,
            step: 0,
            last_dt: 0.0,
            split: None,
            plane_values: Vec::new(),
            group_values: Vec::new(),
        }
    }

    /// Split the work of every step over `ranks` (issue 13, `split`); one rank keeps it all.
    /// Every rank must hold the same state when this is called and when a step starts; the
    /// steps keep it so.
    pub fn distribute(&mut self, ranks: crate::ranks::Ranks) -> Result<(), String> {
        if ranks.size == 1 {
            self.split = None;
            return Ok(());
        }
        let (o, nz) = (self.state_offsets, self.geometry.nz);
        let chunks = (self.state_chunk, self.terms_chunk());
        let velocity = [o[U]..o[V] + nz * self.block, o[W]..o[W] + (nz + 1) * self.block];
        debug_assert_eq!(o[V], o[U] + nz * self.block, "u and v lie together");
        let terms_offsets = [0, nz * self.block, 2 * nz * self.block];
        self.split = Some(FlowSplit::new(ranks, self.modes.groups(), nz, self.block, chunks, velocity, terms_offsets)?);
        self.terms = vec![zero(); self.modes.groups() * self.terms_chunk()];
        self.plane_values = vec![[0.0; 3]; self.geometry.nz];
        self.group_values = vec![0.0; self.modes.groups()];
        Ok(())
    }

    /// Complex values per group of N: N_u, N_v at the centres, N_w on the faces.
    fn terms_chunk(&self) -> usize {
        (3 * self.geometry.nz + 1) * self.block
    }

    /// The work split, when the flow runs on several ranks.
    pub fn split(&self) -> Option<&FlowSplit> {
        self.split.as_ref()
    }

    /// This rank's cell-centre planes and groups of modes: all of them on one rank.
    fn my_share(&self) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        match &self.split {
            Some(s) => (s.my_planes(), s.my_groups()),
            None => (0..self.geometry.nz, 0..self.modes.groups()),
        }
    }

    /// Between substeps on several ranks: the velocity that this rank's next physical pass
    /// reads, from the ranks of its groups.
    fn share_velocity_planes(&mut self) {
        if let Some(split) = &mut self.split {
            split.share_velocity_planes(&mut self.state);
        }
    }

    /// On several ranks, make the whole state (also p and the explicit terms, which only each
    /// group's rank keeps current) every rank's, as a checkpoint needs: every rank must call it.
    pub fn share_state(&mut self) {
        if let Some(split) = &mut self.split {
            split.share_state(&mut self.state);
        }
    }

    /// The vertical grid.
    pub fn grid(&self) -> &VerticalGrid {
        &self.operators.grid
    }

    /// n_x n_y: the unnormalised forward transform scales a mean by this.
    fn norm(&self) -> f64 {
        (self.geometry.nx * self.geometry.ny) as f64
    }

    fn slot(&self, field: usize) -> FieldSlot {
        FieldSlot { chunk: self.state_chunk, offset: self.state_offsets[field] }
    }

    /// Index of mode (g, q) at plane z of a state field.
    fn at(&self, field: usize, g: usize, z: usize, q: usize) -> usize {
        g * self.state_chunk + self.state_offsets[field] + z * self.block + q
    }

    /// Visit every kept mode: (group, slot in the plane, k_x column m, k_y row n).
    fn kept_modes(&self) -> impl Iterator<Item = (usize, usize, usize, usize)> + '_ {
        (0..self.modes.groups()).flat_map(move |g| {
            (0..self.modes.rows.len()).flat_map(move |j| {
                (0..GROUP).filter_map(move |c| self.modes.column(g, c).map(|m| (g, j * GROUP + c, m, self.modes.rows[j])))
            })
        })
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
        let (norm, q) = (self.norm(), self.waves[0].mean.expect("group 0 holds the mean mode"));
        for (z, u) in mean.u.iter().enumerate() {
            let i = self.at(U, 0, z, q);
            self.state[i] = Complex64::new(u * norm, 0.0);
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
        self.state.fill(zero());
        let (su, sv, sw) = (self.slot(U), self.slot(V), self.slot(W));
        let t = &self.transform;
        t.to_spectral(&self.modes, u, 0..nz, &mut self.state, su, &mut self.staging);
        t.to_spectral(&self.modes, v, 0..nz, &mut self.state, sv, &mut self.staging);
        t.to_spectral(&self.modes, &w[plane..nz * plane], 1..nz, &mut self.state, sw, &mut self.staging);
        self.project_all();
    }

    /// Project every mode and zero the pressure (after setting a velocity from outside).
    fn project_all(&mut self) {
        let (nz, block) = (self.geometry.nz, self.block);
        let ops = &self.operators;
        self.state.par_chunks_mut(self.state_chunk).zip(self.waves.par_iter()).zip(self.scratch.par_iter_mut()).for_each(
            |((chunk, waves), s)| {
                let f = split_fields(chunk, nz, block);
                project(ops, waves, f.u, f.v, f.w, s);
                f.p.fill(zero());
            },
        );
    }

    /// The velocity in physical space: u and v at the n centres, w on the n + 1 faces.
    pub fn velocity(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (nz, plane) = (self.geometry.nz, self.geometry.nx * self.geometry.ny);
        let (mut u, mut v, mut w) = (vec![0.0; nz * plane], vec![0.0; nz * plane], vec![0.0; (nz + 1) * plane]);
        self.velocity_into(&mut u, &mut v, &mut w);
        (u, v, w)
    }

    /// `velocity` into arrays of the same sizes (allocation-free; the end faces of w stay as
    /// they are, zero when zeroed once).
    pub fn velocity_into(&self, u: &mut [f64], v: &mut [f64], w: &mut [f64]) {
        let (nz, plane) = (self.geometry.nz, self.geometry.nx * self.geometry.ny);
        let t = &self.transform;
        t.to_physical(&self.modes, &self.state, self.slot(U), 0..nz, u);
        t.to_physical(&self.modes, &self.state, self.slot(V), 0..nz, v);
        t.to_physical(&self.modes, &self.state, self.slot(W), 1..nz, &mut w[plane..nz * plane]);
    }

    /// A body force per unit mass (m/s²) held until replaced: f_x, f_y at centres, f_z on the
    /// faces (the grains' feedback, PAPER.md Eq. 3). `None` removes it.
    pub fn set_body_force(&mut self, force: Option<(&[f64], &[f64], &[f64])>) {
        let Some((fx, fy, fz)) = force else {
            self.body_force = None;
            return;
        };
        let (nz, plane, block) = (self.geometry.nz, self.geometry.nx * self.geometry.ny, self.block);
        let chunk = (3 * nz + 1) * block;
        let mut spectral = self.body_force.take().unwrap_or_else(|| vec![zero(); self.modes.groups() * chunk]);
        let t = &self.transform;
        t.to_spectral(&self.modes, fx, 0..nz, &mut spectral, FieldSlot { chunk, offset: 0 }, &mut self.staging);
        t.to_spectral(&self.modes, fy, 0..nz, &mut spectral, FieldSlot { chunk, offset: nz * block }, &mut self.staging);
        t.to_spectral(
            &self.modes,
            &fz[plane..nz * plane],
            1..nz,
            &mut spectral,
            FieldSlot { chunk, offset: 2 * nz * block },
            &mut self.staging,
        );
        self.body_force = Some(spectral);
    }

    /// Seeded, divergence-free perturbations of the low modes (|m|, |n| ≤ 4) with an rms of
    /// about `amplitude` (m/s), shaped to vanish at walls, added to the current velocity.
    pub fn perturb(&mut self, amplitude: f64, seed: u64) {
        let mut rng = crate::rng::SplitMix64::new(seed);
        let (nz, ny) = (self.geometry.nz, self.geometry.ny);
        let grid = self.operators.grid.clone();
        let (h, top) = (grid.height, grid.top);
        let envelope = |z: f64| match top {
            Top::NoSlip => 4.0 * z / h * (1.0 - z / h),
            Top::FreeSlip => (z / h) * (2.0 - z / h),
        };
        let low: Vec<(usize, usize)> =
            self.kept_modes().filter(|&(_, _, m, n)| (m, n) != (0, 0) && m <= 4 && n.min(ny - n) <= 4).map(|(g, q, _, _)| (g, q)).collect();
        // Each mode and its conjugate partner count twice in the rms; share the amplitude out.
        let per_mode = amplitude * self.norm() / (2.0 * low.len().max(1) as f64).sqrt();
        for (g, q) in low {
            let mut random = || Complex64::new(rng.normal(), rng.normal()) * (per_mode / std::f64::consts::SQRT_2);
            let (a, b, c) = (random(), random(), random());
            for z in 0..nz {
                let e = envelope(grid.centres[z]);
                let (iu, iv) = (self.at(U, g, z, q), self.at(V, g, z, q));
                self.state[iu] += a * e;
                self.state[iv] += b * e;
            }
            for z in 1..nz {
                let iw = self.at(W, g, z, q);
                self.state[iw] += c * envelope(grid.faces[z]);
            }
        }
        // The m = 0 column must stay Hermitian in k_y for the fields to be real.
        self.symmetrise_mean_column();
        self.project_all();
    }

    /// For k_x = 0, set mode −k_y to the conjugate of mode k_y in every field.
    fn symmetrise_mean_column(&mut self) {
        let ny = self.geometry.ny;
        let planes = self.state_chunk / self.block;
        for (j, &n) in self.modes.rows.iter().enumerate() {
            if n == 0 || n > ny / 2 {
                continue;
            }
            let Some(partner) = self.modes.rows.iter().position(|&r| r == ny - n) else { continue };
            for plane in 0..planes {
                let base = plane * self.block;
                self.state[base + partner * GROUP] = self.state[base + j * GROUP].conj();
            }
        }
    }

    /// The advection rate (1/s) of the current state: Δt times it is the CFL number.
    pub fn advection_rate_now(&mut self) -> f64 {
        self.explicit_terms(true)
    }

    /// Advance one RK3 step; returns Δt. On failure the state is that of the failed step's
    /// start where the failure was found before advancing (CFL, non-finite values).
    pub fn step(&mut self, rule: StepRule) -> Result<f64, FlowFailure> {
        let mut dt = 0.0;
        for k in 0..3 {
            if k > 0 {
                self.share_velocity_planes();
            }
            let rate = self.explicit_terms(k == 0);
            if k == 0 {
                self.check_finite()?;
                self.advection_rate = rate;
                dt = rule.step_for(rate);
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
        if let Some(split) = &mut self.split {
            // The velocity, the divergence each group measured and the gradient the bulk
            // forcing chose (on the rank of group 0) to every rank.
            split.share_velocity(&mut self.state);
            self.group_values.iter_mut().zip(&self.scratch).for_each(|(v, s)| *v = s.max_divergence_squared);
            split.share_per_group(&mut self.group_values);
            self.scratch.iter_mut().zip(&self.group_values).for_each(|(s, &v)| s.max_divergence_squared = v);
            let mut gradient = [self.pressure_gradient];
            split.ranks.broadcast(0, &mut gradient);
            self.pressure_gradient = gradient[0];
        }
        if let Forcing::PressureGradient(g) = self.forcing {
            // Reported as it is, whatever the state came from (a file, an older checkpoint).
            self.pressure_gradient = g;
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

    /// N = −∇·(u u) of the current state into the products. With `measure`, also the
    /// advection rate of the state (1/s, returned) and the non-finite values per plane.
    fn explicit_terms(&mut self, measure: bool) -> f64 {
        let g = self.geometry;
        let (nx, nz, plane) = (g.nx, g.nz, g.nx * g.ny);
        let (su, sv, sw) = (self.slot(U), self.slot(V), self.slot(W));
        // This rank's centres, the centre below them (for the faces' products) and the faces
        // on either side of them: all planes on one rank.
        let (centres, _) = self.my_share();
        let [horizontal, faces] = velocity_planes(&centres, nz);
        let (t, modes) = (&self.transform, &self.modes);
        let Physical { u, v, w } = &mut self.physical;
        let span = |planes: &std::ops::Range<usize>| planes.start * plane..planes.end * plane;
        t.to_physical(modes, &self.state, su, horizontal.clone(), &mut u[span(&horizontal)]);
        t.to_physical(modes, &self.state, sv, horizontal.clone(), &mut v[span(&horizontal)]);
        t.to_physical(modes, &self.state, sw, faces.clone(), &mut w[span(&faces)]);
        let (u, v, w) = (&*u, &*v, &*w);
        let grid = &self.operators.grid;
        if measure {
            let (kx_max, ky_max) =
                (t.kx(*modes.columns.last().unwrap_or(&0)), modes.rows.iter().map(|&n| t.ky(n).abs()).fold(0.0, f64::max));
            let first = centres.start;
            self.plane_stats[centres.clone()].par_iter_mut().enumerate().for_each(|(c, stats)| {
                let c = first + c;
                let (u, v) = (&u[c * plane..(c + 1) * plane], &v[c * plane..(c + 1) * plane]);
                let (below, above) = (&w[c * plane..(c + 1) * plane], &w[(c + 1) * plane..(c + 2) * plane]);
                let inverse_dz = 1.0 / grid.widths[c];
                let (mut rate, mut sum): (f64, f64) = (0.0, 0.0);
                for i in 0..plane {
                    let r = u[i].abs() * kx_max + v[i].abs() * ky_max + (0.5 * (below[i] + above[i])).abs() * inverse_dz;
                    rate = rate.max(r);
                    sum += r;
                }
                // f64::max drops NaN but a sum keeps it: search the plane only when it has one.
                let first_bad = if sum.is_finite() {
                    None
                } else {
                    (0..plane).find(|&i| !(u[i].is_finite() && v[i].is_finite() && below[i].is_finite())).map(|i| {
                        let bad = [u[i], v[i], below[i]].into_iter().find(|x| !x.is_finite()).unwrap_or(f64::NAN);
                        (i, bad)
                    })
                };
                *stats = PlaneStats { rate, first_bad };
            });
            if let Some(split) = &mut self.split {
                self.plane_values.iter_mut().zip(&self.plane_stats).for_each(|(v, s)| *v = s.encode());
                split.share_plane_stats(&mut self.plane_values);
                self.plane_stats.iter_mut().zip(&self.plane_values).for_each(|(s, &v)| *s = PlaneStats::decode(v));
            }
        }
        // Products at the centres (w averaged from the faces), row by row.
        let [product_centres, product_faces] = product_planes(&centres, nz);
        let first = product_centres.start;
        let centre = |f: fn(f64, f64, f64) -> f64| {
            move |c: usize, y: usize, row: &mut [f64]| {
                let i0 = (first + c) * plane + y * nx;
                let (u, v, below, above) = (&u[i0..i0 + nx], &v[i0..i0 + nx], &w[i0..i0 + nx], &w[i0 + plane..i0 + plane + nx]);
                for x in 0..nx {
                    row[x] = f(u[x], v[x], 0.5 * (below[x] + above[x]));
                }
            }
        };
        let chunk = self.product_chunk;
        let products: [fn(f64, f64, f64) -> f64; 4] = [|u, _, _| u * u, |u, v, _| u * v, |_, v, _| v * v, |_, _, w| w * w];
        for (k, product) in products.into_iter().enumerate() {
            let slot = FieldSlot { chunk, offset: self.product_offsets[k] };
            t.to_spectral_with(modes, product_centres.clone(), centre(product), &mut self.products, slot, &mut self.staging);
        }
        // uw and vw on the interior faces, u and v interpolated linearly in z.
        for (k, horizontal) in [u, v].into_iter().enumerate() {
            let face = |i: usize, y: usize, row: &mut [f64]| {
                let j = product_faces.start + i;
                let t = (grid.faces[j] - grid.centres[j - 1]) / (grid.centres[j] - grid.centres[j - 1]);
                let i0 = j * plane + y * nx;
                let (lower, upper, wf) = (&horizontal[i0 - plane..i0 - plane + nx], &horizontal[i0..i0 + nx], &w[i0..i0 + nx]);
                for x in 0..nx {
                    row[x] = (lower[x] + t * (upper[x] - lower[x])) * wf[x];
                }
            };
            let slot = FieldSlot { chunk, offset: self.product_offsets[4 + k] };
            t.to_spectral_with(modes, product_faces.clone(), face, &mut self.products, slot, &mut self.staging);
        }
        let terms_chunk = self.terms_chunk();
        if let Some(split) = &mut self.split {
            // N of this rank's planes in every group, by the arithmetic `advance_group` uses
            // on one rank, then to the groups' ranks.
            let block = self.block;
            let faces = term_planes(&centres, 2);
            self.terms.par_chunks_mut(terms_chunk).zip(self.products.par_chunks(chunk)).zip(self.waves.par_iter()).for_each(
                |((terms, products), waves)| {
                    let p = product_fields(products, nz, block);
                    let (nu, rest) = terms.split_at_mut(nz * block);
                    let (nv, nw) = rest.split_at_mut(nz * block);
                    for z in centres.clone() {
                        let (row, inverse_dz) = (z * block, 1.0 / grid.widths[z]);
                        for m in 0..block {
                            nu[row + m] = advection_from_products(&p, waves, 0, row, m, inverse_dz);
                            nv[row + m] = advection_from_products(&p, waves, 1, row, m, inverse_dz);
                        }
                    }
                    for j in faces.clone() {
                        let (row, inverse_spacing) = (j * block, 1.0 / (grid.centres[j] - grid.centres[j - 1]));
                        for m in 0..block {
                            nw[row + m] = advection_from_products(&p, waves, 2, row, m, inverse_spacing);
                        }
                    }
                },
            );
            split.exchange_terms(&mut self.terms);
        }
        self.plane_stats.iter().map(|s| s.rate).fold(0.0, f64::max)
    }

    /// The 27 horizontal transforms of one step and nothing else: the FFT floor of `step`
    /// (for `bedload bench --flow`; the products are overwritten).
    pub fn transforms_of_one_step(&mut self) {
        let g = self.geometry;
        let (nz, plane) = (g.nz, g.nx * g.ny);
        let (su, sv, sw) = (self.slot(U), self.slot(V), self.slot(W));
        let (t, modes, chunk) = (&self.transform, &self.modes, self.product_chunk);
        let Physical { u, v, w } = &mut self.physical;
        for _ in 0..3 {
            t.to_physical(modes, &self.state, su, 0..nz, u);
            t.to_physical(modes, &self.state, sv, 0..nz, v);
            t.to_physical(modes, &self.state, sw, 1..nz, &mut w[plane..nz * plane]);
            for k in 0..6 {
                let (planes, field) = if k < 4 { (0..nz, &u[..]) } else { (1..nz, &w[plane..nz * plane]) };
                let slot = FieldSlot { chunk, offset: self.product_offsets[k] };
                t.to_spectral(modes, field, planes, &mut self.products, slot, &mut self.staging);
            }
        }
    }

    /// Substep k of every mode, one group per task.
    fn advance_modes(&mut self, k: usize, dt: f64) {
        let mean_forcing = match self.forcing {
            Forcing::PressureGradient(g) => g * self.norm(),
            Forcing::BulkVelocity(_) => 0.0,
        };
        let (nz, block) = (self.geometry.nz, self.block);
        let (ops, body_chunk) = (&self.operators, (3 * nz + 1) * block);
        let body = self.body_force.as_deref();
        let measure = k == 2;
        let (_, groups) = self.my_share();
        let first = groups.start;
        // On several ranks N comes formed (`explicit_terms`); on one, from the products.
        let (sources, source_chunk, formed) = match self.split {
            Some(_) => (&self.terms, self.terms_chunk(), true),
            None => (&self.products, self.product_chunk, false),
        };
        self.state[groups.start * self.state_chunk..groups.end * self.state_chunk]
            .par_chunks_mut(self.state_chunk)
            .zip(sources[groups.start * source_chunk..groups.end * source_chunk].par_chunks(source_chunk))
            .zip(self.waves[groups.clone()].par_iter())
            .zip(self.scratch[groups].par_iter_mut())
            .enumerate()
            .for_each(|(g, (((chunk, source), waves), scratch))| {
                let g = first + g;
                let cells = nz * block;
                let faces = (nz + 1) * block;
                let advection = if formed {
                    Advection::Terms([&source[..cells], &source[cells..2 * cells], &source[2 * cells..2 * cells + faces]])
                } else {
                    Advection::Products(product_fields(source, nz, block))
                };
                let body = body.map(|b| {
                    let b = &b[g * body_chunk..(g + 1) * body_chunk];
                    [&b[..cells], &b[cells..2 * cells], &b[2 * cells..]]
                });
                let substep = Substep { k, dt, advection, body, mean_forcing };
                advance_group(ops, waves, split_fields(chunk, nz, block), &substep, scratch, measure);
            });
    }

    /// Under `BulkVelocity(U)`, the mean pressure gradient G of the substep that makes the bulk
    /// U again, added through the implicit step's response to it (`MeanGradientResponse`), so
    /// that the wall keeps its no-slip condition. (A uniform shift, the impulse G Δt added after
    /// the implicit step, slips the wall by that much every substep: its steady laminar G missed
    /// 3νU/h² by 1.8 % at ν Δt/h² = 0.01 on 32 cells at γ = 2, by 0.7 % at a fifth of that Δt.)
    fn hold_bulk_velocity(&mut self, k: usize, dt: f64) {
        let Forcing::BulkVelocity(target) = self.forcing else { return };
        if !self.my_share().1.contains(&0) {
            // The mean mode is another rank's; its gradient arrives at the step's end.
            return;
        }
        let norm = self.norm();
        let response = self.mean_response.solve(&self.operators, k, dt);
        let per_gradient: f64 = self.bulk_weights.iter().zip(response).map(|(w, r)| w * r.re).sum();
        let gradient = (target - self.bulk_velocity()) / per_gradient;
        let q = self.waves[0].mean.expect("group 0 holds the mean mode");
        for z in 0..self.geometry.nz {
            let i = self.at(U, 0, z, q);
            self.state[i].re += gradient * self.mean_response.response[z].re * norm;
        }
        self.pressure_gradient = gradient;
    }

    /// ∫∫∫ (u, v) dV of the fluid (m⁴/s; times ρ_f, its momentum): the mean modes summed
    /// over the cells.
    pub fn momentum(&self) -> [f64; 2] {
        let q = self.waves[0].mean.expect("group 0 holds the mean mode");
        let g = self.geometry;
        let area = g.lx * g.ly / self.norm();
        let mut p = [0.0; 2];
        for (z, dz) in self.operators.grid.widths.iter().enumerate() {
            p[0] += self.state[self.at(U, 0, z, q)].re * dz * area;
            p[1] += self.state[self.at(V, 0, z, q)].re * dz * area;
        }
        p
    }

    /// ∫ u dz / h of the mean streamwise velocity (m/s).
    pub fn bulk_velocity(&self) -> f64 {
        // Called every substep by the bulk forcing: read the mean mode in place.
        let q = self.waves[0].mean.expect("group 0 holds the mean mode");
        self.bulk_weights.iter().enumerate().map(|(z, w)| w * self.state[self.at(U, 0, z, q)].re).sum::<f64>() / self.norm()
    }

    /// The mean streamwise velocity at the cell centres (m/s).
    pub fn mean_profile(&self) -> Vec<f64> {
        let q = self.waves[0].mean.expect("group 0 holds the mean mode");
        (0..self.geometry.nz).map(|z| self.state[self.at(U, 0, z, q)].re / self.norm()).collect()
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
        let nz = self.geometry.nz;
        let grid = &self.operators.grid;
        let mut parts = [0.0, 0.0];
        for (g, q, m, n) in self.kept_modes() {
            let weight = if m == 0 { 1.0 } else { 2.0 };
            let cells: f64 = (0..nz)
                .map(|z| (self.state[self.at(U, g, z, q)].norm_sqr() + self.state[self.at(V, g, z, q)].norm_sqr()) * grid.widths[z])
                .sum();
            let faces: f64 = (1..nz).map(|z| self.state[self.at(W, g, z, q)].norm_sqr() * (grid.centres[z] - grid.centres[z - 1])).sum();
            parts[usize::from((m, n) != (0, 0))] += weight * (cells + faces);
        }
        let scale = 0.5 / (self.norm() * self.norm() * grid.height);
        (parts[0] * scale, parts[1] * scale)
    }

    /// The largest Fourier amplitude of ∇·u after the last step (1/s).
    pub fn max_divergence(&self) -> f64 {
        2.0 * self.scratch.iter().map(|s| s.max_divergence_squared).fold(0.0, f64::max).sqrt() / self.norm()
    }

    /// Horizontal averages at the centres of the current state: ⟨u⟩, ⟨u'²⟩, ⟨v'²⟩, ⟨w'²⟩
    /// (w averaged from the faces) and ⟨u'w'⟩, added into `sums` (5 n_z values, in that order).
    pub fn accumulate_profiles(&self, sums: &mut [f64]) {
        let nz = self.geometry.nz;
        let n2 = self.norm() * self.norm();
        for (g, q, m, n) in self.kept_modes() {
            let weight = if m == 0 { 1.0 } else { 2.0 };
            for z in 0..nz {
                let (u, v) = (self.state[self.at(U, g, z, q)], self.state[self.at(V, g, z, q)]);
                let w = 0.5 * (self.state[self.at(W, g, z, q)] + self.state[self.at(W, g, z + 1, q)]);
                if (m, n) == (0, 0) {
                    sums[z] += u.re / self.norm();
                } else {
                    sums[nz + z] += weight * u.norm_sqr() / n2;
                    sums[2 * nz + z] += weight * v.norm_sqr() / n2;
                    sums[3 * nz + z] += weight * w.norm_sqr() / n2;
                    sums[4 * nz + z] += weight * (u * w.conj()).re / n2;
                }
            }
        }
    }

    /// The bits of the spectral state, to compare runs exactly.
    pub fn state_bits(&self) -> Vec<u64> {
        self.state.iter().flat_map(|c| [c.re.to_bits(), c.im.to_bits()]).collect()
    }
}

impl crate::checkpoint::Checkpointed for ChannelFlow {
    fn save(&self, c: &mut crate::checkpoint::Checkpoint, prefix: &str) {
        let parts = |v: &[Complex64]| v.iter().flat_map(|z| [z.re, z.im]).collect::<Vec<_>>();
        c.put_floats(&format!("{prefix}.state"), parts(&self.state));
        if let Some(force) = &self.body_force {
            c.put_floats(&format!("{prefix}.body_force"), parts(force));
        }
        c.put_floats(&format!("{prefix}.scalars"), [self.pressure_gradient, self.advection_rate, self.time, self.last_dt]);
        c.put_integers(&format!("{prefix}.step"), [self.step]);
        c.put_integers(&format!("{prefix}.group_columns"), [GROUP as u64]);
        // The divergence the last step measured, which the series reports after it.
        c.put_floats(&format!("{prefix}.max_divergence_squared"), self.scratch.iter().map(|s| s.max_divergence_squared));
    }

    fn restore(&mut self, c: &crate::checkpoint::Checkpoint, prefix: &str) -> Result<(), crate::checkpoint::CheckpointError> {
        let complex = |name: &str, len: usize| -> Result<Vec<Complex64>, crate::checkpoint::CheckpointError> {
            Ok(c.floats_of(name, 2 * len)?.chunks_exact(2).map(|p| Complex64::new(p[0], p[1])).collect())
        };
        // The state is stored as held, by groups of GROUP k_x columns. Another grouping has the
        // same count of values (the padding rounds the columns alike) and would be read wrongly.
        // Checkpoints from before this entry hold groups of 4.
        let name = format!("{prefix}.group_columns");
        let written = if c.integers.contains_key(&name) { c.integer(&name)? } else { 4 };
        if written != GROUP as u64 {
            return Err(crate::checkpoint::CheckpointError::Entry {
                name,
                message: format!(
                    "the spectral state was stored in groups of {written} k_x columns, and this build stores groups of {GROUP}: resume with a build that stores {written}"
                ),
            });
        }
        self.state = complex(&format!("{prefix}.state"), self.state.len())?;
        let name = format!("{prefix}.body_force");
        self.body_force = if c.floats.contains_key(&name) {
            Some(complex(&name, self.modes.groups() * (3 * self.geometry.nz + 1) * self.block)?)
        } else {
            None
        };
        let s = c.floats_of(&format!("{prefix}.scalars"), 4)?;
        (self.pressure_gradient, self.advection_rate, self.time, self.last_dt) = (s[0], s[1], s[2], s[3]);
        self.step = c.integer(&format!("{prefix}.step"))?;
        let divergence = c.floats_of(&format!("{prefix}.max_divergence_squared"), self.scratch.len())?;
        self.scratch.iter_mut().zip(divergence).for_each(|(s, &d)| s.max_divergence_squared = d);
        Ok(())
    }
}
