//! `Interpolate`: the fluid velocity at every grain centre from the frozen flow, by
//! sixth-order Lagrange interpolation (PAPER.md; `coupling::interpolation`).

use super::components::{FluidAtParticle, Position};
use super::resources::FrozenFlow;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

pub fn interpolate_fluid(flow: Res<FrozenFlow>, mut grains: Query<(&Position, &mut FluidAtParticle)>) {
    let flow = &*flow;
    for (x, mut fluid) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        fluid.bypass_change_detection().par_iter_mut().zip(x.par_iter()).with_min_len(256).for_each(|(fluid, x)| {
            let [u, v, w] = flow.interpolator.velocity(&flow.u, &flow.v, &flow.w, x.0.to_array());
            fluid.0 = glam::DVec3::new(u, v, w);
        });
    }
}
