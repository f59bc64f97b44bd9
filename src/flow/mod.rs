//! The carrier-phase solver (PAPER.md Eqs. 1–2; issue 3), as kernels that never name an ECS
//! type: the stretched staggered grid in z and its operators (`grid`), the Thomas solver, the
//! RK3–CN coefficients, the laminar mean-flow solver and the linearised mode solver that verify
//! them (`startup`, `linear`), the per-mode projection, the horizontal transforms (`spectral`),
//! the z operations of a group of modes (`modes`), the full solver (`solver`) and its run file
//! (`output`). The ECS glue is `systems/flow_*.rs`.

pub mod grid;
pub mod linear;
pub mod modes;
pub mod output;
pub mod projection;
pub mod rk3;
pub mod solver;
pub mod spectral;
pub mod split;
pub mod startup;
pub mod tridiagonal;
