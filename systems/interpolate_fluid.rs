//! `Interpolate`: the fluid velocity at every grain centre from the frozen flow, by
//! sixth-order Lagrange interpolation (PAPER.md; `coupling::interpolation`). The field is
//! frozen over a flow step's substeps, so a grain is interpolated again only when the field is
//! new or the grain has moved farther than the scene's tolerance since it last was: on a
//! resting bed that skips almost every grain, and the error it allows is bounded by the
//! velocity gradient times the tolerance.

use super::components::{FluidAtParticle, Position};
use super::resources::{ActiveRows, FrozenFlow};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// `Interpolate`: the fluid velocity at the grains that need it.
pub fn interpolate_fluid(
    mut flow: ResMut<FrozenFlow>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&Position, &mut FluidAtParticle)>,
) {
    let flow = flow.bypass_change_detection();
    let (fresh, tolerance2) = (flow.fresh, flow.tolerance * flow.tolerance);
    let field = &*flow;
    let update = |fluid: &mut FluidAtParticle, x: &Position| {
        if fresh || (x.0 - fluid.at).length_squared() > tolerance2 {
            let [u, v, w] = field.interpolator.velocity(&field.u, &field.v, &field.w, x.0.to_array());
            fluid.velocity = glam::DVec3::new(u, v, w);
            fluid.at = x.0;
        }
    };
    for (x, mut fluid) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let fluid = fluid.bypass_change_detection();
        // An idle grain (not among the active rows) neither moved nor sees a new field.
        match ActiveRows::of(&active, x.len()) {
            Some(rows) => rows.iter().for_each(|&p| update(&mut fluid[p as usize], &x[p as usize])),
            None => fluid.par_iter_mut().zip(x.par_iter()).with_min_len(256).for_each(|(fluid, x)| update(fluid, x)),
        }
    }
    flow.fresh = false;
}
