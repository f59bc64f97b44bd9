//! Copy grain positions and velocities into the contiguous arrays the kernels use, each at
//! its `GrainIndex` slot, so that the arrays do not depend on query order. With
//! `contact.predict_velocity`, the velocities are advanced by the half kick of the last
//! force, so that contact damping sees an estimate of v_{n+1} rather than v_{n+½}.

use super::components::*;
use super::resources::{Clock, ContactState, DemParameters};
use bevy_ecs::prelude::*;

#[allow(clippy::type_complexity)]
pub fn gather_grains(
    mut state: ResMut<ContactState>,
    parameters: Res<DemParameters>,
    clock: Res<Clock>,
    grains: Query<(&GrainIndex, &Position, &Velocity, &AngularVelocity, &Force, &Torque, &Mass)>,
) {
    let state = &mut *state;
    let half = if parameters.predict_velocity { 0.5 * clock.dem_step } else { 0.0 };
    for (index, x, v, w, f, t, m) in &grains {
        let i = index.0 as usize;
        state.positions[i] = x.0;
        state.velocities[i] = v.0 + (half / m.mass) * f.0;
        state.angular_velocities[i] = w.0 + (half / m.inertia) * t.0;
    }
}
