//! Kernels of the two-way coupling of grains and flow (PAPER.md Eqs. 3–5; issue 4).

pub mod added_mass;
pub mod deposit;
pub mod drag;
pub mod interpolation;
pub mod lift;
