//! Shear-induced lift on a sphere: Saffman's force (Saffman 1965, J. Fluid Mech. 22, 385, with
//! the 1968 corrigendum) with Mei's correction for finite particle Reynolds number (Mei 1992,
//! Int. J. Multiphase Flow 18, 145), as written by Crowe, Schwarzkopf, Sommerfeld & Tsuji,
//! "Multiphase Flows with Droplets and Particles" (2nd ed., 2011, §4.3):
//!
//!   F_L = 1.61 d² (μ ρ_f)^½ |ω|^(−½) [(u_f − v_p) × ω] · f(Re_p, β)
//!   f = (1 − 0.3314 β^½) e^(−Re_p/10) + 0.3314 β^½      (Re_p ≤ 40)
//!   f = 0.0524 (β Re_p)^½                               (Re_p > 40)
//!   Re_p = d |u_f − v_p| / ν,  Re_s = d² |ω| / ν,  β = Re_s / (2 Re_p)
//!
//! with ω = ∇ × u_f at the grain centre. PAPER.md neglects it (an order of magnitude below the
//! drag at its Re_s); the engine offers it as the `Lift` plug-in.

use glam::DVec3;

/// Mei's ratio of the lift coefficient to Saffman's, f(Re_p, β).
pub fn mei_correction(particle_reynolds: f64, shear_ratio: f64) -> f64 {
    let root_beta = shear_ratio.sqrt();
    if particle_reynolds <= 40.0 {
        (1.0 - 0.3314 * root_beta) * (-particle_reynolds / 10.0).exp() + 0.3314 * root_beta
    } else {
        0.0524 * (shear_ratio * particle_reynolds).sqrt()
    }
}

/// The Saffman–Mei lift (N) on a sphere of diameter d at `v_p` in fluid at `u_f` with vorticity
/// `vorticity`; zero without slip or without vorticity.
pub fn lift_force(diameter: f64, fluid_density: f64, viscosity: f64, u_f: DVec3, v_p: DVec3, vorticity: DVec3) -> DVec3 {
    let slip = u_f - v_p;
    let (speed, spin) = (slip.length(), vorticity.length());
    if speed == 0.0 || spin == 0.0 {
        return DVec3::ZERO;
    }
    let particle_reynolds = diameter * speed / viscosity;
    let shear_reynolds = diameter * diameter * spin / viscosity;
    let dynamic_viscosity = viscosity * fluid_density;
    let f = mei_correction(particle_reynolds, 0.5 * shear_reynolds / particle_reynolds);
    1.61 * diameter * diameter * (dynamic_viscosity * fluid_density).sqrt() / spin.sqrt() * f * slip.cross(vorticity)
}

/// The vorticity ∇ × u of a velocity gradient g[i][k] = ∂u_i/∂x_k.
pub fn vorticity(g: &[[f64; 3]; 3]) -> DVec3 {
    DVec3::new(g[2][1] - g[1][2], g[0][2] - g[2][0], g[1][0] - g[0][1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mei_correction_by_hand() {
        // Saffman's own regime: β → ∞ is outside; at β = 1 and Re_p → 0, f → 1.
        assert!((mei_correction(0.0, 1.0) - 1.0).abs() < 1e-15);
        // f(Re_p, β) by hand: Re_p = 5, β = 0.25: (1 − 0.1657) e^(−0.5) + 0.1657.
        let hand = (1.0 - 0.3314 * 0.5) * (-0.5f64).exp() + 0.3314 * 0.5;
        assert!((mei_correction(5.0, 0.25) - hand).abs() < 1e-15);
        // Above Re_p = 40, Mei's second fit (it does not join the first continuously: 0.121
        // below and 0.105 above at β = 0.1).
        assert!((mei_correction(100.0, 0.1) - 0.0524 * 10f64.sqrt()).abs() < 1e-15);
    }

    /// A grain lagging a shear flow u = (G z, 0, 0): ω = (0, G, 0), lift upwards, of the
    /// magnitude of the formula computed by hand.
    #[test]
    fn a_grain_lagging_a_shear_flow_is_lifted_up() {
        let (d, rho, nu) = (8e-4, 1000.0, 1.003e-6);
        let (g, u) = (20.0, 0.02);
        let grad = [[0.0, 0.0, g], [0.0; 3], [0.0; 3]];
        let omega = vorticity(&grad);
        assert_eq!(omega, DVec3::new(0.0, g, 0.0));
        let f = lift_force(d, rho, nu, DVec3::new(u, 0.0, 0.0), DVec3::ZERO, omega);
        let (re_p, re_s) = (d * u / nu, d * d * g / nu);
        let hand = 1.61 * d * d * (nu * rho * rho).sqrt() * g.sqrt() * u * mei_correction(re_p, re_s / (2.0 * re_p));
        assert!(f.x == 0.0 && f.y == 0.0 && f.z > 0.0);
        assert!((f.z - hand).abs() < 1e-14 * hand, "{} vs {hand}", f.z);
        // A grain leading the flow is pushed down; no slip, no lift.
        assert!(lift_force(d, rho, nu, DVec3::ZERO, DVec3::new(u, 0.0, 0.0), omega).z < 0.0);
        assert_eq!(lift_force(d, rho, nu, DVec3::X, DVec3::X, omega), DVec3::ZERO);
        assert_eq!(lift_force(d, rho, nu, DVec3::X, DVec3::ZERO, DVec3::ZERO), DVec3::ZERO);
    }
}
