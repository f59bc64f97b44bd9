//! Zero every grain's force and torque, and (with quiescence) its fluid forces' impulse of the
//! substep, before the force systems add to them. An idle sleeper keeps its own: no force
//! system visits it.

use super::components::{quiescent_rows, Force, HydrodynamicImpulse, Quiescent, Torque};
use super::resources::ActiveRows;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// `ParticleForces`, first: every force and torque to zero.
pub fn reset_forces(
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&mut Force, &mut Torque, Option<&mut HydrodynamicImpulse>, Option<&Quiescent>)>,
) {
    for (mut f, mut t, mut hydro, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let (f, t) = (f.bypass_change_detection(), t.bypass_change_detection());
        let mut hydro = hydro.as_mut().map(|h| h.bypass_change_detection());
        if let Some(rows) = ActiveRows::of(&active, f.len()) {
            for &p in rows {
                let p = p as usize;
                (f[p], t[p]) = (Force::default(), Torque::default());
                if let Some(h) = hydro.as_deref_mut() {
                    h[p].last_step = DVec3::ZERO;
                }
            }
            continue;
        }
        let Some(quiescent) = quiescent else {
            // Without quiescence no grain is idle, and none keeps its last substep's impulse.
            // (In parallel: on the paper's bed a serial fill was 4 % of a step on two threads.)
            f.par_iter_mut().zip(t.par_iter_mut()).with_min_len(4096).for_each(|(f, t)| (*f, *t) = (Force::default(), Torque::default()));
            continue;
        };
        let idle = quiescent_rows(Some(quiescent), quiescent.len(), |q| q.idle);
        f.par_iter_mut().zip(t.par_iter_mut()).zip(idle).with_min_len(1024).for_each(|((f, t), idle)| {
            if !idle {
                (*f, *t) = (Force::default(), Torque::default());
            }
        });
        for (h, q) in hydro.into_iter().flatten().zip(quiescent) {
            if !q.idle {
                h.last_step = DVec3::ZERO;
            }
        }
    }
}
