//! `FlowSolve` of a coupled run: when the DEM substeps of a flow step are used up, one RK3
//! step of the flow over the next Δt = n Δt_p (n whole DEM steps, from the flow's step rule
//! and the last advection rate), then the new field is frozen for the next n substeps
//! (PAPER.md's time structure).

use super::resources::{Clock, CouplingClock, Feedback, FlowField, FlowHealth, FrozenFlow};
use crate::flow::solver::StepRule;
use bevy_ecs::prelude::*;

pub fn couple_flow(
    clock: Res<Clock>,
    mut coupling: ResMut<CouplingClock>,
    mut flow: ResMut<FlowField>,
    mut frozen: ResMut<FrozenFlow>,
    mut health: ResMut<FlowHealth>,
    feedback: Option<ResMut<Feedback>>,
) {
    if coupling.substeps_left > 0 || health.failure.is_some() {
        return;
    }
    let substeps = substeps_for(coupling.rule, flow.solver.advection_rate, clock.dem_step);
    if let Some(mut feedback) = feedback {
        // The impulse the grains gave over the last flow step, applied over this one: the
        // average force of those substeps when Δt stays the same, and momentum conserved
        // exactly when it changes.
        let dt = substeps as f64 * clock.dem_step;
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
    if let Err(failure) = flow.solver.step(StepRule::Fixed(substeps as f64 * clock.dem_step)) {
        health.failure = Some(failure);
        return;
    }
    coupling.substeps = substeps;
    coupling.substeps_left = substeps;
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

/// DEM steps per flow step: the rule's Δt rounded to whole steps (at least one). A CFL rule
/// uses the advection rate of the previous flow step and rounds down.
pub fn substeps_for(rule: StepRule, rate: f64, dem_step: f64) -> u64 {
    let dt = match rule {
        StepRule::Fixed(dt) => return ((dt / dem_step).round() as u64).max(1),
        StepRule::Cfl { target, max } => {
            if rate > 0.0 {
                (target / rate).min(max)
            } else {
                max
            }
        }
    };
    ((dt / dem_step).floor() as u64).max(1)
}
