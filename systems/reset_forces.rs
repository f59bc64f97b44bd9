//! Zero every grain's force and torque before the force systems add to them.

use super::components::{Force, Torque};
use bevy_ecs::prelude::*;

/// `ParticleForces`, first: every force and torque to zero.
pub fn reset_forces(mut grains: Query<(&mut Force, &mut Torque)>) {
    for (mut f, mut t) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        f.bypass_change_detection().fill(Force::default());
        t.bypass_change_detection().fill(Torque::default());
    }
}
