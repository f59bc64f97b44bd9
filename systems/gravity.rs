//! Gravity with buoyancy: (ρ_p − ρ_f) ∀_p g = m (1 − ρ_f/ρ_p) g (PAPER.md Eq. 4, first term).

use super::components::{Force, Mass};
use super::resources::DemParameters;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

pub fn gravity(parameters: Res<DemParameters>, mut grains: Query<(&mut Force, &Mass)>) {
    let g = parameters.buoyant_gravity;
    for (mut f, m) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        f.bypass_change_detection().par_iter_mut().zip(m.par_iter()).with_min_len(1024).for_each(|(f, m)| f.0 += m.mass * g);
    }
}
