//! The ECS glue: components, resources, one system per file, the plugins that assemble a run,
//! the schedule that orders their systems, and the headless `Simulation`. Kernels live under
//! `src/` and never name an ECS type.

pub mod components;
pub mod forces;
pub mod plugins;
pub mod resources;
pub mod saved_state;
pub mod schedule;
pub mod simulation;

pub mod advance_clock;
pub mod apply_contact_forces;
pub mod count_crossings;
pub mod deposit_feedback;
pub mod exchange_ghosts;
pub mod flow_solve;
pub mod flow_statistics;
pub mod freeze_flow;
pub mod gather_grains;
pub mod gather_sleepers;
pub mod hold_sleepers;
pub mod integrate_first_half;
pub mod integrate_second_half;
pub mod interpolate_fluid;
pub mod interpolate_fluid_derivatives;
pub mod judge_stationarity;
pub mod measure_series;
pub mod online_statistics;
pub mod plan_flow_step;
pub mod record_trajectories;
pub mod reset_forces;
pub mod split_grains;
pub mod sync_grains_for_flow;
pub mod sync_split_grains;
pub mod update_neighbours;
pub mod write_flow_fields;
pub mod write_snapshots;
