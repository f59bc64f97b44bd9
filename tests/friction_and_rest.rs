//! Tangential law and history: a sliding sphere that starts to roll, a grain at rest on
//! three hemispheres, and a contact carried across the periodic boundary.

mod common;
use common::*;
use glam::DVec3;
use std::io::Write;

/// Equilibrium overlap of a grain resting on the wall under g: m g = (4/3) Y* √R δ^{3/2}.
fn resting_overlap(g: f64) -> f64 {
    let y_star = 2.5e7 / (2.0 * (1.0 - 0.45f64 * 0.45));
    (mass() * g / ((4.0 / 3.0) * y_star * RADIUS.sqrt())).powf(2.0 / 3.0)
}

/// A sphere launched without spin along a frictional wall: friction μ m g slows it and spins
/// it up until u = ω R at t* = 2 u₀ / (7 μ g), u = (5/7) u₀; afterwards it rolls without slip.
#[test]
fn sliding_sphere_starts_rolling_at_five_sevenths() {
    let (g, u0, mu) = (9.81, 0.1, 0.6);
    let z0 = RADIUS - resting_overlap(g);
    let placement = format!("List([GrainInit(position: (0.001, 0.005, {z0:e}), velocity: ({u0}, 0, 0))])");
    let text = scene("slide", (0.01, 0.01, 0.01), 0.5, &placement, "time: TimeStepping(dem_step: Fixed(2e-7), duration: 0.02)");
    let mut sim = build(&text);
    let t_star = 2.0 * u0 / (7.0 * mu * g);
    let mut t_stick = None;
    while sim.clock().time < 2.0 * t_star {
        sim.step().unwrap();
        let s = sim.grains();
        let slip = s.velocities[0].x - s.angular_velocities[0].y * s.positions[0].z;
        if t_stick.is_none() && slip.abs() < 1e-3 * u0 {
            t_stick = Some(sim.clock().time);
        }
    }
    let t_stick = t_stick.expect("never stopped slipping");
    assert!((t_stick / t_star - 1.0).abs() < 0.02, "stick at {t_stick:e} s, theory {t_star:e} s");
    let s = sim.grains();
    assert!((s.velocities[0].x / (5.0 / 7.0 * u0) - 1.0).abs() < 2e-3, "rolling speed {}", s.velocities[0].x);
    let slip = s.velocities[0].x - s.angular_velocities[0].y * s.positions[0].z;
    assert!(slip.abs() < 1e-3 * u0, "slip {slip}");
}

fn bed_csv(centres: &[(f64, f64)]) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".csv").tempfile().unwrap();
    writeln!(f, "x,y,z").unwrap();
    for (x, y) in centres {
        writeln!(f, "{x},{y},0").unwrap();
    }
    f
}

/// A grain settled into a pocket of three hemispheres, under gravity tilted by 10°, stays
/// put: over 50,000 further steps its centre moves less than 1e-12 m and its speed stays
/// below 1e-9 m/s. Tangential springs that lost or leaked history would let it creep.
#[test]
fn grain_resting_on_three_hemispheres_does_not_drift() {
    let c = (0.005, 0.005);
    let s = 0.9e-3;
    let k = s / 3f64.sqrt();
    let a = std::f64::consts::FRAC_PI_2;
    let vertices: Vec<(f64, f64)> = (0..3)
        .map(|i| {
            let angle = a + i as f64 * 2.0 * std::f64::consts::PI / 3.0;
            (c.0 + k * angle.cos() * if i == 1 { 1.1 } else { 1.0 }, c.1 + k * angle.sin())
        })
        .collect();
    let bed = bed_csv(&vertices);
    let z = ((2.0 * RADIUS).powi(2) - k * k).sqrt() + 2e-6;
    let tilt = 10f64.to_radians();
    let placement = format!("List([GrainInit(position: ({}, {}, {z:e}))])", c.0, c.1);
    let extra =
        format!(
        "gravity: ({}, 0, {}), bed: Bed(radius: 4e-4, layout: Csv(path: \"{}\")), time: TimeStepping(dem_step: Fixed(5e-7), duration: 1.0)",
        9.81 * tilt.sin(), -9.81 * tilt.cos(), bed.path().display()
    );
    let mut sim = build(&scene("pocket", (0.01, 0.01, 0.01), 0.01, &placement, &extra));
    sim.run_until(0.1).unwrap();
    let before = sim.grains();
    assert_eq!(sim.contact_state().stats.contacts, 3, "should rest on all three hemispheres");
    sim.run_steps(50_000).unwrap();
    let after = sim.grains();
    let moved = (after.positions[0] - before.positions[0]).length();
    assert!(moved < 1e-12, "drifted {moved:e} m");
    assert!(after.velocities[0].length() < 1e-9, "speed {:e}", after.velocities[0].length());
    assert!(after.angular_velocities[0].length() < 1e-5, "spin {:e}", after.angular_velocities[0].length());
}

/// Two grains that collide obliquely while drifting at 2 m/s through the periodic boundary
/// evolve as the same pair in the middle of the box: the contact, its tangential history
/// and the forces survive the wrap and the list rebuilds during the contact.
#[test]
fn contact_and_history_survive_the_periodic_boundary() {
    let run = |x0: f64, skin: f64| {
        let placement = format!(
            "List([GrainInit(position: ({x0}, 0.005, 0.005), velocity: (2.01, 0.02, 0)), GrainInit(position: ({}, 0.005, 0.005), velocity: (1.99, -0.02, 0))])",
            (x0 + 2.0 * RADIUS + 1e-9) % 0.01
        );
        let text = scene(
            "wrap",
            (0.01, 0.01, 0.01),
            0.5,
            &placement,
            &format!(
                "gravity: (0, 0, 0), contact: Contact(skin_fraction: {skin}), time: TimeStepping(dem_step: Fixed(5e-7), duration: 0.01)"
            ),
        );
        let mut sim = build(&text);
        let mut histories = Vec::new();
        let mut builds_in_contact = 0;
        for _ in 0..400 {
            let before = sim.contact_state().lists.builds;
            sim.step().unwrap();
            let h = sim.contact_state().lists.grains.history_of(sim.slot_of(0), sim.slot_of(1)).unwrap_or(DVec3::ZERO);
            if h != DVec3::ZERO {
                builds_in_contact += sim.contact_state().lists.builds - before;
            }
            histories.push(h);
        }
        (sim.grains(), histories, builds_in_contact)
    };
    // Grain 0 starts 40 µm before x = L; the contact lasts ~160 steps (~160 µm of drift).
    let (edge, edge_history, builds) = run(0.01 - 4e-5, 0.05);
    let (middle, middle_history, _) = run(0.005 - 4e-5, 0.05);
    // A skin of half a diameter needs no rebuild during the contact: the reference for
    // history carried through rebuilds.
    let (_, unbuilt_history, unbuilt_builds) = run(0.005 - 4e-5, 0.5);
    assert_eq!(unbuilt_builds, 0);
    let contact_steps = edge_history.iter().filter(|h| h.length() > 0.0).count();
    assert!(contact_steps > 100, "contact lasted {contact_steps} steps");
    assert!(builds >= 3, "only {builds} list rebuilds during the contact");
    assert!(edge.positions[0].x < 0.001, "grain 0 should have wrapped: x = {}", edge.positions[0].x);
    // Rounding differs between coordinates near 0.01 and 0.005 m, by ~1e-9 of the overlap
    // per step; losing the history would differ at order one.
    for ((a, b), c) in edge_history.iter().zip(&middle_history).zip(&unbuilt_history) {
        assert!((*a - *b).length() <= 1e-6 * b.length(), "history {a} vs {b}");
        assert_eq!(b, c, "a rebuild changed the history");
    }
    for i in 0..2 {
        assert!((edge.velocities[i] - middle.velocities[i]).length() < 1e-9);
        assert!((edge.angular_velocities[i] - middle.angular_velocities[i]).length() < 1e-6);
    }
    // Friction: the tangential impulse opposes the slip, conserves momentum and stays inside
    // Coulomb's cone, |Δv_y| ≤ μ |Δv_x| (the normal is along x; a sticking contact takes
    // less than the bound, a sliding one the bound itself).
    let (dvx, dvy) = (edge.velocities[0].x - 2.01, edge.velocities[0].y - 0.02);
    eprintln!("grain 0: Δv_x = {dvx:e}, Δv_y = {dvy:e}, ratio {}", dvy.abs() / dvx.abs());
    assert!((edge.velocities[0].y + edge.velocities[1].y).abs() < 1e-15, "y momentum: {:?}", edge.velocities);
    assert!(dvy < 0.0 && dvy.abs() <= 0.6 * dvx.abs() * (1.0 + 1e-6), "Δv = ({dvx:e}, {dvy:e})");
    // Inside the cone the contact sticks: two equal spheres whose contact slips at 0.04 m/s
    // stop the slip with an impulse m (0.04)/7 each (m* = m/2, 1 + 2 m* R²/I = 7/2), the
    // tangential spring's recoil adding a little (measured 6.02e-3 against 5.71e-3).
    assert!((dvy.abs() / (0.04 / 7.0) - 1.0).abs() < 0.15, "Δv_y = {dvy:e} against the sticking {:e}", 0.04 / 7.0);
}
