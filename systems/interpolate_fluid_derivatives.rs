//! `Interpolate` (scenes with lift or added mass): the velocity gradient and the fluid
//! acceleration Du/Dt = ∂u/∂t + (u·∇)u at every grain centre. The gradient differentiates the
//! sixth-order interpolants (`VelocityInterpolator::gradient`); ∂u/∂t is the change between the
//! last two frozen fields over the flow step between them (first order, and zero until the
//! first flow step). Cached like the velocity: computed again only for a new field or a grain
//! that moved farther than the tolerance. Runs before `interpolate_fluid`, which ends the
//! field's freshness.

use super::components::{FluidDerivativesAtParticle, Position};
use super::resources::{ActiveRows, FrozenFlow};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// `Interpolate`: the velocity gradient and Du/Dt at the grains that need them.
pub fn interpolate_fluid_derivatives(
    flow: Res<FrozenFlow>,
    active: Option<Res<ActiveRows>>,
    mut grains: Query<(&Position, &mut FluidDerivativesAtParticle)>,
) {
    let (fresh, tolerance2) = (flow.fresh, flow.tolerance * flow.tolerance);
    let f = &*flow;
    for (x, mut out) in grains.contiguous_iter_mut().expect("grain components are table-stored") {
        let out = out.bypass_change_detection();
        let update = |out: &mut FluidDerivativesAtParticle, x: &Position| {
            if !(fresh || (x.0 - out.at).length_squared() > tolerance2) {
                return;
            }
            let point = x.0.to_array();
            let g = f.interpolator.gradient(&f.u, &f.v, &f.w, point);
            let u = DVec3::from_array(f.interpolator.velocity(&f.u, &f.v, &f.w, point));
            let convective = DVec3::from_array(std::array::from_fn(|i| g[i][0] * u.x + g[i][1] * u.y + g[i][2] * u.z));
            let local = match &f.previous {
                Some([pu, pv, pw]) if f.flow_step > 0.0 => {
                    (u - DVec3::from_array(f.interpolator.velocity(pu, pv, pw, point))) / f.flow_step
                }
                _ => DVec3::ZERO,
            };
            *out = FluidDerivativesAtParticle { gradient: g, acceleration: local + convective, at: x.0 };
        };
        // An idle grain (not among the active rows) neither moved nor sees a new field.
        match ActiveRows::of(&active, x.len()) {
            Some(rows) => rows.iter().for_each(|&p| update(&mut out[p as usize], &x[p as usize])),
            None => out.par_iter_mut().zip(x.par_iter()).with_min_len(64).for_each(|(out, x)| update(out, x)),
        }
    }
}
