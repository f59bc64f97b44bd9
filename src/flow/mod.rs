//! Kernels of the carrier-phase solver (PAPER.md Eqs. 1–2; issue 3): the stretched staggered
//! grid in z and its second-order operators, the tridiagonal solver, the RK3 coefficients,
//! the laminar mean-flow solver that verifies them, and the per-mode pressure projection.
//! The spectral x–y part, the nonlinear terms and the ECS glue come next.

pub mod grid;
pub mod linear;
pub mod modes;
pub mod output;
pub mod projection;
pub mod rk3;
pub mod solver;
pub mod spectral;
pub mod startup;
pub mod tridiagonal;
