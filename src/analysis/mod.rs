//! Transport statistics of `../shared/ANALYSIS.md`: plain functions on slices, no ECS, usable
//! on our runs and on data that experimentalists bring.

pub mod bed;
pub mod bootstrap;
pub mod fits;
pub mod flux;
pub mod online;
pub mod special;
pub mod stationarity;
pub mod stats;
pub mod trajectories;
pub mod wall;
