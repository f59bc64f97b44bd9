//! The drag of a sphere in the fluid (PAPER.md Eqs. 4–5): F = ½ ρ_f C_D A |u_f − v_p| (u_f − v_p),
//! A = π d²/4, C_D = 24/Re_p (1 + 0.15 Re_p^0.697), Re_p = d |u_f − v_p| / ν.
//!
//! The exponent is PAPER.md's 0.697; Schiller & Naumann's correlation is usually quoted with
//! 0.687. The two differ by under 1 % in C_D for Re_p ≤ 10 (the paper's grains).

use glam::DVec3;

/// The exponent of Eq. 5 as PAPER.md gives it.
pub const DRAG_EXPONENT: f64 = 0.697;

/// C_D(Re_p) of Eq. 5.
pub fn drag_coefficient(reynolds: f64) -> f64 {
    24.0 / reynolds * (1.0 + 0.15 * reynolds.powf(DRAG_EXPONENT))
}

/// The drag force (N) on a sphere of diameter d moving at `v_p` in fluid moving at `u_f`.
/// Written as 3πμd (1 + 0.15 Re_p^0.697)(u_f − v_p), which equals Eq. 4's term and stays finite
/// at zero slip.
pub fn drag_force(diameter: f64, fluid_density: f64, viscosity: f64, u_f: DVec3, v_p: DVec3) -> DVec3 {
    drag_of_slip(diameter, fluid_density, viscosity, u_f - v_p)
}

/// The drag force (N) at slip velocity u_f − v_p: a function of the slip alone.
pub fn drag_of_slip(diameter: f64, fluid_density: f64, viscosity: f64, slip: DVec3) -> DVec3 {
    let reynolds = diameter * slip.length() / viscosity;
    3.0 * std::f64::consts::PI * fluid_density * viscosity * diameter * (1.0 + 0.15 * reynolds.powf(DRAG_EXPONENT)) * slip
}

/// The settling speed w_s at which drag balances (ρ_p − ρ_f) ∀ g in still fluid, solved by
/// bisection on the balance (the independent answer of issue 4's settling test).
pub fn terminal_velocity(diameter: f64, particle_density: f64, fluid_density: f64, viscosity: f64, gravity: f64) -> f64 {
    let volume = std::f64::consts::PI / 6.0 * diameter.powi(3);
    let weight = (particle_density - fluid_density) * volume * gravity;
    let area = std::f64::consts::PI / 4.0 * diameter * diameter;
    // Drag grows with the settling speed: its balance with the weight is the root.
    let drag = |w: f64| 0.5 * fluid_density * drag_coefficient(diameter * w / viscosity) * area * w * w;
    crate::analysis::special::increasing_root(drag, weight)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 4's form ½ρ C_D A |s| s equals the Stokes-corrected form, and Stokes' law is the
    /// small-Re_p limit.
    #[test]
    fn drag_matches_eq_4_and_stokes() {
        let (d, rho, nu) = (8e-4, 1000.0, 1.003e-6);
        for speed in [1e-4, 0.01, 0.05] {
            let slip = DVec3::new(speed, -0.3 * speed, 0.1 * speed);
            let f = drag_force(d, rho, nu, slip, DVec3::ZERO);
            let re = d * slip.length() / nu;
            let eq4 = 0.5 * rho * drag_coefficient(re) * std::f64::consts::PI / 4.0 * d * d * slip.length() * slip;
            assert!((f - eq4).length() < 1e-12 * eq4.length());
        }
        let slow = DVec3::new(1e-13, 0.0, 0.0);
        let stokes = 3.0 * std::f64::consts::PI * rho * nu * d * slow;
        assert!((drag_force(d, rho, nu, slow, DVec3::ZERO) - stokes).length() < 1e-6 * stokes.length());
    }

    /// The paper's grain (d = 0.8 mm, ρ_s = 1161) settles at a speed where the balance holds.
    #[test]
    fn terminal_velocity_balances_weight() {
        let (d, rho_s, rho, nu, g) = (8e-4, 1161.0, 1000.0, 1.003e-6, 9.81);
        let w = terminal_velocity(d, rho_s, rho, nu, g);
        let drag = drag_force(d, rho, nu, DVec3::ZERO, DVec3::new(0.0, 0.0, -w)).z;
        let weight = (rho_s - rho) * std::f64::consts::PI / 6.0 * d.powi(3) * g;
        assert!((drag / weight - 1.0).abs() < 1e-12, "{drag} vs {weight}");
        // Below Stokes' speed, by the inertial correction at Re_p ≈ 20 (0.0253 m/s measured,
        // Stokes 0.0560 m/s).
        let stokes = (rho_s - rho) * g * d * d / (18.0 * rho * nu);
        assert!(w < stokes && w > 0.3 * stokes, "w_s {w}, Stokes {stokes}");
    }

    /// Values computed outside the code (Python, float64, issue 14): C_D(10) from Eq. 5 with
    /// 0.697, and the paper's grain's settling speed from a bisection of ½ρ C_D A w² = Δρ ∀ g
    /// written independently (200 halvings of [1e-9, 1] m/s).
    #[test]
    fn drag_constants_match_values_computed_outside_the_code() {
        assert!((drag_coefficient(10.0) - 4.191853505924169).abs() < 1e-12, "{}", drag_coefficient(10.0));
        let w = terminal_velocity(8e-4, 1161.0, 1000.0, 1.003e-6, 9.81);
        assert!((w - 0.025259502561757134).abs() < 1e-12, "w_s = {w}");
    }
}
