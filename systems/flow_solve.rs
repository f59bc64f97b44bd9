//! `FlowSolve`: one RK3 step of the carrier phase (PAPER.md Eqs. 1–2) with the body force
//! held in the `FlowField` (the grains' feedback, once coupling lands).

use super::resources::{FlowField, FlowHealth};
use bevy_ecs::prelude::*;

pub fn flow_solve(mut flow: ResMut<FlowField>, mut health: ResMut<FlowHealth>) {
    if health.failure.is_some() {
        return;
    }
    let rule = flow.rule;
    if let Err(failure) = flow.solver.step(rule) {
        health.failure = Some(failure);
    }
}
