//! A uniform force per unit mass on every grain, F = m a (scene: `BodyAcceleration((ax, ay, az))`).

use super::components::{Force, Mass};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// The acceleration of `ForceSpec::BodyAcceleration`.
#[derive(Resource, Clone, Copy, Debug)]
pub struct BodyAcceleration(pub DVec3);

pub fn body_acceleration(acceleration: Res<BodyAcceleration>, mut grains: Query<(&mut Force, &Mass)>) {
    let a = acceleration.0;
    for (mut f, m) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        f.bypass_change_detection().par_iter_mut().zip(m.par_iter()).with_min_len(1024).for_each(|(f, m)| f.0 += m.mass * a);
    }
}
