//! Drag (PAPER.md Eqs. 4–5): F += ½ ρ_f C_D A |u_f − v_p| (u_f − v_p), u_f from `FluidAtParticle`;
//! its impulse is summed for the feedback on the flow.

use super::{add_hydrodynamic, no_resources, FluidNeeds, ForceDefinition, ForcePhase};
use crate::coupling::drag::drag_of_slip;
use crate::systems::components::{FluidAtParticle, Force, HydrodynamicImpulse, Quiescent, Velocity};
use crate::systems::resources::{ActiveRows, Clock, HydrodynamicConstants};
use bevy_ecs::prelude::*;
use glam::DVec3;

/// A slot force; needs the fluid velocity; reacts on the flow.
pub const DEFINITION: ForceDefinition = ForceDefinition {
    phase: ForcePhase::Slot,
    fluid: FluidNeeds::Velocity,
    reacts_on_flow: true,
    system: || apply_drag.into_configs(),
    insert_resources: no_resources,
};

/// The last slip a grain slot saw and its drag. The drag is a function of the slip alone, so a
/// slip equal to the last one, bit for bit, has the same drag bit for bit: a grain at rest in
/// a frozen field (a quiescent grain, held at v = 0, where the field was last interpolated) pays
/// one power per flow step instead of one per substep (issue 12). A slot that met another
/// grain would still be right, only not reused; nothing of it is saved in checkpoints.
#[derive(Clone, Copy)]
pub struct DragMemo {
    slip: DVec3,
    drag: DVec3,
}

impl DragMemo {
    /// Matches no finite slip; a NaN slip gets a NaN drag from it, as from the formula.
    const EMPTY: DragMemo = DragMemo { slip: DVec3::NAN, drag: DVec3::NAN };

    #[inline(always)]
    fn drag(&mut self, slip: DVec3, of: impl Fn(DVec3) -> DVec3) -> DVec3 {
        // Bits, not values: −0 and +0 compare equal but their drags differ in sign.
        let bits = |s: DVec3| s.to_array().map(f64::to_bits);
        if bits(slip) != bits(self.slip) {
            *self = DragMemo { slip, drag: of(slip) };
        }
        self.drag
    }
}

/// Adds the drag of Eqs. 4–5 to every grain.
pub fn apply_drag(
    clock: Res<Clock>,
    fluid: Res<HydrodynamicConstants>,
    active: Option<Res<ActiveRows>>,
    mut memo: Local<Vec<DragMemo>>,
    mut grains: Query<(&mut Force, &mut HydrodynamicImpulse, &Velocity, &FluidAtParticle, Option<&Quiescent>)>,
) {
    let f = *fluid;
    let mut first = 0;
    for (mut force, mut hydro, v, u, quiescent) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let end = first + v.len();
        if memo.len() < end {
            memo.resize(end, DragMemo::EMPTY);
        }
        let (force, hydro) = (force.bypass_change_detection(), hydro.bypass_change_detection());
        add_hydrodynamic(force, hydro, &mut memo[first..end], &active, quiescent, clock.dem_step, |k, memo, _| {
            memo.drag(u[k].velocity - v[k].0, |slip| drag_of_slip(f.grain_diameter, f.density, f.kinematic_viscosity, slip))
        });
        first = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// The memo gives the formula's bits, evaluating it only for a slip whose bits are new.
    #[test]
    fn memo_reuses_only_a_bit_equal_slip() {
        let calls = Cell::new(0);
        let of = |s: DVec3| {
            calls.set(calls.get() + 1);
            drag_of_slip(8e-4, 1000.0, 1.003e-6, s)
        };
        let mut memo = DragMemo::EMPTY;
        let slip = DVec3::new(0.03, -0.001, 0.0);
        for _ in 0..3 {
            assert_eq!(memo.drag(slip, of), drag_of_slip(8e-4, 1000.0, 1.003e-6, slip));
        }
        assert_eq!(calls.get(), 1);
        // −0 equals +0 as a value, but its drag has the other sign: evaluated anew.
        let negative_zero = DVec3::new(0.03, -0.001, -0.0);
        assert_eq!(memo.drag(negative_zero, of).z.to_bits(), (-0.0f64).to_bits());
        assert_eq!(calls.get(), 2);
        let mut empty = DragMemo::EMPTY;
        assert!(empty.drag(DVec3::NAN, |s| s).is_nan());
    }
}
