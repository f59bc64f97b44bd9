//! `FlowSolve`, before the solve (coupled runs): the next flow step's Δt = n Δt_p, n whole DEM
//! substeps from the flow's step rule and the last advection rate, and the impulse the grains
//! gave over the last flow step handed to the solver as its body force (PAPER.md's time
//! structure and Eq. 3).

use super::resources::{Clock, CouplingClock, Feedback, FlowField, FlowHealth};
use crate::flow::solver::StepRule;
use bevy_ecs::prelude::*;

/// `FlowSolve`, before the solve: the flow step's Δt and the feedback.
pub fn plan_flow_step(
    clock: Res<Clock>,
    mut coupling: ResMut<CouplingClock>,
    mut flow: ResMut<FlowField>,
    health: Res<FlowHealth>,
    feedback: Option<ResMut<Feedback>>,
) {
    if health.failure.is_some() {
        return;
    }
    let substeps = substeps_for(coupling.rule, flow.solver.advection_rate, clock.dem_step);
    let dt = substeps as f64 * clock.dem_step;
    if let Some(mut feedback) = feedback {
        // The impulse of the last flow step, applied over this one: the average force of
        // those substeps when Δt stays the same, and momentum conserved exactly when it changes.
        let Feedback { fx, fy, fz, force, .. } = &mut *feedback;
        for (out, impulse) in force.iter_mut().zip([&mut *fx, &mut *fy, &mut *fz]) {
            for (o, i) in out.iter_mut().zip(impulse.iter_mut()) {
                *o = *i / dt;
                *i = 0.0;
            }
        }
        let [bx, by, bz] = &feedback.force;
        flow.solver.set_body_force(Some((bx, by, bz)));
    }
    coupling.substeps = substeps;
    flow.planned_step = Some(dt);
}

/// DEM steps per flow step: the rule's Δt rounded to whole steps (at least one). A CFL rule
/// uses the advection rate of the previous flow step and rounds down.
pub fn substeps_for(rule: StepRule, rate: f64, dem_step: f64) -> u64 {
    match rule {
        StepRule::Fixed(dt) => ((dt / dem_step).round() as u64).max(1),
        StepRule::Cfl { .. } => ((rule.step_for(rate) / dem_step).floor() as u64).max(1),
    }
}
