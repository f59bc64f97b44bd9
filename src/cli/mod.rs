//! The `bedload` command line: arguments, and one module per command.

pub mod analyze_report;
pub mod arguments;
pub mod bench;
pub mod check;
pub mod export;
pub mod progress;
pub mod run;
