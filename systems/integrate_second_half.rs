//! Velocity Verlet, second half (kick): v ← v + ½Δt F/m, ω ← ω + ½Δt τ/I with the forces
//! of the new positions. Parallel over the component tables, or over the active rows alone
//! (`ActiveRows`); a sleeping grain (held at rest, its force not applied) is passed by.

use super::components::*;
use super::resources::{ActiveRows, Clock};
use crate::integrate::kick;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

#[allow(clippy::type_complexity)]
/// `IntegrateSecondHalf`: the second half kick with the new forces.
pub fn integrate_second_half(
    clock: Res<Clock>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Velocity, &mut AngularVelocity, &Force, &Torque, &Mass, Option<&Quiescent>)>,
) {
    let half = 0.5 * clock.dem_step;
    let kick_both = |v: &mut Velocity, w: &mut AngularVelocity, f: &Force, t: &Torque, m: &Mass| {
        kick(&mut v.0, f.0, 1.0 / m.mass, half);
        kick(&mut w.0, t.0, 1.0 / m.inertia, half);
    };
    for (mut v, mut w, f, t, m, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let (v, w) = (v.bypass_change_detection(), w.bypass_change_detection());
        match ActiveRows::of(&active, m.len()) {
            Some(rows) => {
                for p in rows.iter().map(|&p| p as usize).filter(|&p| !quiescent.is_some_and(|q| q[p].asleep)) {
                    kick_both(&mut v[p], &mut w[p], &f[p], &t[p], &m[p]);
                }
            }
            None => v
                .par_iter_mut()
                .zip(w.par_iter_mut())
                .zip(f.par_iter().zip(t.par_iter()).zip(m.par_iter().zip(quiescent_rows(quiescent, m.len(), |q| q.asleep))))
                .with_min_len(512)
                .for_each(|((v, w), ((f, t), (m, asleep)))| {
                    if !asleep {
                        kick_both(v, w, f, t, m);
                    }
                }),
        }
    }
}
