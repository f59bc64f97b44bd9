//! Velocity Verlet, first half (kick–drift): v ← v + ½Δt F/m, ω ← ω + ½Δt τ/I,
//! x ← x + Δt v, then wrap into the periodic box. Second order in Δt for translation and
//! rotation (spheres: the inertia is isotropic, so ω needs no frame rotation). Checks every
//! grain for non-finite values and for leaving the box through the wall or the lid.

use super::components::*;
use super::resources::{Clock, DemParameters, Health, RunFailure};
use crate::integrate::{drift, kick};
use bevy_ecs::prelude::*;

pub fn integrate_first_half(
    clock: Res<Clock>,
    parameters: Res<DemParameters>,
    mut health: ResMut<Health>,
    mut grains: Query<(
        Entity,
        &GrainIndex,
        &mut Position,
        &mut Velocity,
        &mut AngularVelocity,
        &Force,
        &Torque,
        &Mass,
        &Radius,
    )>,
) {
    let dt = clock.dem_step;
    let periodic = parameters.periodic;
    for (entity, index, mut x, mut v, mut w, f, t, m, r) in &mut grains {
        kick(&mut v.0, f.0, 1.0 / m.mass, 0.5 * dt);
        kick(&mut w.0, t.0, 1.0 / m.inertia, 0.5 * dt);
        let moved = drift(x.0, v.0, dt);
        let problem = if !(moved.is_finite() && v.0.is_finite() && w.0.is_finite()) {
            Some(format!(
                "non-finite state: position {moved:?}, velocity {:?}, angular velocity {:?}",
                v.0, w.0
            ))
        } else if moved.z < 0.0 || moved.z > periodic.lz {
            Some(format!("left the domain: z = {:.6e} m outside [0, {:.6e}] (velocity {:?} m/s, radius {:.3e} m)", moved.z, periodic.lz, v.0, r.0))
        } else if (moved - x.0).length() > 0.5 * periodic.lx.min(periodic.ly) {
            Some(format!(
                "moved {:.3e} m in one step (velocity {:?} m/s): more than half the box",
                (moved - x.0).length(),
                v.0
            ))
        } else {
            None
        };
        if let Some(what) = problem {
            health.report(RunFailure {
                step: clock.step + 1,
                time: clock.time + dt,
                grain: index.0,
                entity: format!("{entity}"),
                what,
            });
        }
        x.0 = periodic.wrap(moved);
    }
}
