//! The Verlet lists never miss a contact: in a dense, agitated granular gas every touching
//! pair that brute force finds is one the contact pass counted, step after step, while the
//! lists are rebuilt from the drift bound.

mod common;
use common::*;

#[test]
fn lists_find_every_contact_of_an_agitated_gas() {
    // 400 grains at a solid fraction of about 0.3, thrown about at up to 0.5 m/s.
    let mut grains = String::new();
    let mut seed = 11u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut placed: Vec<[f64; 3]> = Vec::new();
    while placed.len() < 400 {
        let p = [next() * 0.008, next() * 0.008, 0.0005 + next() * 0.007];
        let clear = placed.iter().all(|q| {
            let d = |a: f64, b: f64| {
                let x = (a - b).abs();
                x.min(0.008 - x)
            };
            let (dx, dy, dz) = (d(p[0], q[0]), d(p[1], q[1]), p[2] - q[2]);
            dx * dx + dy * dy + dz * dz > (8.2e-4f64).powi(2)
        });
        if clear {
            let v = [next() - 0.5, next() - 0.5, next() - 0.5];
            grains += &format!("GrainInit(position: ({}, {}, {}), velocity: ({}, {}, {})),", p[0], p[1], p[2], v[0], v[1], v[2]);
            placed.push(p);
        }
    }
    let text = scene(
        "gas",
        (0.008, 0.008, 0.008),
        0.9,
        &format!("List([{grains}])"),
        "gravity: (0, 0, 0), time: TimeStepping(dem_step: Auto(0.02), duration: 0.01)",
    );
    let mut sim = build(&text);
    let periodic = sim.derived.as_ref().unwrap().periodic;
    let mut checked_contacts = 0;
    for _ in 0..1500 {
        sim.step().unwrap();
        let x = &sim.contact_state().positions;
        let mut expected = 0u64;
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                expected += (periodic.minimum_image(x[i] - x[j]).length() < 2.0 * RADIUS) as u64;
            }
            expected += (x[i].z < RADIUS) as u64 + (x[i].z > periodic.lz - RADIUS) as u64;
        }
        assert_eq!(sim.contact_state().stats.contacts, expected, "step {}", sim.clock().step);
        checked_contacts += expected;
    }
    assert!(checked_contacts > 10_000, "too few contacts to test: {checked_contacts}");
    assert!(sim.contact_state().lists.builds > 5, "the lists should have been rebuilt");
}
