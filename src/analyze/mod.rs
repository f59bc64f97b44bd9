//! `bedload analyze`: the transport statistics of plain-text inputs, printed for people or
//! as stable JSON for scripts (keys documented in the README). A driver, not a kernel.
//!
//! `inputs` reads, `reports` (plain-text inputs) and `run_reports` (run files) compute each
//! mode's report, `figures` draws it.

mod figures;
mod inputs;
mod reports;
mod run_reports;
mod uncertainty;

pub use figures::{plot_activity, plot_flux, plot_trajectories};
pub use inputs::AnalyzeError;
pub use reports::*;
pub use run_reports::*;
pub use uncertainty::*;

/// A value for people: four decimals, or "none" where there is none (never Rust's `Some(..)`).
pub fn shown(value: Option<f64>) -> String {
    value.map_or_else(|| "none".to_string(), |v| format!("{v:.4}"))
}

/// Values for people: "a, b, c", or "none" for an empty list.
pub fn shown_list<T: std::fmt::Display>(values: &[T]) -> String {
    if values.is_empty() {
        return "none".to_string();
    }
    values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ")
}

/// Values of θ for a reader, four decimals each ("none" when empty); the JSON keeps every digit.
pub fn shown_thetas(values: &[f64]) -> String {
    shown_list(&values.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>())
}
