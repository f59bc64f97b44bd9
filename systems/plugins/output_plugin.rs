//! The grains' snapshots in the run file, at the scene's snapshot interval (the file itself is
//! opened by `Simulation::open_output`).

use super::{Assembly, Plugin};
use crate::systems::resources::Output;
use crate::systems::schedule::Phase;
use crate::systems::simulation::SetupError;
use crate::systems::write_snapshots::write_snapshots;
use bevy_ecs::prelude::IntoScheduleConfigs;
use glam::DVec3;

/// The grains' snapshots (scenes with grains).
pub struct OutputPlugin;

impl Plugin for OutputPlugin {
    fn build(&self, a: &mut Assembly) -> Result<(), SetupError> {
        let dem_step =
            a.derived.as_ref().map(|d| d.dem_step).ok_or_else(|| SetupError::Schedule("the output needs the DEM plugin first".into()))?;
        let n = a.world.resource::<crate::systems::resources::ContactState>().positions.len();
        let snapshot_every = a.scene.output.snapshot_interval.map(|t| ((t / dem_step).round() as u64).max(1)).unwrap_or(0);
        a.world.insert_resource(Output {
            file: None,
            snapshot_every,
            error: None,
            records_due: false,
            positions: vec![DVec3::ZERO; n],
            velocities: vec![DVec3::ZERO; n],
            angular_velocities: vec![DVec3::ZERO; n],
        });
        a.systems.add(Phase::Record, |s| {
            // After a split run's ranks have gathered every grain (`sync_split_grains`).
            s.add_systems(write_snapshots.in_set(Phase::Record).after(crate::systems::sync_split_grains::sync_split_grains));
        });
        Ok(())
    }
}
