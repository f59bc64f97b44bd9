//! Velocity Verlet, first half (kick–drift): v ← v + ½Δt F/m, ω ← ω + ½Δt τ/I,
//! x ← x + Δt v, then wrap into the periodic box. Second order in Δt for translation and
//! rotation (spheres: the inertia is isotropic, so ω needs no frame rotation). Checks every
//! grain for non-finite values and for leaving the box through the wall or the lid.
//!
//! Runs in parallel over the component tables; change detection is bypassed because no
//! system uses it. A sleeping grain is passed by: held at v = ω = 0 with no force applied,
//! neither its kick nor its drift would change a bit.

use super::components::*;
use super::resources::{ActiveRows, Clock, DemParameters, Health, RunFailure, StepDisplacement};
use crate::integrate::{drift, kick};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

#[allow(clippy::type_complexity)]
/// `IntegrateFirstHalf`: kick, drift and the run checks.
pub fn integrate_first_half(
    clock: Res<Clock>,
    parameters: Res<DemParameters>,
    mut health: ResMut<Health>,
    mut displacement: ResMut<StepDisplacement>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(
        Entity,
        &GrainId,
        &mut Position,
        &mut Velocity,
        &mut AngularVelocity,
        &Force,
        &Torque,
        &Mass,
        &Radius,
        Option<&Quiescent>,
    )>,
) {
    let dt = clock.dem_step;
    let periodic = parameters.periodic;
    let half_box_sq = (0.5 * periodic.lx.min(periodic.ly)).powi(2);
    let tables = grains.contiguous_iter_mut().expect("grain components are table-stored");
    for (entities, ids, mut x, mut v, mut w, f, t, m, r, quiescent) in tables {
        let (x, v, w) = (x.bypass_change_detection(), v.bypass_change_detection(), w.bypass_change_detection());
        // Each grain gives its displacement and, if it fails a check, its id and the check
        // (NO_FAILURE otherwise): plain numbers, reduced by max and min, so the pass stays
        // cheap and its answer does not depend on how the grains were split among threads.
        // The message is written afterwards for the one grain reported.
        let advance = |x: &mut Position, v: &mut Velocity, w: &mut AngularVelocity, f: &Force, t: &Torque, m: &Mass, id: &GrainId| {
            kick(&mut v.0, f.0, 1.0 / m.mass, 0.5 * dt);
            kick(&mut w.0, t.0, 1.0 / m.inertia, 0.5 * dt);
            let moved = drift(x.0, v.0, dt);
            let step_sq = (moved - x.0).length_squared();
            let check = if !(moved.is_finite() && v.0.is_finite() && w.0.is_finite()) {
                Check::NonFinite
            } else if moved.z < 0.0 || moved.z > periodic.lz {
                Check::LeftDomain
            } else if step_sq > half_box_sq {
                Check::TooFast
            } else {
                Check::Passed
            };
            x.0 = periodic.wrap(moved);
            (step_sq, if check == Check::Passed { NO_FAILURE } else { ((id.0 as u64) << 8) | check as u64 })
        };
        let merge = |(a, fa): (f64, u64), (b, fb): (f64, u64)| (f64::max(a, b), fa.min(fb));
        let (largest_sq, failure) = match ActiveRows::of(&active, ids.len()) {
            Some(rows) => rows
                .iter()
                .map(|&p| p as usize)
                .filter(|&p| !quiescent.is_some_and(|q| q[p].asleep))
                .fold((0.0, NO_FAILURE), |done, p| merge(done, advance(&mut x[p], &mut v[p], &mut w[p], &f[p], &t[p], &m[p], &ids[p]))),
            None => x
                .par_iter_mut()
                .zip(v.par_iter_mut().zip(w.par_iter_mut()))
                .zip(f.par_iter().zip(t.par_iter()).zip(m.par_iter()))
                .zip(ids.par_iter().zip(quiescent_rows(quiescent, ids.len(), |q| q.asleep)))
                .with_min_len(512)
                .map(|(((x, (v, w)), ((f, t), m)), (id, asleep))| if asleep { (0.0, NO_FAILURE) } else { advance(x, v, w, f, t, m, id) })
                .reduce(|| (0.0, NO_FAILURE), merge),
        };
        displacement.0 = displacement.0.max(largest_sq.sqrt());
        if failure != NO_FAILURE {
            let grain = (failure >> 8) as u32;
            let p = ids.iter().position(|id| id.0 == grain).expect("the reported grain is in this table");
            let (x, v, w) = (x[p].0, v[p].0, w[p].0);
            let what = match failure & 0xff {
                c if c == Check::NonFinite as u64 => format!("non-finite state: position {x:?}, velocity {v:?}, angular velocity {w:?}"),
                c if c == Check::LeftDomain as u64 => format!(
                    "left the domain: z = {:.6e} m outside [0, {:.6e}] (velocity {v:?} m/s, radius {:.3e} m)",
                    x.z, periodic.lz, r[p].0
                ),
                _ => format!("moved {:.3e} m in one step (velocity {v:?} m/s): more than half the box", (dt * v).length()),
            };
            health.report(RunFailure { step: clock.step + 1, time: clock.time + dt, grain, entity: format!("{}", entities[p]), what });
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Check {
    Passed,
    NonFinite,
    LeftDomain,
    TooFast,
}

const NO_FAILURE: u64 = u64::MAX;
