//! Copy grain positions and velocities into the contiguous arrays the kernels use, each at
//! its `GrainIndex` slot, so that the arrays do not depend on query order. With
//! `contact.predict_velocity`, the velocities are advanced by the half kick of the last
//! force, so that contact damping sees an estimate of v_{n+1} rather than v_{n+½}.
//!
//! Grains are spawned in slot order, so a table normally holds slots in order and the copy
//! runs in parallel; any other layout falls back to a serial scatter by slot. When the last
//! substep visited only its active rows (`ActiveRows`), only those can have moved or changed,
//! and only those are copied.

use super::components::*;
use super::resources::{ActiveRows, Clock, ContactState, DemParameters};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

#[allow(clippy::type_complexity)]
/// `Neighbours`: the grain state into the kernels' arrays, by slot.
pub fn gather_grains(
    mut state: ResMut<ContactState>,
    parameters: Res<DemParameters>,
    clock: Res<Clock>,
    active: Option<Res<ActiveRows>>,
    grains: Query<(&GrainIndex, &Position, &Velocity, &AngularVelocity, &Force, &Torque, &Mass)>,
) {
    let state = &mut *state;
    let half = prediction_time(&parameters, &clock);
    let predicted = |v: &Velocity, w: &AngularVelocity, f: &Force, t: &Torque, m: &Mass| predicted(half, v, w, f, t, m);
    for (index, x, v, w, f, t, m) in grains.contiguous_iter().expect("grain components are table-stored") {
        if let Some(rows) = ActiveRows::of(&active, index.len()) {
            for &p in rows {
                let (p, i) = (p as usize, index[p as usize].0 as usize);
                state.positions[i] = x[p].0;
                (state.velocities[i], state.angular_velocities[i]) = predicted(&v[p], &w[p], &f[p], &t[p], &m[p]);
            }
            continue;
        }
        let first = index.first().map_or(0, |i| i.0 as usize);
        let in_order = first + index.len() <= state.positions.len() && index.par_iter().enumerate().all(|(p, i)| i.0 as usize == first + p);
        if in_order {
            let slots = first..first + index.len();
            state.positions[slots.clone()].par_iter_mut().zip(x.par_iter()).with_min_len(1024).for_each(|(a, x)| *a = x.0);
            state.velocities[slots.clone()]
                .par_iter_mut()
                .zip(state.angular_velocities[slots].par_iter_mut())
                .zip(v.par_iter().zip(w.par_iter()).zip(f.par_iter().zip(t.par_iter()).zip(m.par_iter())))
                .with_min_len(1024)
                .for_each(|((a, b), ((v, w), ((f, t), m)))| (*a, *b) = predicted(v, w, f, t, m));
        } else {
            for p in 0..index.len() {
                let i = index[p].0 as usize;
                state.positions[i] = x[p].0;
                (state.velocities[i], state.angular_velocities[i]) = predicted(&v[p], &w[p], &f[p], &t[p], &m[p]);
            }
        }
    }
}

/// The time the velocities are advanced by for the contact pass: ½Δt_p with
/// `contact.predict_velocity`, else 0.
pub fn prediction_time(parameters: &DemParameters, clock: &Clock) -> f64 {
    if parameters.predict_velocity {
        0.5 * clock.dem_step
    } else {
        0.0
    }
}

/// The velocity and angular velocity the contact pass sees: advanced by `half` with the last force.
#[inline(always)]
pub fn predicted(half: f64, v: &Velocity, w: &AngularVelocity, f: &Force, t: &Torque, m: &Mass) -> (DVec3, DVec3) {
    (v.0 + (half / m.mass) * f.0, w.0 + (half / m.inertia) * t.0)
}
