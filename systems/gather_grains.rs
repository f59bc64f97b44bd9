//! Copy grain positions and velocities into the contiguous arrays the kernels use, each at
//! its `GrainIndex` slot, so that the arrays do not depend on query order.

use super::components::*;
use super::resources::ContactState;
use bevy_ecs::prelude::*;

pub fn gather_grains(mut state: ResMut<ContactState>, grains: Query<(&GrainIndex, &Position, &Velocity, &AngularVelocity)>) {
    let state = &mut *state;
    for (index, x, v, w) in &grains {
        let i = index.0 as usize;
        state.positions[i] = x.0;
        state.velocities[i] = v.0;
        state.angular_velocities[i] = w.0;
    }
}
