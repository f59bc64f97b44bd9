//! `bedload analyze`: the transport statistics of plain-text inputs, printed for people or
//! as stable JSON for scripts (keys documented in the README). A driver, not a kernel.
//!
//! `inputs` reads, `reports` (plain-text inputs) and `run_reports` (run files) compute each
//! mode's report, `figures` draws it.

mod figures;
mod inputs;
mod reports;
mod run_reports;

pub use figures::{plot_activity, plot_flux, plot_trajectories};
pub use inputs::AnalyzeError;
pub use reports::*;
pub use run_reports::*;
