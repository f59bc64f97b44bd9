//! `FlowSolve`, after the solve (coupled runs): the new field frozen for the next n substeps
//! (PAPER.md's time structure), the one before it kept when a force needs ∂u/∂t.

use super::resources::{CouplingClock, FlowField, FlowHealth, FrozenFlow};
use bevy_ecs::prelude::*;

/// `FlowSolve`, after the solve: freeze the new field for the substeps.
pub fn freeze_flow(mut coupling: ResMut<CouplingClock>, flow: Res<FlowField>, mut frozen: ResMut<FrozenFlow>, health: Res<FlowHealth>) {
    if health.failure.is_some() {
        return;
    }
    coupling.substeps_left = coupling.substeps;
    coupling.flow_steps += 1;
    let frozen = &mut *frozen;
    if let Some([u, v, w]) = frozen.previous.as_mut() {
        std::mem::swap(u, &mut frozen.u);
        std::mem::swap(v, &mut frozen.v);
        std::mem::swap(w, &mut frozen.w);
        frozen.flow_step = flow.solver.last_dt;
    }
    flow.solver.velocity_into(&mut frozen.u, &mut frozen.v, &mut frozen.w);
    frozen.fresh = true;
}
