//! `FlowSolve`: one RK3 step of the carrier phase (PAPER.md Eqs. 1–2) with the body force held
//! in the solver (the grains' feedback), over the Δt the coupling planned or by the scene's rule.

use super::resources::{FlowField, FlowHealth};
use crate::flow::solver::StepRule;
use bevy_ecs::prelude::*;

/// `FlowSolve`: one RK3 step of the flow.
pub fn flow_solve(mut flow: ResMut<FlowField>, mut health: ResMut<FlowHealth>) {
    if health.failure.is_some() {
        return;
    }
    let rule = flow.planned_step.take().map_or(flow.rule, StepRule::Fixed);
    if let Err(failure) = flow.solver.step(rule) {
        health.failure = Some(failure);
    }
}
