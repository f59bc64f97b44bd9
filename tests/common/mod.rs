//! Helpers shared by the integration tests: scene text with the paper's grain and material.
#![allow(dead_code)]

use bedload::systems::simulation::Simulation;
use std::path::Path;

/// A scene with the paper's grain (d = 0.8 mm, ρ_s = 1161) and material (Y = 2.5e7 Pa,
/// ν = 0.45, μ = 0.6); `placement`, `extra` (more fields) and restitution as given.
pub fn scene(name: &str, domain: (f64, f64, f64), restitution: f64, placement: &str, extra: &str) -> String {
    format!(
        r#"Scene(
    name: "{name}",
    domain: Domain(lx: {}, ly: {}, lz: {}),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: {restitution}, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: {placement}),
    {extra}
)"#,
        domain.0, domain.1, domain.2
    )
}

pub fn build(text: &str) -> Simulation {
    Simulation::from_scene_text(text, Path::new("test.ron")).unwrap_or_else(|e| panic!("{e}"))
}

pub const RADIUS: f64 = 4e-4;

pub fn mass() -> f64 {
    1161.0 * std::f64::consts::PI / 6.0 * 8e-4f64.powi(3)
}
