//! Zero every grain's force and torque before the force systems add to them.

use super::components::{Force, Torque};
use bevy_ecs::prelude::*;

pub fn reset_forces(mut grains: Query<(&mut Force, &mut Torque)>) {
    for (mut f, mut t) in &mut grains {
        f.0 = glam::DVec3::ZERO;
        t.0 = glam::DVec3::ZERO;
    }
}
