//! `FlowOutput`: velocity-field snapshots at the scene's interval.

use super::resources::{FlowField, FlowRecord};
use bevy_ecs::prelude::*;

pub fn write_flow_fields(flow: Res<FlowField>, mut record: ResMut<FlowRecord>) {
    let Some(interval) = record.field_interval else { return };
    if flow.solver.time < record.next_field {
        return;
    }
    record.next_field += interval;
    write_field_now(&flow, &mut record);
}

/// Write the current field (when a file is open); a write error is kept for the runner.
pub fn write_field_now(flow: &FlowField, record: &mut FlowRecord) {
    let Some(file) = record.file.as_mut() else { return };
    let (u, v, w) = flow.solver.velocity();
    if let Err(e) = file.write_field(flow.solver.step, flow.solver.time, &u, &v, &w) {
        record.error = Some(e.to_string());
    }
}
