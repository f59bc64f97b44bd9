//! `Measure` (coupled runs, at the end of each flow step, counted from `flow.statistics_from`
//! on): downstream crossings of the control plane since the last flow step, per grain, with
//! upstream crossings discarded and the periodic wrap unwrapped (ANALYSIS.md §7).

use super::components::{GrainIndex, Position};
use super::resources::{Clock, ControlPlane};
use crate::analysis::trajectories::{downstream_crossings, unwrap_step};
use bevy_ecs::prelude::*;

/// `Measure`: the control plane's downstream crossings of this flow step.
pub fn count_crossings(clock: Res<Clock>, mut plane: ResMut<ControlPlane>, grains: Query<(&GrainIndex, &Position)>) {
    let ControlPlane { plane: xp, from, lx, unwrapped, wrapped, current, counts } = &mut *plane;
    for (slot, x) in grains.iter() {
        let k = slot.0 as usize;
        let next = unwrap_step(unwrapped[k], wrapped[k], x.0.x, *lx);
        *current += downstream_crossings(unwrapped[k], next, *xp, *lx);
        unwrapped[k] = next;
        wrapped[k] = x.0.x;
    }
    // Grains are followed from the start (their unwrapped x), counted from `from` on.
    if clock.time >= *from {
        counts.push((clock.time, *current));
    }
    *current = 0;
}
