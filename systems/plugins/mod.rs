//! The plugins a `Simulation` is assembled from. Each adds its own resources, entities and
//! components, its systems to the phases of `schedule::Phase`, and the state it needs after a
//! restart to `SavedState`:
//!
//! * `DemPlugin`: grains and bed, contact, integration, the scene's force list, the grains'
//!   time series (scenes with grains);
//! * `FlowPlugin`: the channel flow, its statistics and fields (scenes with a flow);
//! * `CouplingPlugin`: the frozen field, interpolation, feedback, control plane, online
//!   statistics and trajectories (scenes with both);
//! * `OutputPlugin`: the grains' snapshots in the run file (scenes with grains).
//!
//! A new plugin (an MPI exchange, a new boundary condition) is a `Plugin` added in
//! `plugins_for`.

mod coupling_plugin;
mod dem_plugin;
mod flow_plugin;
mod output_plugin;

pub use coupling_plugin::CouplingPlugin;
pub use dem_plugin::DemPlugin;
pub use flow_plugin::{flow_header, FlowPlugin};
pub use output_plugin::OutputPlugin;

use super::saved_state::SavedState;
use super::schedule::Registrations;
use super::simulation::SetupError;
use crate::scene::{Scene, SceneError};
use crate::setup::Derived;
use bevy_ecs::prelude::*;
use std::path::Path;

/// What the plugins build into: the world, the systems by phase and the saved state.
pub struct Assembly<'a> {
    /// The world being built.
    pub world: World,
    /// The systems each plugin added, by phase.
    pub systems: Registrations,
    /// The state each plugin registered for restarts.
    pub saved: SavedState,
    /// The scene being built.
    pub scene: &'a Scene,
    /// The scene's text, for locating fields in messages.
    pub text: &'a str,
    /// The scene's file, for messages and relative paths.
    pub path: &'a Path,
    /// The run's workers (set-up work that is parallel runs in them).
    pub pool: &'a rayon::ThreadPool,
    /// The DEM's derived constants, once `DemPlugin` has run.
    pub derived: Option<Derived>,
}

impl Assembly<'_> {
    /// A scene error at `field`, located in the scene text.
    pub fn invalid(&self, field: &str, value: String, allowed: String) -> SceneError {
        SceneError::invalid(self.path, self.text, field, value, allowed)
    }
}

/// A part of a simulation: its resources, entities, systems and saved state.
pub trait Plugin {
    /// Add this plugin's part to the assembly.
    fn build(&self, assembly: &mut Assembly) -> Result<(), SetupError>;
}

/// The plugins a scene needs, in the order they are built.
pub fn plugins_for(scene: &Scene) -> Vec<Box<dyn Plugin>> {
    let mut plugins: Vec<Box<dyn Plugin>> = Vec::new();
    if scene.grains.is_some() {
        plugins.push(Box::new(DemPlugin));
        plugins.push(Box::new(OutputPlugin));
    }
    if scene.flow.is_some() {
        plugins.push(Box::new(FlowPlugin));
        if scene.grains.is_some() {
            plugins.push(Box::new(CouplingPlugin));
        }
    }
    plugins
}
