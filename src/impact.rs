//! Single-contact experiments with the real contact law and integrator, outside the ECS:
//! a grain hitting the wall head-on, or two grains hitting each other. Used by the tests
//! and by `bedload bench` for restitution error against Δt_p.

use crate::contact::{contact_point_velocity, hertz_mindlin, ContactGeometry, PairCoefficients, PairConstants};
use crate::integrate::{drift, kick};
use glam::DVec3;

/// What one impact did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactResult {
    /// Outgoing over incoming normal speed.
    pub restitution: f64,
    /// Time from first touch to separation (s).
    pub duration: f64,
    /// Largest overlap (m).
    pub peak_overlap: f64,
    /// Largest normal force (N).
    pub peak_force: f64,
    /// Steps spent in contact.
    pub steps_in_contact: u64,
}

/// A sphere (radius, mass) hits a fixed body head-on at `speed`, with no gravity. For the
/// wall, pass `effective_radius = radius` and `effective_mass = mass`; for two equal grains
/// hitting each other symmetrically, R* = R/2 and m* = m/2 (the relative motion is that
/// of one body of mass m* against a fixed one).
/// `predict_velocity` as in the scene's contact settings.
pub fn head_on_impact(
    constants: &PairConstants,
    effective_radius: f64,
    effective_mass: f64,
    speed: f64,
    dt: f64,
    predict_velocity: bool,
) -> ImpactResult {
    // Start exactly touching, approaching; the gap coordinate is the overlap's negative.
    let mut overlap = 0.0f64;
    let mut velocity = -speed; // rate of change of the separation
    let mut history = DVec3::ZERO;
    let pair = PairCoefficients::new(constants, effective_radius, effective_mass);
    let force_at = |overlap: f64, velocity: f64, history: &mut DVec3| -> f64 {
        if overlap <= 0.0 {
            *history = DVec3::ZERO;
            return 0.0;
        }
        let geometry = ContactGeometry {
            normal: DVec3::Z,
            overlap,
            relative_velocity: contact_point_velocity(
                DVec3::Z,
                DVec3::new(0.0, 0.0, velocity),
                DVec3::ZERO,
                0.0,
                DVec3::ZERO,
                0.0,
                DVec3::ZERO,
            ),
        };
        hertz_mindlin(&geometry, &pair, history, dt).normal_force.z
    };
    let mut force = 0.0;
    let (mut peak_overlap, mut peak_force, mut steps) = (0.0f64, 0.0f64, 0u64);
    // Enough steps for a contact many times the elastic duration.
    let limit = (1000.0 * crate::contact::hertz_contact_time(effective_mass, effective_radius, constants.effective_youngs, speed) / dt)
        as u64
        + 1000;
    loop {
        let mut v = DVec3::new(0.0, 0.0, velocity);
        kick(&mut v, DVec3::new(0.0, 0.0, force), 1.0 / effective_mass, 0.5 * dt);
        let gap = drift(DVec3::new(0.0, 0.0, -overlap), v, dt);
        overlap = -gap.z;
        let damping_velocity = if predict_velocity { v.z + 0.5 * dt * force / effective_mass } else { v.z };
        force = force_at(overlap, damping_velocity, &mut history);
        kick(&mut v, DVec3::new(0.0, 0.0, force), 1.0 / effective_mass, 0.5 * dt);
        velocity = v.z;
        steps += 1;
        peak_overlap = peak_overlap.max(overlap);
        peak_force = peak_force.max(force);
        if overlap <= 0.0 || steps > limit {
            break;
        }
    }
    ImpactResult { restitution: velocity / speed, duration: steps as f64 * dt, peak_overlap, peak_force, steps_in_contact: steps }
}
