//! The ECS glue: components, resources, one system per file, the schedule that orders them,
//! and the headless `Simulation`. Kernels live under `src/` and never name an ECS type.

pub mod checkpoint;
pub mod components;
pub mod flow_simulation;
pub mod resources;
pub mod schedule;
pub mod simulation;

pub mod added_mass;
pub mod advance_clock;
pub mod body_acceleration;
pub mod contact_forces;
pub mod count_crossings;
pub mod couple_flow;
pub mod deposit_feedback;
pub mod drag;
pub mod flow_solve;
pub mod flow_statistics;
pub mod forces;
pub mod gather_grains;
pub mod gravity;
pub mod integrate_first_half;
pub mod integrate_second_half;
pub mod interpolate_fluid;
pub mod interpolate_fluid_derivatives;
pub mod lift;
pub mod measure_series;
pub mod online_statistics;
pub mod record_trajectories;
pub mod reset_forces;
pub mod update_neighbours;
pub mod write_flow_fields;
pub mod write_snapshots;
