//! The dimensionless numbers of a bedload case (PAPER.md Table 1 and Eqs. 6–7), one function
//! each, shared by `bedload check`, `bedload analyze` and the tests.

/// Bulk Reynolds number Re = U h / ν.
pub fn reynolds(bulk_velocity: f64, depth: f64, kinematic_viscosity: f64) -> f64 {
    bulk_velocity * depth / kinematic_viscosity
}

/// Froude number Fr = U / √(g h).
pub fn froude(bulk_velocity: f64, gravity: f64, depth: f64) -> f64 {
    bulk_velocity / (gravity * depth).sqrt()
}

/// Stokes number St = ρ_s d² U / (18 ρ_f ν h) (PAPER.md Eq. 7): the grain's relaxation time
/// over the flow's time scale h/U.
pub fn stokes(grain_density: f64, diameter: f64, bulk_velocity: f64, fluid_density: f64, kinematic_viscosity: f64, depth: f64) -> f64 {
    grain_density * diameter * diameter * bulk_velocity / (18.0 * fluid_density * kinematic_viscosity * depth)
}

/// Shields number θ = ρ_f u*² / ((ρ_s − ρ_f) g d) (PAPER.md Eq. 6).
pub fn shields(friction_velocity: f64, fluid_density: f64, grain_density: f64, gravity: f64, diameter: f64) -> f64 {
    fluid_density * friction_velocity * friction_velocity / ((grain_density - fluid_density) * gravity * diameter)
}

/// Particle Reynolds number Re_p* = u* d / ν.
pub fn particle_reynolds(friction_velocity: f64, diameter: f64, kinematic_viscosity: f64) -> f64 {
    friction_velocity * diameter / kinematic_viscosity
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PAPER.md Table 1 and 2 by hand: d = 0.8 mm, ρ_f = 1000, ν = 1e-6, g = 9.81, h = 0.04 m,
    /// U = 0.091 m/s; case 4 (ρ_s = 1161 kg/m³) at u* = 0.0081 m/s.
    #[test]
    fn the_papers_numbers() {
        let (d, rho_f, nu, g, h, u) = (8e-4, 1000.0, 1e-6, 9.81, 0.04, 0.091);
        assert!((reynolds(u, h, nu) - 3640.0).abs() < 1e-9);
        assert!((froude(u, g, h) - 0.091 / (9.81f64 * 0.04).sqrt()).abs() < 1e-15);
        // 1161 × 6.4e-7 × 0.091 / (18 × 1000 × 1e-6 × 0.04) = 0.093912
        assert!((stokes(1161.0, d, u, rho_f, nu, h) - 0.093912).abs() < 1e-12);
        // 1000 × 0.0081² / (161 × 9.81 × 8e-4) = 0.0519260
        assert!((shields(0.0081, rho_f, 1161.0, g, d) - 0.051926036).abs() < 1e-9);
        assert!((particle_reynolds(0.0081, d, nu) - 6.48).abs() < 1e-12);
    }
}
