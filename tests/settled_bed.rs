//! A pile of the paper's grains poured onto the rough bed comes to rest as a random packing,
//! with identical bits for one and two threads.

mod common;
use bedload::setup::slab_solid_fraction;
use bedload::systems::simulation::Simulation;
use common::RADIUS;
use std::path::Path;

fn pile() -> Simulation {
    Simulation::from_scene_file(Path::new("scenes/pile_settle.ron")).unwrap()
}

#[test]
fn poured_pile_comes_to_rest_as_a_random_packing() {
    let mut sim = pile();
    sim.run(u64::MAX, |_| {}).expect("the pour must not fail");
    let peak = sim.series().rows.iter().map(|r| r.kinetic_energy).fold(0.0, f64::max);
    let last = sim.kinetic_energy();
    assert!(peak > 1e-7, "the grains should have fallen: peak energy {peak:e} J");
    assert!(last < 1e-10 * peak, "not at rest: {last:e} J of a peak {peak:e} J");
    let state = sim.grains();
    let top = state.positions.iter().map(|p| p.z).fold(0.0, f64::max) + RADIUS;
    assert!(state.positions.iter().all(|p| p.z > 0.0 && p.z < 0.012), "a grain escaped");
    // The bulk: two diameters above the bed top (z = R) and below the free surface.
    let (z0, z1) = (RADIUS + 4.0 * RADIUS, top - 4.0 * RADIUS);
    assert!(z1 - z0 > 2.0 * RADIUS, "pile too thin to measure: {z0} to {z1}");
    let packing = slab_solid_fraction(&state.positions, RADIUS, z0, z1, 0.006 * 0.006);
    // Random packings of frictional spheres lie between loose (≈ 0.55) and close (≈ 0.64).
    assert!((0.53..0.645).contains(&packing), "packing {packing}");
    let contacts = sim.contact_state().stats.contacts as f64;
    assert!(2.0 * contacts / 300.0 > 3.0, "{contacts} contacts: a resting pile has more than 3 per grain");
}

#[test]
fn pour_is_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        let mut sim = pile();
        sim.set_threads(threads).unwrap();
        sim.run_until(0.04).unwrap();
        let energies: Vec<u64> = sim.series().rows.iter().map(|r| r.kinetic_energy.to_bits()).collect();
        (sim.grains(), energies, sim.contact_state().stats)
    };
    let (one, e1, s1) = run(1);
    let (two, e2, s2) = run(2);
    assert!(s1.contacts > 100, "the test should cover a collisional phase: {} contacts", s1.contacts);
    assert_eq!(one, two);
    assert_eq!(e1, e2);
    assert_eq!(s1, s2);
}
