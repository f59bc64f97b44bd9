//! `FlowOutput`: velocity-field snapshots at the scene's interval.

use super::resources::{FlowField, FlowRecord};
use bevy_ecs::prelude::*;

/// `Output`: a flow field at the scene's interval.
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
    match file.write_field(flow.solver.step, flow.solver.time, &u, &v, &w) {
        Ok(()) => record.records_due = true,
        Err(e) => record.error = Some(e.to_string()),
    }
}

/// `write_field_now` from outside the schedule (set-up and close), inside the run's pool.
pub fn write_field_in(world: &mut World, pool: &rayon::ThreadPool) {
    world.resource_scope(|world, mut record: Mut<FlowRecord>| {
        pool.install(|| write_field_now(world.resource::<FlowField>(), &mut record));
    });
}

/// The flow's series and profiles into the file, with the run's status.
pub fn write_flow_series(world: &mut World, status: &str) -> Result<(), crate::output::OutputError> {
    let mut record = world.resource_mut::<FlowRecord>();
    let record = &mut *record;
    match record.file.as_mut() {
        Some(file) => file.write_series(&record.rows, &record.profiles, status),
        None => Ok(()),
    }
}

/// At the end of a run: the last series row and, unless it was just written, the last field.
pub fn close_flow_record(world: &mut World, pool: &rayon::ThreadPool) {
    let row = super::flow_statistics::flow_series_row(
        &world.resource::<FlowField>().solver,
        world.resource::<FlowRecord>().started.elapsed().as_secs_f64(),
    );
    let step = row.step;
    let mut record = world.resource_mut::<FlowRecord>();
    if record.rows.last().map(|r| r.step) != Some(step) {
        record.rows.push(row);
    }
    if record.file.as_ref().is_some_and(|f| f.last_step() != Some(step)) {
        write_field_in(world, pool);
        let mut record = world.resource_mut::<FlowRecord>();
        // A closing field that could not be written (a full disk) is left out.
        record.error = None;
        if let Some(Err(e)) = record.file.as_ref().filter(|f| f.last_step() == Some(step)).map(|f| f.mark_last_closing()) {
            record.error = Some(e.to_string());
        }
    }
}
