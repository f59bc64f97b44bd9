//! Added mass: the fluid a sphere drags along when its velocity changes relative to the fluid's,
//! F_A = C_M ρ_f ∀_p (Du_f/Dt − dv_p/dt) with C_M = 1/2 (Maxey & Riley 1983, Phys. Fluids 26,
//! 883; Auton, Hunt & Prud'homme 1988, J. Fluid Mech. 197, 241, for the Du/Dt form).
//!
//! The term holds the grain's own acceleration, so an explicit force lagging it is unstable
//! when m_A ≳ m (light grains; PAPER.md's are 1.01–1.35 times water). It is solved instead:
//! with F the sum of every other force on the grain (contacts included),
//! m dv/dt = F + m_A (Du/Dt − dv/dt)  ⇒  F_A = m_A/(m + m_A) (m Du/Dt − F),
//! which gives dv/dt = (F + m_A Du/Dt)/(m + m_A) exactly.

use glam::DVec3;

/// C_M of a sphere.
pub const ADDED_MASS_COEFFICIENT: f64 = 0.5;

/// The added mass m_A = C_M ρ_f ∀_p (kg) of a sphere of diameter d.
pub fn added_mass(diameter: f64, fluid_density: f64) -> f64 {
    ADDED_MASS_COEFFICIENT * fluid_density * std::f64::consts::PI / 6.0 * diameter.powi(3)
}

/// The added-mass force (N) on a grain of mass `mass` with added mass `added`, under the other
/// forces `others` (N), in fluid accelerating at `fluid_acceleration` (Du/Dt, m/s²).
pub fn added_mass_force(mass: f64, added: f64, fluid_acceleration: DVec3, others: DVec3) -> DVec3 {
    added / (mass + added) * (mass * fluid_acceleration - others)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The resulting acceleration solves m a = F + m_A (A − a) for any F and A.
    #[test]
    fn the_solved_force_gives_the_added_mass_equation() {
        let (m, ma) = (3.1e-7, added_mass(8e-4, 1000.0));
        assert!((ma - 0.5 * 1000.0 * std::f64::consts::PI / 6.0 * 5.12e-10).abs() < 1e-22);
        let (f, a_fluid) = (DVec3::new(1e-6, -2e-6, 3e-7), DVec3::new(0.4, 0.0, -0.1));
        let a = (f + added_mass_force(m, ma, a_fluid, f)) / m;
        let residual = m * a - (f + ma * (a_fluid - a));
        assert!(residual.length() < 1e-20, "{residual:?}");
        // Still fluid, gravity only: a = (ρ_p − ρ_f) g ∀ / (m + m_A) = g (s − 1)/(s + C_M).
        let s = 1.161;
        let volume = std::f64::consts::PI / 6.0 * 5.12e-10;
        let (m, ma) = (s * 1000.0 * volume, added_mass(8e-4, 1000.0));
        let weight = DVec3::new(0.0, 0.0, -(s - 1.0) * 1000.0 * volume * 9.81);
        let a = (weight + added_mass_force(m, ma, DVec3::ZERO, weight)) / m;
        assert!((a.z + 9.81 * (s - 1.0) / (s + 0.5)).abs() < 1e-12, "{}", a.z);
    }
}
