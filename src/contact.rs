//! The Hertz–Mindlin contact law with LIGGGHTS damping and a Coulomb-truncated tangential
//! spring (González et al. 2016, Appendix 1, Eqs. 15–28). Plain, stateless functions: the
//! caller owns the contact history and passes it in and out.

use glam::DVec3;

/// Effective contact constants of one pair of materials (or of a grain against the wall).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairConstants {
    /// Y*, effective Young's modulus (Pa), Eq. 25.
    pub effective_youngs: f64,
    /// G*, effective shear modulus (Pa), LIGGGHTS's form of Eq. 26.
    pub effective_shear: f64,
    /// |B| = |ln e| / sqrt(ln² e + π²), Eq. 24.
    pub damping_factor: f64,
    /// μ_f, Coulomb friction coefficient, Eq. 17.
    pub friction: f64,
    /// Clip the normal force at zero so that it never turns attractive.
    pub clip_attractive_normal: bool,
}

/// Elastic and damping properties of one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialProperties {
    /// Y (Pa).
    pub youngs_modulus: f64,
    /// ν.
    pub poisson_ratio: f64,
    /// Normal restitution e.
    pub restitution: f64,
    /// Sliding friction μ.
    pub friction: f64,
}

/// B of Eq. 24, returned as its magnitude (B itself is negative for e < 1).
pub fn damping_factor(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let log_e = restitution.ln();
    -log_e / (log_e * log_e + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

impl PairConstants {
    /// Constants for two bodies of materials `a` and `b` (Eqs. 24–26). Restitution and friction
    /// are properties of the pair; with one material per scene we take the first body's.
    pub fn between(a: &MaterialProperties, b: &MaterialProperties, clip: bool) -> Self {
        let inv_y = (1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus;
        let shear_term = |m: &MaterialProperties| 2.0 * (2.0 - m.poisson_ratio) * (1.0 + m.poisson_ratio) / m.youngs_modulus;
        let inv_g = shear_term(a) + shear_term(b);
        PairConstants {
            effective_youngs: 1.0 / inv_y,
            effective_shear: 1.0 / inv_g,
            damping_factor: damping_factor(a.restitution),
            friction: a.friction,
            clip_attractive_normal: clip,
        }
    }
}

/// The coefficients of Eqs. 18–23 for one kind of pair (grain–grain, grain–hemisphere,
/// grain–wall), with everything that does not depend on the overlap folded in, so that a
/// contact costs two square roots: a = √(R* δ) and √a.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairCoefficients {
    /// R* (m), Eq. 27.
    pub effective_radius: f64,
    /// m* (kg), Eq. 28; the grain's own mass against a fixed body.
    pub effective_mass: f64,
    /// k_n = normal_stiffness · a with a = √(R* δ_n): (4/3) Y*, Eq. 18.
    pub normal_stiffness: f64,
    /// k_t = tangential_stiffness · a: 8 G*, Eq. 20.
    pub tangential_stiffness: f64,
    /// γ_n = normal_damping · √a: 2 √(5/6) |B| √(2 Y* m*), Eqs. 19 and 22.
    pub normal_damping: f64,
    /// γ_t = tangential_damping · √a: 2 √(5/6) |B| √(8 G* m*), Eqs. 21 and 23.
    pub tangential_damping: f64,
    /// Sliding friction μ of the pair.
    pub friction: f64,
    /// Clip the normal force at zero (no pull).
    pub clip_attractive_normal: bool,
}

impl PairCoefficients {
    /// The coefficients of a pair with R* and m*.
    pub fn new(constants: &PairConstants, effective_radius: f64, effective_mass: f64) -> Self {
        let scale = 2.0 * (5.0f64 / 6.0).sqrt() * constants.damping_factor;
        PairCoefficients {
            effective_radius,
            effective_mass,
            normal_stiffness: (4.0 / 3.0) * constants.effective_youngs,
            tangential_stiffness: 8.0 * constants.effective_shear,
            normal_damping: scale * (2.0 * constants.effective_youngs * effective_mass).sqrt(),
            tangential_damping: scale * (8.0 * constants.effective_shear * effective_mass).sqrt(),
            friction: constants.friction,
            clip_attractive_normal: constants.clip_attractive_normal,
        }
    }

    /// Two spheres of radii r₁, r₂ and masses m₁, m₂.
    pub fn spheres(constants: &PairConstants, r1: f64, m1: f64, r2: f64, m2: f64) -> Self {
        Self::new(constants, r1 * r2 / (r1 + r2), m1 * m2 / (m1 + m2))
    }

    /// A sphere against a fixed body of radius `r_fixed` (infinite for a plane).
    pub fn against_fixed(constants: &PairConstants, r: f64, m: f64, r_fixed: f64) -> Self {
        let effective_radius = if r_fixed.is_finite() { r * r_fixed / (r + r_fixed) } else { r };
        Self::new(constants, effective_radius, m)
    }
}

/// Where two bodies touch, seen from body i (the one the force acts on).
#[derive(Clone, Copy, Debug)]
pub struct ContactGeometry {
    /// Unit normal pointing from body j to body i.
    pub normal: DVec3,
    /// δ_n > 0, the normal overlap (m).
    pub overlap: f64,
    /// Velocity of i relative to j at the contact point, rotation included (m/s).
    pub relative_velocity: DVec3,
}

/// Force on body i.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// Normal part of the force on body i (N).
    pub normal_force: DVec3,
    /// Tangential part (N).
    pub tangential_force: DVec3,
    /// The scalar normal force F_n (positive is repulsive); for diagnostics and tests.
    pub normal_magnitude: f64,
}

/// Relative velocity at the contact point of i against j. `lever_i`, `lever_j` are the
/// distances from each centre to the contact point (c = R − δ_n/2 for spheres, after LIGGGHTS).
#[inline(always)]
pub fn contact_point_velocity(
    normal: DVec3,
    velocity_i: DVec3,
    velocity_j: DVec3,
    lever_i: f64,
    angular_i: DVec3,
    lever_j: f64,
    angular_j: DVec3,
) -> DVec3 {
    // The surface of i moves at v_i + ω_i × (−c_i n), that of j at v_j + ω_j × (c_j n).
    // Written so that swapping i and j (n → −n) negates the result bit for bit.
    velocity_i - velocity_j + normal.cross(lever_i * angular_i + lever_j * angular_j)
}

/// Evaluate Eqs. 15–23 for one contact. `history` is ξ, the accumulated tangential
/// displacement; it is advanced by v_t dt, projected onto the current tangent plane and
/// truncated at the Coulomb limit, as LIGGGHTS does.
#[inline(always)]
pub fn hertz_mindlin(geometry: &ContactGeometry, pair: &PairCoefficients, history: &mut DVec3, dt: f64) -> ContactForce {
    let n = geometry.normal;
    let contact_radius = (pair.effective_radius * geometry.overlap).sqrt();
    let root = contact_radius.sqrt();
    let normal_stiffness = pair.normal_stiffness * contact_radius;
    let tangential_stiffness = pair.tangential_stiffness * contact_radius;
    let normal_damping = pair.normal_damping * root;
    let tangential_damping = pair.tangential_damping * root;

    let normal_speed = geometry.relative_velocity.dot(n);
    let tangential_velocity = geometry.relative_velocity - normal_speed * n;

    // Eq. 16.
    let mut normal_magnitude = normal_stiffness * geometry.overlap - normal_damping * normal_speed;
    if pair.clip_attractive_normal && normal_magnitude < 0.0 {
        normal_magnitude = 0.0;
    }

    // Eq. 17 with history: ξ += v_t dt, kept in the tangent plane.
    let mut xi = *history + tangential_velocity * dt;
    xi -= xi.dot(n) * n;
    let shear_force = -tangential_stiffness * xi;
    let coulomb_limit = pair.friction * normal_magnitude.abs();
    let tangential_force;
    if shear_force.length_squared() > coulomb_limit * coulomb_limit {
        // Sliding: the spring is cut back to the Coulomb limit and damping is off.
        let scale = coulomb_limit / shear_force.length();
        tangential_force = shear_force * scale;
        xi = -tangential_force / tangential_stiffness;
    } else {
        tangential_force = shear_force - tangential_damping * tangential_velocity;
    }
    *history = xi;
    ContactForce { normal_force: normal_magnitude * n, tangential_force, normal_magnitude }
}

/// Hertz contact duration of an elastic impact at speed v: t_c = 2.868 (m*²/(R* Y*² v))^{1/5}.
pub fn hertz_contact_time(effective_mass: f64, effective_radius: f64, effective_youngs: f64, speed: f64) -> f64 {
    2.868 * (effective_mass * effective_mass / (effective_radius * effective_youngs * effective_youngs * speed)).powf(0.2)
}

/// Peak overlap of an elastic Hertz impact at speed v: δ_max = (15 m* v² / (16 Y* √R*))^{2/5}.
pub fn hertz_peak_overlap(effective_mass: f64, effective_radius: f64, effective_youngs: f64, speed: f64) -> f64 {
    (15.0 * effective_mass * speed * speed / (16.0 * effective_youngs * effective_radius.sqrt())).powf(0.4)
}

/// Peak force of an elastic Hertz impact: F_max = (4/3) Y* √R* δ_max^{3/2}.
pub fn hertz_peak_force(effective_mass: f64, effective_radius: f64, effective_youngs: f64, speed: f64) -> f64 {
    let peak = hertz_peak_overlap(effective_mass, effective_radius, effective_youngs, speed);
    (4.0 / 3.0) * effective_youngs * effective_radius.sqrt() * peak.powf(1.5)
}

/// Rayleigh wave time of a sphere, t_R = π R sqrt(ρ/G) / (0.1631 ν + 0.8766).
pub fn rayleigh_time(radius: f64, density: f64, youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    let shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio));
    std::f64::consts::PI * radius * (density / shear_modulus).sqrt() / (0.1631 * poisson_ratio + 0.8766)
}

/// Largest DEM step for which velocity Verlet stays stable through an impact at `speed`.
///
/// The tangent stiffness S_n = 2 Y* √(R* δ) is largest at the peak overlap; the damping ratio
/// of the LIGGGHTS law, ζ = sqrt(5/6) |B|, does not depend on δ. A damped oscillator of
/// frequency ω integrated explicitly is stable for ω Δt < 2 (sqrt(1 + ζ²) − ζ).
pub fn stable_step_limit(constants: &PairConstants, effective_mass: f64, effective_radius: f64, speed: f64) -> f64 {
    let peak = hertz_peak_overlap(effective_mass, effective_radius, constants.effective_youngs, speed);
    let stiffness = 2.0 * constants.effective_youngs * (effective_radius * peak).sqrt();
    let omega = (stiffness / effective_mass).sqrt();
    let zeta = (5.0f64 / 6.0).sqrt() * constants.damping_factor;
    2.0 / omega * ((1.0 + zeta * zeta).sqrt() - zeta)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_material(e: f64) -> MaterialProperties {
        MaterialProperties { youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: e, friction: 0.6 }
    }

    #[test]
    fn effective_moduli_match_the_lammps_peer_constants() {
        // shared/bench/lammps/contact.lmp: kn = 4/3 Y* = 2.089864e7, kt = 8 G* = 2.224694e7.
        let m = paper_material(0.01);
        let c = PairConstants::between(&m, &m, false);
        assert!(((4.0 / 3.0) * c.effective_youngs / 2.089864e7 - 1.0).abs() < 1e-6);
        assert!((8.0 * c.effective_shear / 2.224694e7 - 1.0).abs() < 1e-6);
        // γ_t/γ_n = sqrt(S_t/S_n) = sqrt(4G*/Y*) = 0.842424 (contact.lmp's xgt).
        assert!(((4.0 * c.effective_shear / c.effective_youngs).sqrt() - 0.842424).abs() < 1e-6);
    }

    #[test]
    fn damping_factor_limits() {
        assert_eq!(damping_factor(1.0), 0.0);
        // e = 0.01: ln e = −4.605170, B = −4.605170/sqrt(21.20759 + 9.86960) = −0.8260851.
        assert!((damping_factor(0.01) - 0.8260851).abs() < 1e-7);
    }

    #[test]
    fn sliding_contact_is_capped_at_coulomb_and_undamped() {
        let m = paper_material(0.5);
        let c = PairConstants::between(&m, &m, false);
        let g = ContactGeometry { normal: DVec3::Z, overlap: 1e-6, relative_velocity: DVec3::new(1.0, 0.0, 0.0) };
        let mut xi = DVec3::new(1e-3, 0.0, 0.0);
        let f = hertz_mindlin(&g, &PairCoefficients::new(&c, 4e-4, 3e-7), &mut xi, 1e-7);
        let fn_mag = f.normal_magnitude;
        assert!((f.tangential_force.length() - 0.6 * fn_mag).abs() < 1e-12 * fn_mag);
        assert!(f.tangential_force.x < 0.0);
        // ξ is reset so that the spring alone carries the Coulomb force.
        let kt = 8.0 * c.effective_shear * (4e-4f64 * 1e-6).sqrt();
        assert!((xi.x * kt + f.tangential_force.x).abs() < 1e-12 * fn_mag);
    }

    #[test]
    fn history_is_projected_onto_the_tangent_plane() {
        let m = paper_material(0.5);
        let c = PairConstants::between(&m, &m, false);
        let g = ContactGeometry { normal: DVec3::new(0.0, 0.6, 0.8), overlap: 1e-6, relative_velocity: DVec3::ZERO };
        let mut xi = DVec3::new(0.0, 1e-9, 1e-9);
        hertz_mindlin(&g, &PairCoefficients::new(&c, 4e-4, 3e-7), &mut xi, 1e-7);
        assert!(xi.dot(g.normal).abs() < 1e-24);
    }

    #[test]
    fn swapping_bodies_negates_the_force_exactly() {
        let m = paper_material(0.3);
        let c = PairConstants::between(&m, &m, false);
        let n = DVec3::new(0.3, -0.4, 0.5).normalize();
        let (vi, vj) = (DVec3::new(0.1, 0.02, -0.03), DVec3::new(-0.05, 0.01, 0.2));
        let (wi, wj) = (DVec3::new(10.0, -3.0, 2.0), DVec3::new(-1.0, 4.0, 7.0));
        let (ci, cj) = (3.99e-4, 3.98e-4);
        let vij = contact_point_velocity(n, vi, vj, ci, wi, cj, wj);
        let vji = contact_point_velocity(-n, vj, vi, cj, wj, ci, wi);
        assert_eq!(vij, -vji);
        let gi = ContactGeometry { normal: n, overlap: 2e-6, relative_velocity: vij };
        let gj = ContactGeometry { normal: -n, relative_velocity: vji, ..gi };
        let (mut hi, mut hj) = (DVec3::new(1e-9, 2e-9, 0.0), DVec3::new(-1e-9, -2e-9, 0.0));
        let pair = PairCoefficients::new(&c, 2e-4, 1.5e-7);
        let fi = hertz_mindlin(&gi, &pair, &mut hi, 5e-7);
        let fj = hertz_mindlin(&gj, &pair, &mut hj, 5e-7);
        assert_eq!(fi.normal_force, -fj.normal_force);
        assert_eq!(fi.tangential_force, -fj.tangential_force);
        assert_eq!(hi, -hj);
    }

    /// The folded coefficients give Eqs. 18–23 as written: γ = 2 √(5/6) |B| √(S m*).
    #[test]
    fn folded_coefficients_match_the_equations() {
        let c = PairConstants::between(&paper_material(0.01), &paper_material(0.01), false);
        let (r, m, overlap) = (2e-4, 1.5e-7, 3e-6);
        let p = PairCoefficients::new(&c, r, m);
        let a = (r * overlap).sqrt();
        let (sn, st) = (2.0 * c.effective_youngs * a, 8.0 * c.effective_shear * a);
        let beta = -c.damping_factor;
        let gamma_n = -2.0 * (5.0f64 / 6.0).sqrt() * beta * (sn * m).sqrt();
        let gamma_t = -2.0 * (5.0f64 / 6.0).sqrt() * beta * (st * m).sqrt();
        assert!((p.normal_damping * a.sqrt() / gamma_n - 1.0).abs() < 1e-14);
        assert!((p.tangential_damping * a.sqrt() / gamma_t - 1.0).abs() < 1e-14);
        let g = ContactGeometry { normal: DVec3::Z, overlap, relative_velocity: DVec3::new(0.0, 0.0, -0.1) };
        let f = hertz_mindlin(&g, &p, &mut DVec3::default(), 1e-7);
        let expected = (4.0 / 3.0) * c.effective_youngs * a * overlap + gamma_n * 0.1;
        assert!((f.normal_magnitude / expected - 1.0).abs() < 1e-14);
    }

    #[test]
    fn stability_limit_shrinks_with_damping_and_speed() {
        let a = PairConstants::between(&paper_material(0.9), &paper_material(0.9), false);
        let b = PairConstants::between(&paper_material(0.01), &paper_material(0.01), false);
        assert!(stable_step_limit(&b, 1.5e-7, 2e-4, 1.0) < stable_step_limit(&a, 1.5e-7, 2e-4, 1.0));
        assert!(stable_step_limit(&a, 1.5e-7, 2e-4, 1.0) < stable_step_limit(&a, 1.5e-7, 2e-4, 0.1));
    }
}
