//! Velocity Verlet pieces (second order in Δt): a kick changes a rate by Δt × its
//! derivative, a drift moves a position at constant velocity.

use glam::DVec3;

#[inline(always)]
/// rate += Δt · inverse_inertia · load (called with ½Δt for a half kick).
pub fn kick(rate: &mut DVec3, load: DVec3, inverse_inertia: f64, dt: f64) {
    *rate += (dt * inverse_inertia) * load;
}

#[inline(always)]
/// position + Δt velocity.
pub fn drift(position: DVec3, velocity: DVec3, dt: f64) -> DVec3 {
    position + dt * velocity
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A harmonic oscillator integrated by kick–drift–kick: the phase error at t = 1 falls
    /// by 4 when Δt halves (second order).
    #[test]
    fn velocity_verlet_is_second_order() {
        let error = |steps: usize| {
            let dt = 1.0 / steps as f64;
            let (mut x, mut v) = (DVec3::X, DVec3::ZERO);
            let mut f = -x;
            for _ in 0..steps {
                kick(&mut v, f, 1.0, 0.5 * dt);
                x = drift(x, v, dt);
                f = -x;
                kick(&mut v, f, 1.0, 0.5 * dt);
            }
            (x.x - 1f64.cos()).abs()
        };
        let ratio = error(100) / error(200);
        assert!((ratio - 4.0).abs() < 0.05, "ratio {ratio}");
    }
}
