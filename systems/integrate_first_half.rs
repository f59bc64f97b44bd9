//! Velocity Verlet, first half (kick–drift): v ← v + ½Δt F/m, ω ← ω + ½Δt τ/I,
//! x ← x + Δt v, then wrap into the periodic box. Second order in Δt for translation and
//! rotation (spheres: the inertia is isotropic, so ω needs no frame rotation). Checks every
//! grain for non-finite values and for leaving the box through the wall or the lid.
//!
//! Runs in parallel over the component tables; change detection is bypassed because no
//! system uses it.

use super::components::*;
use super::resources::{Clock, DemParameters, Health, RunFailure, StepDisplacement};
use crate::integrate::{drift, kick};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

#[allow(clippy::type_complexity)]
pub fn integrate_first_half(
    clock: Res<Clock>,
    parameters: Res<DemParameters>,
    mut health: ResMut<Health>,
    mut displacement: ResMut<StepDisplacement>,
    mut grains: Query<(Entity, &GrainId, &mut Position, &mut Velocity, &mut AngularVelocity, &Force, &Torque, &Mass, &Radius)>,
) {
    let dt = clock.dem_step;
    let periodic = parameters.periodic;
    let half_box_sq = (0.5 * periodic.lx.min(periodic.ly)).powi(2);
    let tables = grains.contiguous_iter_mut().expect("grain components are table-stored");
    for (entities, ids, mut x, mut v, mut w, f, t, m, r) in tables {
        let (x, v, w) = (x.bypass_change_detection(), v.bypass_change_detection(), w.bypass_change_detection());
        let (largest_sq, problem) = x
            .par_iter_mut()
            .zip(v.par_iter_mut().zip(w.par_iter_mut()))
            .zip(f.par_iter().zip(t.par_iter()).zip(m.par_iter()))
            .enumerate()
            .with_min_len(512)
            .map(|(p, ((x, (v, w)), ((f, t), m)))| {
                kick(&mut v.0, f.0, 1.0 / m.mass, 0.5 * dt);
                kick(&mut w.0, t.0, 1.0 / m.inertia, 0.5 * dt);
                let moved = drift(x.0, v.0, dt);
                let what = if !(moved.is_finite() && v.0.is_finite() && w.0.is_finite()) {
                    Some(format!("non-finite state: position {moved:?}, velocity {:?}, angular velocity {:?}", v.0, w.0))
                } else if moved.z < 0.0 || moved.z > periodic.lz {
                    Some(format!(
                        "left the domain: z = {:.6e} m outside [0, {:.6e}] (velocity {:?} m/s, radius {:.3e} m)",
                        moved.z, periodic.lz, v.0, r[p].0
                    ))
                } else if (moved - x.0).length_squared() > half_box_sq {
                    Some(format!("moved {:.3e} m in one step (velocity {:?} m/s): more than half the box", (moved - x.0).length(), v.0))
                } else {
                    None
                };
                let step_sq = (moved - x.0).length_squared();
                x.0 = periodic.wrap(moved);
                (step_sq, what.map(|what| (ids[p].0, p, what)))
            })
            // Largest displacement, and the failure of the lowest grain index: both
            // independent of how the grains were split among threads.
            .reduce(
                || (0.0, None),
                |(a, fa), (b, fb)| {
                    let first = match (fa, fb) {
                        (Some(x), Some(y)) => Some(if y.0 < x.0 { y } else { x }),
                        (x, y) => x.or(y),
                    };
                    (f64::max(a, b), first)
                },
            );
        displacement.0 = displacement.0.max(largest_sq.sqrt());
        if let Some((grain, p, what)) = problem {
            health.report(RunFailure { step: clock.step + 1, time: clock.time + dt, grain, entity: format!("{}", entities[p]), what });
        }
    }
}
