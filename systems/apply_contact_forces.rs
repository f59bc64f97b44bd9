//! Contact forces (Hertz–Mindlin, PAPER.md Eqs. 15–28) from the neighbour lists, added to
//! each grain's force and torque; flags overlaps beyond the scene's limit.

use super::components::*;
use super::gather_sleepers::sparse_fraction;
use super::resources::{ActiveRows, Clock, ContactState, DemParameters, Health, QuiescenceState, RunFailure, SplitGrains};
use crate::contact_forces::{contact_forces as kernel, ContactStats, GrainArrays, OwnedRows, Sleepers};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// `Contact`: the Hertz–Mindlin forces and torques of every contact, added to the grains.
#[allow(clippy::too_many_arguments)]
pub fn apply_contact_forces(
    mut state: ResMut<ContactState>,
    parameters: Res<DemParameters>,
    clock: Res<Clock>,
    mut health: ResMut<Health>,
    mut quiescence: Option<ResMut<QuiescenceState>>,
    active: Option<Res<ActiveRows>>,
    mut split: Option<ResMut<SplitGrains>>,
    mut grains: Query<(Entity, &GrainIndex, &mut Force, &mut Torque, Option<&Quiescent>)>,
) {
    let state = &mut *state;
    let sleepers = quiescence.as_deref_mut().map(|q| Sleepers {
        asleep: &q.asleep,
        disturbed: &q.disturbed,
        may_sleep: &q.may_sleep,
        fixed_forces: &mut q.fixed_forces,
        fixed_torques: &mut q.fixed_torques,
        full: q.full,
        listed: (q.marked.len() * listing_fraction() <= q.asleep.len()).then_some(q.marked.as_slice()),
    });
    let history_dt = if state.primed { clock.dem_step } else { 0.0 };
    // The step in progress: the clock advances at the end of the step.
    let step = if state.primed { clock.step + 1 } else { 0 };
    let arrays = GrainArrays {
        positions: &state.positions,
        velocities: &state.velocities,
        angular_velocities: &state.angular_velocities,
        radii: &state.radii,
    };
    state.stats = kernel(
        &arrays,
        &mut state.lists,
        &state.bed,
        &parameters.periodic,
        &parameters.contact_kinds,
        history_dt,
        &mut state.terms,
        &mut state.forces,
        &mut state.torques,
        sleepers,
        split.as_ref().map(|s| OwnedRows { evaluated: &s.0.evaluated, owned: &s.0.owned, owned_slots: &s.0.owned_slots }),
    );
    if let Some(split) = split.as_deref_mut() {
        // Every rank's owned grains' counts together, as one rank would count them.
        let mine = state.stats;
        let all = split.0.from_every_rank([mine.contacts as f64, mine.max_overlap_ratio, mine.worst_grain as f64]);
        state.stats = all.chunks_exact(3).fold(ContactStats::default(), |done, r| {
            ContactStats::merge(done, ContactStats { contacts: r[0] as u64, max_overlap_ratio: r[1], worst_grain: r[2] as usize })
        });
    }
    state.primed = true;
    let worst = state.stats.worst_grain as u32;
    let fail = state.stats.max_overlap_ratio > parameters.max_overlap_fraction;
    let (forces, torques) = (&state.forces, &state.torques);
    for (entities, index, mut f, mut t, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let (f, t) = (f.bypass_change_detection(), t.bypass_change_detection());
        let add = |f: &mut Force, t: &mut Torque, slot: &GrainIndex| {
            f.0 += forces[slot.0 as usize];
            t.0 += torques[slot.0 as usize];
        };
        match ActiveRows::of(&active, index.len()) {
            Some(rows) => rows.iter().map(|&p| p as usize).for_each(|p| add(&mut f[p], &mut t[p], &index[p])),
            None => f
                .par_iter_mut()
                .zip(t.par_iter_mut())
                .zip(index.par_iter().zip(quiescent_rows(quiescent, index.len(), |q| q.idle)))
                .with_min_len(1024)
                .for_each(|((f, t), (slot, idle))| {
                    if !idle {
                        add(f, t, slot);
                    }
                }),
        }
        // On ranks, the worst grain's owner reports it: elsewhere its velocity may be stale.
        let reports = fail && split.as_ref().is_none_or(|s| s.0.owned[worst as usize]);
        if let Some(p) = reports.then(|| index.iter().position(|i| i.0 == worst)).flatten() {
            health.report(RunFailure {
                step,
                time: step as f64 * clock.dem_step,
                grain: state.ids[worst as usize],
                entity: format!("{}", entities[p]),
                what: format!(
                    "overlap {:.4} of the radius exceeds contact.max_overlap_fraction = {} (velocity {:?} m/s): lower time.dem_step or the impact speed",
                    state.stats.max_overlap_ratio, parameters.max_overlap_fraction, state.velocities[worst as usize]
                ),
            });
        }
    }
}

/// Evaluate only the listed grains' contacts, one by one, when they are at most one in this many
/// grains; else a full pass, whose rows go through the SIMD lanes (`contact_lanes`). On several
/// threads, as the other per-grain systems (`sparse_fraction`); on one thread the full pass pays
/// off once more than half the grains are listed (README, "Quiescent grains"). Either way the
/// bits are the same.
fn listing_fraction() -> usize {
    if rayon::current_num_threads() == 1 {
        2
    } else {
        sparse_fraction()
    }
}
