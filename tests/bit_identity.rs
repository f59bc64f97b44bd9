//! The final state of five shipped scenes, as hashes of their bits (issue 10: the plugin
//! redesign must not change one bit). A later change of arithmetic updates these hashes and
//! says so in its commit.
//!
//! Grains: positions, velocities and angular velocities in scene order, at the end of the
//! scene's duration (what the closing snapshot holds). Flow: the velocity field of the final
//! step (what the closing field holds).

use bedload::systems::simulation::Simulation;

use std::path::Path;

/// FNV-1a over the bits of the values.
fn hash(values: impl IntoIterator<Item = f64>) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for v in values {
        for byte in v.to_bits().to_le_bytes() {
            h ^= byte as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    }
    h
}

fn grains_hash(scene: &str) -> u64 {
    let mut sim = Simulation::from_scene_file(Path::new(scene)).unwrap_or_else(|e| panic!("{e}"));
    sim.run(u64::MAX, |_| {}).unwrap_or_else(|e| panic!("{scene}: {e}"));
    let g = sim.grains();
    hash(g.positions.iter().chain(&g.velocities).chain(&g.angular_velocities).flat_map(|v| v.to_array()))
}

fn flow_hash(scene: &str) -> u64 {
    let mut sim = Simulation::from_scene_file(Path::new(scene)).unwrap_or_else(|e| panic!("{e}"));
    sim.run(1, |_| {}).unwrap_or_else(|e| panic!("{scene}: {e}"));
    let (u, v, w) = sim.solver().velocity();
    hash(u.into_iter().chain(v).chain(w))
}

#[test]
fn final_states_keep_their_bits() {
    let found = [
        ("single_bounce", grains_hash("scenes/single_bounce.ron")),
        ("pile_settle", grains_hash("scenes/pile_settle.ron")),
        ("coupled_tiny", grains_hash("scenes/coupled_tiny.ron")),
        ("laminar_open_channel", flow_hash("scenes/laminar_open_channel.ron")),
        ("settle_bed", grains_hash("scenes/settle_bed.ron")),
    ];
    for (name, h) in found {
        println!("{name}: {h:#018x}");
    }
    let expected: [(&str, u64); 5] = [
        ("single_bounce", 0x3ba3ebcdcc38dc0c),
        ("pile_settle", 0xcfee9f5bb88c1c53),
        ("coupled_tiny", 0xdf0251f21a59377f),
        ("laminar_open_channel", 0x9b5c2f8a5c41e2a5),
        ("settle_bed", 0xa3e75f3d7eb68784),
    ];
    assert_eq!(found, expected);
}
