//! Quiescent grains, after every force of the step is known and before the second half-kick:
//! each grain falls asleep, sleeps on or wakes by `quiescence::next_sleep`; a sleeping grain is
//! held still (v = ω = 0 and its force and torque not applied, so neither half-kick moves it).
//! A grain that wakes keeps this step's force and moves from now on. An idle grain's sleep
//! would come out as it is; it only hands the flow its fluid forces' impulse for the substep,
//! the same as in its last evaluated one.

use super::components::*;
use super::resources::{ActiveRows, DemParameters, QuiescenceState};
use crate::quiescence::{next_sleep, Sleep};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

#[allow(clippy::type_complexity)]
/// `Quiescence`: the sleep rule for every grain that is not idle; sleepers held.
pub fn hold_sleepers(
    parameters: Res<DemParameters>,
    state: Res<QuiescenceState>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(
        &mut Quiescent,
        &mut Velocity,
        &mut AngularVelocity,
        &mut Force,
        &mut Torque,
        &Mass,
        &Radius,
        Option<&mut HydrodynamicImpulse>,
    )>,
) {
    let rule = state.rule;
    let g = parameters.buoyant_gravity.length();
    let hold = |q: &mut Quiescent, v: &mut Velocity, w: &mut AngularVelocity, f: &mut Force, t: &mut Torque, m: &Mass, r: &Radius| {
        let now = Sleep { asleep: q.asleep, still_steps: q.still_steps };
        let next = next_sleep(&rule, now, v.0, w.0, r.0, f.0, t.0, m.mass * g);
        (q.asleep, q.still_steps, q.settled) = (next.asleep, next.still_steps, now.asleep && next.asleep);
        if next.asleep {
            (v.0, w.0, f.0, t.0) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        }
    };
    for (mut q, mut v, mut w, mut f, mut t, m, r, hydro) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let (q, v, w, f, t) = (
            q.bypass_change_detection(),
            v.bypass_change_detection(),
            w.bypass_change_detection(),
            f.bypass_change_detection(),
            t.bypass_change_detection(),
        );
        // The idle grains' fluid forces are those of their last evaluated substep.
        if let Some(mut hydro) = hydro {
            for (h, q) in hydro.bypass_change_detection().iter_mut().zip(q.iter()) {
                if q.idle {
                    h.impulse += h.last_step;
                }
            }
        }
        match ActiveRows::of(&active, m.len()) {
            Some(rows) => {
                rows.iter().map(|&p| p as usize).for_each(|p| hold(&mut q[p], &mut v[p], &mut w[p], &mut f[p], &mut t[p], &m[p], &r[p]))
            }
            None => q
                .par_iter_mut()
                .zip(v.par_iter_mut().zip(w.par_iter_mut()))
                .zip(f.par_iter_mut().zip(t.par_iter_mut()))
                .zip(m.par_iter().zip(r.par_iter()))
                .with_min_len(1024)
                .for_each(|(((q, (v, w)), (f, t)), (m, r))| {
                    if !q.idle {
                        hold(q, v, w, f, t, m, r);
                    }
                }),
        }
    }
}
