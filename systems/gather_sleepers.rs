//! Which grains sleep, which of them are idle this substep, and the rows the per-grain systems
//! visit (scenes with `contact.quiescence`). After the neighbour update, so that a rebuild of
//! the lists is known.

use super::components::{GrainIndex, Quiescent};
use super::resources::{ActiveRows, ContactState, FrozenFlow, QuiescenceState, SplitGrains};
use crate::contact_forces::mark_disturbed;
use bevy_ecs::prelude::*;

/// Visit only the active rows (and evaluate only the listed contacts) when they are at most one
/// in this many grains. On several threads a full pass, which runs in parallel, costs about as
/// much above one in eight. On one thread nothing runs in parallel, and the listed rows cost no
/// more than a full pass even with every grain awake, and a quarter less with a fifth of them
/// awake (README, "Quiescent grains"): one thread always lists. Either way the bits are the same.
pub fn sparse_fraction() -> usize {
    if rayon::current_num_threads() == 1 {
        1
    } else {
        8
    }
}

/// `Neighbours`: `Quiescent::asleep` into `QuiescenceState::asleep` by slot, and the count; the
/// sleepers next to an awake grain (`disturbed`, and with the awake ones in `marked`);
/// `Quiescent::idle` for every grain; and the rows that are not idle (`ActiveRows`).
///
/// A grain's sleep changes only where the last substep's systems visited it, and a grain is
/// idle unless it is awake, fell asleep in the last substep, or is disturbed now. So when the
/// last substep visited only its active rows, this one starts from them and the disturbed
/// grains, and never looks at the idle bulk of the bed.
///
/// On several ranks (`SplitGrains`) this rank's view: its own grains' sleep, its ghosts' from
/// their owners, the count over every rank, and only its own grains among the rows.
pub fn gather_sleepers(
    mut state: ResMut<QuiescenceState>,
    mut active: ResMut<ActiveRows>,
    contact: Res<ContactState>,
    flow: Option<Res<FrozenFlow>>,
    mut split: Option<ResMut<SplitGrains>>,
    mut grains: Query<(&GrainIndex, &mut Quiescent)>,
) {
    let (state, active) = (&mut *state, &mut *active);
    let tables = grains.contiguous_iter().expect("grain components are table-stored").count();
    let grain_count = state.asleep.len();
    let follow_on = active.sparse && tables == 1;
    // `hold_sleepers` adds this step's still step after the contact pass.
    let near = state.rule.still_steps.saturating_sub(1);
    let may_sleep = |q: &Quiescent| q.asleep || q.still_steps >= near;
    state.awake.clear();
    if follow_on {
        let (index, quiescent) = grains.contiguous_iter().expect("grain components are table-stored").next().expect("one table");
        for &p in &active.rows {
            let (slot, q) = (index[p as usize].0, &quiescent[p as usize]);
            let asleep = q.asleep;
            // (Saturating: on ranks a stale slot may have counted nowhere; the count is made again.)
            state.count = (state.count + asleep as u64).saturating_sub(state.asleep[slot as usize] as u64);
            state.asleep[slot as usize] = asleep;
            state.may_sleep[slot as usize] = may_sleep(q);
            if !asleep {
                state.awake.push(slot);
            }
        }
    } else {
        let mut count = 0;
        for (index, quiescent) in grains.contiguous_iter().expect("grain components are table-stored") {
            for (i, q) in index.iter().zip(quiescent) {
                state.asleep[i.0 as usize] = q.asleep;
                state.may_sleep[i.0 as usize] = may_sleep(q);
                count += q.asleep as u64;
            }
        }
        state.count = count;
        state.awake.extend((0..grain_count as u32).filter(|&i| !state.asleep[i as usize]));
    }
    if let Some(split) = split.as_deref_mut() {
        let split = &mut split.0;
        for &g in split.ghosts() {
            state.asleep[g as usize] = split.flags[g as usize] == 1.0;
        }
        // Only the owned grains' sleep is current here, and every neighbour of theirs is owned
        // or a ghost: those are the grains whose waking can disturb an owned sleeper.
        state.awake.clear();
        state.awake.extend(split.owned_slots.iter().chain(split.ghosts()).filter(|&&i| !state.asleep[i as usize]));
        state.awake.sort_unstable();
        let mine = split.owned_slots.iter().filter(|&&i| state.asleep[i as usize]).count();
        state.count = split.from_every_rank([mine as f64, 0.0, 0.0]).chunks_exact(3).map(|r| r[0] as u64).sum();
    }
    let owned = split.as_deref().map(|s| s.0.owned.as_slice());
    let owned = |slot: u32| owned.is_none_or(|o| o[slot as usize]);
    // After a rebuild the kept terms of sleeping pairs belong to the old lists: evaluate all.
    // With no sleeper there is nothing to skip, nor to mark.
    let builds = contact.lists.builds;
    state.full = !contact.primed || state.evaluated_build != Some(builds) || state.count == 0;
    state.evaluated_build = Some(builds);
    if !state.full {
        mark_disturbed(&contact.lists, &state.awake, &mut state.marking, &mut state.disturbed, &mut state.marked);
    }
    // A new field changes every grain's fluid forces; a run just built, restored or changed
    // from outside has not evaluated the forces that an idle grain keeps.
    let anew = state.full || !state.kept_forces_current || flow.is_some_and(|f| f.fresh);
    state.kept_forces_current = true;
    let disturbed = &state.disturbed;
    if anew || !follow_on {
        // Every grain: its flag, and the rows that are not idle, from a full pass.
        let single = tables == 1;
        active.rows.clear();
        for (index, mut quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
            active.table_rows = index.len();
            for (p, (i, q)) in index.iter().zip(quiescent.bypass_change_detection()).enumerate() {
                q.idle = !anew && q.settled && !disturbed[i.0 as usize];
                if single && !q.idle && owned(i.0) {
                    active.rows.push(p as u32);
                }
            }
            if single {
                // Slot to row, for the disturbed grains of the next substeps.
                active.row_of_slot.resize(grain_count, 0);
                for (p, i) in index.iter().enumerate() {
                    active.row_of_slot[i.0 as usize] = p as u32;
                }
            }
        }
        // A rank of a split run visits its own rows only, however many.
        active.sparse = single && ((!anew && active.rows.len() * sparse_fraction() <= grain_count) || split.is_some());
        return;
    }
    // From the last substep's rows: those still awake or not yet settled, then the disturbed.
    let (_, mut quiescent) = grains.contiguous_iter_mut().expect("grain components are table-stored").next().expect("one table");
    let quiescent = quiescent.bypass_change_detection();
    let ActiveRows { rows, row_of_slot, merged, .. } = active;
    rows.retain(|&p| {
        let q = &mut quiescent[p as usize];
        q.idle = q.settled;
        !q.idle
    });
    let kept = rows.len();
    for &slot in state.marked.iter().filter(|&&s| owned(s)) {
        let p = row_of_slot[slot as usize];
        quiescent[p as usize].idle = false;
        rows.push(p);
    }
    if rows[kept..].is_sorted() {
        // Both runs ascend (the table holds slots in order): a merge, not a sort.
        merge_ascending(rows, kept, merged);
        std::mem::swap(rows, merged);
    } else {
        rows.sort_unstable();
        rows.dedup();
    }
    active.sparse = active.rows.len() * sparse_fraction() <= grain_count || split.is_some();
}

/// `rows[..split]` and `rows[split..]`, each strictly ascending, merged into `into` (cleared
/// first), ascending, each value once.
fn merge_ascending(rows: &[u32], split: usize, into: &mut Vec<u32>) {
    let (a, b) = rows.split_at(split);
    into.clear();
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let next = a[i].min(b[j]);
        i += (a[i] == next) as usize;
        j += (b[j] == next) as usize;
        into.push(next);
    }
    into.extend_from_slice(&a[i..]);
    into.extend_from_slice(&b[j..]);
}

#[cfg(test)]
mod tests {
    use super::merge_ascending;

    /// The merge is what a sort and dedup of both runs together gives.
    #[test]
    fn merging_two_ascending_runs_is_sorting_them() {
        let mut state = 12345u64;
        let mut next = |m: u64| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) % m
        };
        let mut into = Vec::new();
        for _ in 0..200 {
            let mut run = |len: u64| -> Vec<u32> {
                let mut v: Vec<u32> = (0..next(len)).map(|_| next(60) as u32).collect();
                v.sort_unstable();
                v.dedup();
                v
            };
            let (a, b) = (run(30), run(30));
            let rows: Vec<u32> = a.iter().chain(&b).copied().collect();
            merge_ascending(&rows, a.len(), &mut into);
            let mut expected = rows.clone();
            expected.sort_unstable();
            expected.dedup();
            assert_eq!(into, expected, "{a:?} + {b:?}");
        }
    }
}
