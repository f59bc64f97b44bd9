//! Velocity Verlet, second half (kick): v ← v + ½Δt F/m, ω ← ω + ½Δt τ/I with the forces
//! of the new positions.

use super::components::*;
use super::resources::Clock;
use crate::integrate::kick;
use bevy_ecs::prelude::*;

pub fn integrate_second_half(
    clock: Res<Clock>,
    mut grains: Query<(&mut Velocity, &mut AngularVelocity, &Force, &Torque, &Mass)>,
) {
    let half = 0.5 * clock.dem_step;
    for (mut v, mut w, f, t, m) in &mut grains {
        kick(&mut v.0, f.0, 1.0 / m.mass, half);
        kick(&mut w.0, t.0, 1.0 / m.inertia, half);
    }
}
