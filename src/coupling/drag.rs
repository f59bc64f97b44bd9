//! The drag of a sphere in the fluid (PAPER.md Eqs. 4–5): F = ½ ρ_f C_D A |u_f − v_p| (u_f − v_p),
//! A = π d²/4, C_D = 24/Re_p (1 + 0.15 Re_p^0.697), Re_p = d |u_f − v_p| / ν.
//!
//! The exponent is PAPER.md's 0.697; Schiller & Naumann's correlation is usually quoted with
//! 0.687. The two differ by under 1 % in C_D for Re_p ≤ 10 (the paper's grains).

use glam::DVec3;
use std::sync::LazyLock;

/// The exponent of Eq. 5 as PAPER.md gives it.
pub const DRAG_EXPONENT: f64 = 0.697;

/// C_D(Re_p) of Eq. 5.
pub fn drag_coefficient(reynolds: f64) -> f64 {
    24.0 / reynolds * (1.0 + 0.15 * reynolds_power(reynolds))
}

/// Re^0.697 to within a few units in the last place of `powf`, at a fraction of its cost: every
/// moving grain needs it at every DEM step, where `powf` was a tenth of the step.
///
/// Re = m 2^e with m in [1, 2), so Re^a = (2^e)^a c^a (1 + u)^a, where c is the centre of m's
/// 32nd of [1, 2) and u = (m − c)/c lies within ±1/65. The binomial series of (1 + u)^a to u^8
/// leaves under 1e-18 out (the u^9 term: |C(a, 9)| 65^-9 = 3e-19). (2^e)^a and c^a are tabled
/// from `powf`; exponents outside the table, zero, subnormals and non-finite values go to
/// `powf` itself.
pub fn reynolds_power(reynolds: f64) -> f64 {
    static TABLE: LazyLock<PowerTable> = LazyLock::new(|| PowerTable::new(DRAG_EXPONENT));
    TABLE.power(reynolds)
}

/// The tables of `reynolds_power` for an exponent a.
struct PowerTable {
    exponent: f64,
    /// (2^e)^a for e = `LOWEST` … `LOWEST` + 127.
    binary: [f64; 128],
    /// c, 1/c and c^a at the centre c of each 32nd of [1, 2).
    centres: [(f64, f64, f64); 32],
    /// C(a, k), k = 1 … 8.
    series: [f64; 8],
}

impl PowerTable {
    const LOWEST: i64 = -64;

    fn new(a: f64) -> PowerTable {
        // powf of 2^e itself: a e rounded first would be off by up to 20 units at |e| = 64.
        let binary = std::array::from_fn(|i| 2f64.powi((i as i64 + Self::LOWEST) as i32).powf(a));
        let centres = std::array::from_fn(|j| {
            let c = 1.0 + (j as f64 + 0.5) / 32.0;
            (c, 1.0 / c, c.powf(a))
        });
        let mut series = [0.0; 8];
        let mut term = 1.0;
        for (k, s) in series.iter_mut().enumerate() {
            term *= (a - k as f64) / (k + 1) as f64;
            *s = term;
        }
        PowerTable { exponent: a, binary, centres, series }
    }

    #[inline]
    fn power(&self, x: f64) -> f64 {
        let bits = x.to_bits();
        let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
        let row = e - Self::LOWEST;
        if !(0..128).contains(&row) || x <= 0.0 {
            return x.powf(self.exponent);
        }
        let m = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
        let (centre, inverse_centre, centre_power) = self.centres[((bits >> 47) & 31) as usize];
        let u = (m - centre) * inverse_centre;
        let b = &self.series;
        let series = b[0] + u * (b[1] + u * (b[2] + u * (b[3] + u * (b[4] + u * (b[5] + u * (b[6] + u * b[7]))))));
        self.binary[row as usize] * centre_power * (1.0 + u * series)
    }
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
    3.0 * std::f64::consts::PI * fluid_density * viscosity * diameter * (1.0 + 0.15 * reynolds_power(reynolds)) * slip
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

    /// `reynolds_power` against `powf` over Re from 1e-21 to 1e21 (a million values spread
    /// evenly in log Re, and every 32nd's edges), within 4 units in the last place; outside
    /// the table, and at 0, it is `powf` itself.
    #[test]
    fn the_tabled_power_is_powf_to_a_few_units_in_the_last_place() {
        let ulp = |y: f64| f64::from_bits(y.to_bits() + 1) - y;
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let (fast, exact) = (reynolds_power(x), x.powf(DRAG_EXPONENT));
            worst = worst.max((fast - exact).abs() / ulp(exact));
        };
        for i in 0..1_000_000 {
            check(10f64.powf(-21.0 + 42.0 * i as f64 / 1e6));
        }
        for e in -64..64 {
            for j in 0..=32 {
                let m = 1.0 + j as f64 / 32.0;
                for x in [m, f64::from_bits(m.to_bits() - 1), f64::from_bits(m.to_bits() + 1)] {
                    check(x * 2f64.powi(e));
                }
            }
        }
        assert!(worst <= 4.0, "{worst} units in the last place");
        for x in [0.0, 1e-30, 1e30, 5e-324, f64::INFINITY] {
            assert_eq!(reynolds_power(x).to_bits(), x.powf(DRAG_EXPONENT).to_bits(), "{x}");
        }
        assert!(reynolds_power(f64::NAN).is_nan());
    }
}
