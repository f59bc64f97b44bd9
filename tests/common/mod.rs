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

/// Every dataset of an HDF5 file as bits, by path (wall times left out).
pub fn datasets(path: &Path) -> std::collections::BTreeMap<String, Vec<u64>> {
    fn visit(group: &hdf5::Group, prefix: &str, out: &mut std::collections::BTreeMap<String, Vec<u64>>) {
        for name in group.member_names().unwrap() {
            let full = format!("{prefix}/{name}");
            if let Ok(g) = group.group(&name) {
                visit(&g, &full, out);
            } else if !name.contains("wall_seconds") {
                let d = group.dataset(&name).unwrap();
                // Every dataset must read, as floats or as counts: one that fails must not
                // compare equal as empty.
                let values: Vec<u64> = match d.read_raw::<f64>() {
                    Ok(v) => v.iter().map(|x| x.to_bits()).collect(),
                    Err(_) => d.read_raw::<u64>().unwrap_or_else(|e| panic!("{full} cannot be read: {e}")),
                };
                out.insert(full, values);
            }
        }
    }
    let file = hdf5::File::open(path).unwrap();
    let mut out = Default::default();
    visit(&file, "", &mut out);
    out
}

/// Two run files hold the same datasets with the same bits, among them `expected`.
pub fn same_datasets(a: &Path, b: &Path, expected: &[&str]) {
    let (a, b) = (datasets(a), datasets(b));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, values) in &a {
        let other = &b[name];
        let first = values.iter().zip(other).position(|(x, y)| x != y);
        assert!(values == other, "{name} differs: lengths {} and {}, first difference at {first:?}", values.len(), other.len());
    }
    for &name in expected {
        assert!(a.contains_key(name), "{name} missing: the test would not see it");
    }
}

/// The tiny coupled scene without gravity, from 0.5 s on, with `time.until_stationary` over
/// `span` seconds (at most 20 s) and Young's modulus `youngs_modulus`: its 30 grains float with
/// the laminar flow, all moving, each crossing the control plane every ~0.1 s, so the rule holds
/// from the first sample once four windows of 1 s exist. A softer material lengthens the
/// contact time, and with it the DEM step, so that 5 s of flow cost little.
pub fn floating_scene(youngs_modulus: &str, span: f64) -> String {
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap();
    let text = text
        .replace("youngs_modulus: 2.5e7", &format!("youngs_modulus: {youngs_modulus}"))
        .replace("field_interval: 0.01,", "statistics_from: 0.5,")
        .replace("forces: [Gravity, Drag]", "forces: [Drag]")
        .replace("duration: 0.02,", &format!("duration: 20.0, until_stationary: Some(UntilStationary(span: {span})),"))
        .replace("series_interval: 0.001", "series_interval: 0.01");
    for changed in [
        &format!("youngs_modulus: {youngs_modulus},") as &str,
        "statistics_from: 0.5",
        "[Drag]",
        "until_stationary",
        "series_interval: 0.01",
    ] {
        assert!(text.contains(changed), "{changed}");
    }
    text
}
