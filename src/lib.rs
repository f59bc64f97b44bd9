//! bedload: DNS of a turbulent open channel two-way coupled with a DEM of bedload grains
//! (González et al. 2016), and the statistics of intermittent transport.
//!
//! The library has two layers (DESIGN.md): kernels under `src/`, plain functions on slices that
//! never name an ECS type, and the ECS glue under `systems/`.
//!
//! Kernels and inputs:
//! * [`scene`]: the RON scene schema and its range checks; [`setup`]: from a scene to a
//!   checked initial state (grains and bed, flow, checks); [`dimensionless`]: Re, Fr, St, θ, Re_p*.
//! * DEM: [`contact`] (Hertz–Mindlin law), [`contact_forces`] (the pass over neighbour
//!   lists), [`neighbours`] (cell and Verlet lists), [`integrate`] (velocity Verlet),
//!   [`quiescence`] (when a grain sleeps and wakes), [`impact`] (a head-on impact for the
//!   step's error), [`rng`].
//! * Flow: [`flow`] (pseudospectral channel solver, grid, RK3, output).
//! * Coupling: [`coupling`] (interpolation, drag, lift, added mass, feedback).
//! * Statistics: [`analysis`] (fits, flux, trajectories, online statistics, wall units).
//! * Files: [`output`] (run files and XDMF), [`checkpoint`] (restart files), [`lammps`]
//!   (LAMMPS dump and data files in and out), [`plots`].
//! * Drivers: [`analyze`] (the reports of `bedload analyze`).
//!
//! Glue: [`systems`]: components, resources, one system per file, the plugins that assemble a
//! run, the schedule (the method's listing), saved state, and the headless
//! [`systems::simulation::Simulation`].
#![warn(missing_docs)]

/// The build: the crate's version and the commit it was built from (", modified" when the
/// sources, `build.rs`'s `SOURCES`, differed from it), written into every run file, flow file and checkpoint
/// (`bedload_build`) and printed by `run` and `--version`.
pub const BUILD: &str = concat!(env!("CARGO_PKG_VERSION"), " (", env!("BEDLOAD_COMMIT"), ")");

pub mod analysis;
pub mod analyze;
pub mod checkpoint;
pub mod contact;
pub mod contact_forces;
pub mod contact_lanes;
pub mod coupling;
pub mod dimensionless;
pub mod flow;
pub mod grain_split;
pub mod impact;
pub mod integrate;
pub mod lammps;
pub mod neighbours;
pub mod output;
pub mod plots;
pub mod quiescence;
pub mod ranks;
pub mod rng;
pub mod scene;
pub mod setup;
#[path = "../systems/mod.rs"]
pub mod systems;
