//! Velocity Verlet, second half (kick): v ← v + ½Δt F/m, ω ← ω + ½Δt τ/I with the forces
//! of the new positions. Parallel over the component tables.

use super::components::*;
use super::resources::Clock;
use crate::integrate::kick;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// `IntegrateSecondHalf`: the second half kick with the new forces.
pub fn integrate_second_half(clock: Res<Clock>, mut grains: Query<(&mut Velocity, &mut AngularVelocity, &Force, &Torque, &Mass)>) {
    let half = 0.5 * clock.dem_step;
    for (mut v, mut w, f, t, m) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        v.bypass_change_detection()
            .par_iter_mut()
            .zip(w.bypass_change_detection().par_iter_mut())
            .zip(f.par_iter().zip(t.par_iter()).zip(m.par_iter()))
            .with_min_len(512)
            .for_each(|((v, w), ((f, t), m))| {
                kick(&mut v.0, f.0, 1.0 / m.mass, half);
                kick(&mut w.0, t.0, 1.0 / m.inertia, half);
            });
    }
}
