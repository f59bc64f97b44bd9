//! Quiescent grains (issue 12, part 1; README "Quiescent grains"): a settling pile falls asleep
//! and comes to rest where the same pile without quiescence does; a grain thrown onto the
//! sleeping pile wakes the grains it hits, and they sleep again; the bits do not depend on the
//! thread count; a checkpoint taken while grains sleep and wake resumes to the same bits.
//! (`contact.quiescence: None`, the default, is today's behaviour bit for bit:
//! `tests/bit_identity.rs` hashes the final states of five scenes without it.)

use bedload::systems::components::{GrainId, Quiescent, Velocity};
use bedload::systems::resources::QuiescenceState;
use bedload::systems::simulation::Simulation;
use glam::DVec3;
use std::path::Path;

fn pile(quiescence: &str) -> String {
    format!(
        r#"Scene(
    name: "sleeping_pile",
    domain: Domain(lx: 0.006, ly: 0.006, lz: 0.012),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Random(count: 120, z_min: 0.0012, z_max: 0.005)),
    bed: Bed(radius: 4e-4, layout: Hexagonal),
    time: TimeStepping(dem_step: Auto(0.02), duration: 1.0, impact_velocity: 0.3),
    contact: Contact(quiescence: {quiescence}),
    seed: 11,
)"#
    )
}

const QUIET: &str = "Some(Quiescence())";

fn build(text: &str, threads: usize) -> Simulation {
    let mut sim = Simulation::from_scene_text(text, Path::new("test.ron")).unwrap_or_else(|e| panic!("{e}"));
    sim.set_threads(threads).unwrap();
    sim
}

fn asleep(sim: &Simulation) -> u64 {
    sim.world.resource::<QuiescenceState>().asleep.iter().filter(|&&a| a).count() as u64
}

/// Positions, velocities, spins and sleep states, as bits.
fn fingerprint(sim: &mut Simulation) -> Vec<u64> {
    let g = sim.grains();
    let mut bits: Vec<u64> =
        g.positions.iter().chain(&g.velocities).chain(&g.angular_velocities).flat_map(|v| v.to_array()).map(f64::to_bits).collect();
    let mut states: Vec<(u32, Quiescent)> = sim.world.query::<(&GrainId, &Quiescent)>().iter(&sim.world).map(|(i, q)| (i.0, *q)).collect();
    states.sort_by_key(|s| s.0);
    bits.extend(states.iter().flat_map(|(_, q)| [q.asleep as u64, q.still_steps]));
    bits
}

/// Run on, 0.01 s at a time, until at least `count` grains sleep or `until` s; how many sleep.
/// (When a settling pile falls asleep depends on its last bits: the grains that keep moving
/// longest are a chaotic detail of the pour.)
fn settle_until_asleep(sim: &mut Simulation, count: u64, until: f64) -> u64 {
    while asleep(sim) < count && sim.time() < until {
        let next = sim.time() + 0.01;
        sim.run_until(next).unwrap();
    }
    asleep(sim)
}

/// Throw the highest grain down onto the pile at 5 cm/s.
fn throw_the_top_grain(sim: &mut Simulation) -> u32 {
    let top = sim.grains().positions.iter().enumerate().max_by(|a, b| a.1.z.total_cmp(&b.1.z)).unwrap().0 as u32;
    let mut q = sim.world.query::<(&GrainId, &mut Quiescent, &mut Velocity)>();
    for (id, mut quiescent, mut v) in q.iter_mut(&mut sim.world) {
        if id.0 == top {
            *quiescent = Quiescent::default();
            v.0 = DVec3::new(0.0, 0.0, -0.05);
        }
    }
    top
}

#[test]
fn a_sleeping_pile_rests_where_an_awake_one_does() {
    let settle = 0.15;
    let mut awake = build(&pile("None"), 2);
    awake.run_until(settle).unwrap();
    let mut sleeping = build(&pile(QUIET), 2);
    sleeping.run_until(settle).unwrap();
    let n = 120;
    let count = asleep(&sleeping);
    assert!(count >= 110, "{count} of {n} asleep after {settle} s");
    let heights = |sim: &mut Simulation| {
        let mut z: Vec<f64> = sim.grains().positions.iter().map(|p| p.z).collect();
        z.sort_by(f64::total_cmp);
        (z.iter().sum::<f64>() / z.len() as f64, z[z.len() - 10..].iter().sum::<f64>() / 10.0)
    };
    let ((mean_a, top_a), (mean_s, top_s)) = (heights(&mut awake), heights(&mut sleeping));
    let d = 8e-4;
    assert!((mean_a - mean_s).abs() < 0.02 * d, "mean height {mean_a:e} awake, {mean_s:e} with sleepers");
    assert!((top_a - top_s).abs() < 0.05 * d, "top {top_a:e} awake, {top_s:e} with sleepers");
    assert!(sleeping.contact_state().stats.max_overlap_ratio < 0.02, "{:?}", sleeping.contact_state().stats);
    // The series counts them.
    assert_eq!(sleeping.series().rows.last().map(|r| r.quiescent), Some(count));
}

#[test]
fn a_grain_thrown_onto_sleepers_wakes_them_and_the_bits_do_not_depend_on_threads() {
    let run = |threads: usize, throw: bool| {
        let mut sim = build(&pile(QUIET), threads);
        sim.run_until(0.15).unwrap();
        if !throw {
            // Left alone once every grain sleeps.
            assert_eq!(settle_until_asleep(&mut sim, 120, 0.6), 120, "the pile falls asleep");
        }
        let before = asleep(&sim);
        if throw {
            throw_the_top_grain(&mut sim);
        }
        let mut fewest = before;
        for _ in 0..40 {
            sim.run_steps(100).unwrap();
            fewest = fewest.min(asleep(&sim));
        }
        let end = sim.time() + 0.15;
        sim.run_until(end).unwrap();
        (before, fewest, asleep(&sim), fingerprint(&mut sim))
    };
    let (before, fewest, after, bits) = run(1, true);
    eprintln!("asleep: {before} before the throw, {fewest} at the fewest, {after} at the end");
    // The impact's stress wave reaches the whole of this small pile (a 5 cm/s impact pushes
    // about a hundred weights): all wake, then sleep again.
    assert!(fewest + 100 <= before, "the impact woke {} grains ({before} asleep before, {fewest} at the fewest)", before - fewest);
    assert!(after + 5 >= before, "they sleep again: {after} asleep at the end, {before} before");
    assert!(run(2, true).3 == bits, "1 and 2 threads differ");
    // Left alone, the sleeping pile sleeps on: nothing wakes without a cause.
    let (before, fewest, after, _) = run(1, false);
    assert_eq!((fewest, after), (before, before), "asleep: {before} at the start, {fewest} at the fewest, {after} at the end");
}

#[test]
fn a_checkpoint_among_sleepers_resumes_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("pile.ron");
    std::fs::write(&scene, pile(QUIET)).unwrap();
    let steps_after = 3000;
    let mut first = Simulation::from_scene_file(&scene).unwrap();
    first.run_until(0.15).unwrap();
    throw_the_top_grain(&mut first);
    // Stop while the pile falls asleep again, some grains asleep and some awake.
    let mut count = asleep(&first);
    for _ in 0..400 {
        first.run_steps(250).unwrap();
        count = asleep(&first);
        if count > 20 && count < 100 {
            break;
        }
    }
    assert!(count > 20 && count < 100, "{count} asleep: the checkpoint should catch grains asleep and awake");
    let checkpoint = dir.path().join("pile.checkpoint.h5");
    first.write_checkpoint(&checkpoint).unwrap();
    first.run_steps(steps_after).unwrap();
    let mut resumed = Simulation::resume(&scene, &checkpoint).unwrap();
    resumed.set_threads(1).unwrap();
    resumed.run_steps(steps_after).unwrap();
    let (a, b) = (fingerprint(&mut first), fingerprint(&mut resumed));
    assert!(a == b, "differs at word {:?} of {}", a.iter().zip(&b).position(|(x, y)| x != y), a.len());
}

#[test]
fn bad_quiescence_settings_are_refused() {
    for (setting, field) in [
        ("speed: -1e-5", "contact.quiescence.speed"),
        ("still_time: 0", "contact.quiescence.still_time"),
        ("force_band: -0.1", "contact.quiescence.force_band"),
    ] {
        let text = pile(&format!("Some(Quiescence({setting}))"));
        let message = Simulation::from_scene_text(&text, Path::new("test.ron")).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(message.contains(field), "{setting}: {message}");
    }
    let text = pile("Some(Quiescence(sped: 1e-5))");
    let message = Simulation::from_scene_text(&text, Path::new("test.ron")).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("sped"), "{message}");
}

/// Four grains, each in a pocket of three hemispheres of a close-packed bed (upward triangles
/// two apart in x and in y, so that no two grains touch), under a horizontal body force that
/// grows by `step` every `steps` DEM steps from rest. Returns the body acceleration (m/s²) at which
/// the first grain loses its upstream contact (fewer than three contacts per grain: only
/// evaluated contacts count, so with sleepers read it once all are awake) and that at which the
/// grains' mean streamwise velocity first exceeds 1 mm/s, and how many slept at the start.
fn onset_in_pockets(quiescence: &str, step: f64, steps: u64) -> (f64, f64, u64) {
    use bedload::systems::forces::apply_body_acceleration::BodyAcceleration;
    let d: f64 = 8e-4;
    // Slightly wider than close packing in y, so that `Hexagonal` fits four whole rows.
    let (lx, ly) = (4.0 * d, 4.0 * d * 3f64.sqrt() / 2.0 * (1.0 + 1e-9));
    let (ax, ay) = (lx / 4.0, ly / 4.0);
    // The centroid of hemispheres (i, j), (i + 1, j) and (i, j + 1) of `Hexagonal`, at the
    // height where the grain touches all three.
    let height = (d * d - (d / 3f64.sqrt()).powi(2)).sqrt() + 1e-7;
    let grains: Vec<String> = [(0, 0), (2, 0), (0, 2), (2, 2)]
        .iter()
        .map(|&(i, j)| format!("GrainInit(position: ({}, {}, {height}))", (i as f64 + 0.75) * ax, (j as f64 + 0.5 + 1.0 / 3.0) * ay))
        .collect();
    let text = format!(
        r#"Scene(
    name: "pockets",
    domain: Domain(lx: {lx}, ly: {ly}, lz: 0.004),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: List([{}])),
    bed: Bed(radius: 4e-4, layout: Hexagonal),
    time: TimeStepping(dem_step: Auto(0.02), duration: 1.0, impact_velocity: 0.3),
    contact: Contact(quiescence: {quiescence}),
    forces: [Gravity, BodyAcceleration((0.0, 0.0, 0.0))],
)"#,
        grains.join(", ")
    );
    let mut sim = build(&text, 1);
    sim.run_until(0.05).unwrap();
    let asleep_at_start = sim.world.get_resource::<QuiescenceState>().map_or(0, |_| asleep(&sim));
    if asleep_at_start == 0 {
        assert_eq!(sim.contact_state().stats.contacts, 12, "each grain on its three hemispheres");
    }
    let (mut a, mut unloaded) = (0.0, None);
    loop {
        a += step;
        sim.world.resource_mut::<BodyAcceleration>().0 = DVec3::new(a, 0.0, 0.0);
        sim.run_steps(steps).unwrap();
        let all_awake = sim.world.get_resource::<QuiescenceState>().is_none_or(|_| asleep(&sim) == 0);
        if unloaded.is_none() && all_awake && sim.contact_state().stats.contacts < 12 {
            unloaded = Some(a);
        }
        let v = sim.grains().velocities;
        if v.iter().map(|v| v.x).sum::<f64>() / v.len() as f64 > 1e-3 {
            return (unloaded.unwrap_or(f64::NAN), a, asleep_at_start);
        }
        assert!(a < 3.0 * 9.81, "the grains never left their pockets (a = {a} m/s²)");
    }
}

/// A grain in a pocket of three equal spheres, pushed horizontally towards an edge of the
/// pocket's triangle at 30° to its normal, tips over that edge when the moment of its weight
/// and of the push about the line through the two hemisphere centres changes sign: with its
/// centre d √(2/3) above that line and d / (2√3) behind it, a cos 30° · d √(2/3) = g d / (2√3),
/// so a_c = g / √6, whatever the friction (on two contacts, every contact force lies in the
/// plane of the grain's centre and that line). The awake grains lose their upstream contact
/// there, late by the lag of a finite ramp, which falls as the ramp slows (measured 0.075,
/// 0.025 and 0.005 m/s² late at 50, 200 and 800 steps per increment of 0.01). Sleeping grains
/// keep their contact forces until the change of load leaves the band b m g', so they start to
/// move at most b g' (and a step) after the awake ones (issue 12 asked for 2 %: a band of
/// 0.005, since g' = g here).
#[test]
fn grains_in_pockets_tip_out_at_the_analytic_push_asleep_or_awake() {
    let (step, g) = (0.01, 9.81);
    let critical = g / 6f64.sqrt();
    let late = |steps| {
        let (unloaded, moving, _) = onset_in_pockets("None", step, steps);
        eprintln!(
            "awake, {steps} steps per increment: upstream contact lost at {unloaded} m/s² (a_c = g/√6 = {critical:.4}), moving at {moving}"
        );
        (unloaded - critical, moving)
    };
    let ((fast, _), (slow, awake)) = (late(200), late(800));
    assert!((-step..=step).contains(&slow), "upstream contact lost {slow} m/s² after a_c = {critical}");
    assert!(slow < 0.5 * fast, "the lag falls as the ramp slows: {fast} m/s² at 200 steps, {slow} at 800");
    for band in [0.005, 0.05, 0.3] {
        let (unloaded_asleep, sleeping, asleep_at_start) = onset_in_pockets(&format!("Some(Quiescence(force_band: {band}))"), step, 800);
        eprintln!("band {band}: {asleep_at_start} of 4 asleep at the start; moving at {sleeping} m/s² against {awake} awake (contact lost at {unloaded_asleep})");
        assert_eq!(asleep_at_start, 4, "band {band}");
        assert!(
            sleeping >= awake - step && sleeping <= awake + band * g + 2.0 * step,
            "band {band}: moving at {sleeping} m/s², awake {awake}"
        );
    }
}

/// A grain thrown onto the sleeping pile against the same throw onto the same pile with every
/// grain awake (woken at the throw and kept awake), over the 200 steps of the impact and
/// rebound: the thrown grain's velocity and the pile's kinetic energy. Sleepers are held against
/// residual forces up to the band, which the awake pile feels, so the runs part by about the
/// band, and converge as it narrows: measured 2.3e-4 of the peak speed and 2.4e-3 of the peak
/// energy at the default band 0.3, 3.4e-6 and 1.2e-5 at 0.01 (on the pour of seed 12, 6.6e-4 and
/// 4.0e-3 at 0.3: the bounds allow for the pour; issue 12 asked for 1e-6, which needs a band
/// near 0.001).
#[test]
fn a_thrown_grain_rebounds_from_sleepers_as_from_an_awake_pile() {
    let mut parted = Vec::new();
    for (band, grain_bound, pile_bound) in [(0.3, 2e-3, 1e-2), (0.01, 2e-5, 1e-4)] {
        let dir = tempfile::tempdir().unwrap();
        let scene = dir.path().join("pile.ron");
        std::fs::write(&scene, pile(&format!("Some(Quiescence(force_band: {band}))"))).unwrap();
        let mut settled = Simulation::from_scene_file(&scene).unwrap();
        settled.run_until(0.15).unwrap();
        let count = settle_until_asleep(&mut settled, 110, 0.6);
        assert!(count >= 110, "{count} asleep before the throw");
        let checkpoint = dir.path().join("pile.checkpoint.h5");
        settled.write_checkpoint(&checkpoint).unwrap();
        let impact = |awake: bool| {
            let mut sim = Simulation::resume(&scene, &checkpoint).unwrap();
            sim.set_threads(1).unwrap();
            if awake {
                // Every grain awake, and none may sleep again: no net force lies inside a zero band.
                sim.world.resource_mut::<QuiescenceState>().rule.force_band = 0.0;
                for mut q in sim.world.query::<&mut Quiescent>().iter_mut(&mut sim.world) {
                    *q = Quiescent::default();
                }
            }
            // `grains()` lists the grains by id.
            let top = throw_the_top_grain(&mut sim) as usize;
            let mut track = Vec::new();
            for _ in 0..200 {
                sim.run_steps(1).unwrap();
                let g = sim.grains();
                let others: f64 = g.velocities.iter().enumerate().filter(|(k, _)| *k != top).map(|(_, v)| v.length_squared()).sum();
                track.push((g.velocities[top], others));
            }
            track
        };
        let (sleeping, awake) = (impact(false), impact(true));
        let scale = awake.iter().map(|(v, _)| v.length()).fold(0.0, f64::max);
        let energy_scale = awake.iter().map(|(_, e)| *e).fold(0.0, f64::max);
        let grain = sleeping.iter().zip(&awake).map(|(a, b)| (a.0 - b.0).length() / scale).fold(0.0, f64::max);
        let pile = sleeping.iter().zip(&awake).map(|(a, b)| (a.1 - b.1).abs() / energy_scale).fold(0.0, f64::max);
        eprintln!("band {band}: largest difference over the impact: thrown grain {grain:.3e} of its largest speed, pile's kinetic energy {pile:.3e} of its largest");
        assert!(grain <= grain_bound && pile <= pile_bound, "band {band}: thrown grain {grain:.3e}, pile {pile:.3e}");
        parted.push((grain, pile));
    }
    let ((grain_wide, pile_wide), (grain_narrow, pile_narrow)) = (parted[0], parted[1]);
    assert!(
        grain_narrow * 10.0 < grain_wide && pile_narrow * 10.0 < pile_wide,
        "a thirtieth of the band parts the runs ten times less: {parted:?}"
    );
}
