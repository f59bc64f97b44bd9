//! The force registry: each listed force acts, in scene order, and nothing else does; the
//! schedule refuses systems that would race on the same data.

mod common;
use bedload::systems::components::Force;
use bedload::systems::schedule::{Phase, Registrations};
use bevy_ecs::prelude::*;
use common::*;
use std::path::Path;

const ONE: &str = "List([GrainInit(position: (0.005, 0.005, 0.005), velocity: (0.01, 0, 0))])";

fn final_state(forces: &str, fluid: &str) -> (glam::DVec3, glam::DVec3, f64) {
    let extra = format!("{fluid} forces: {forces}, time: TimeStepping(dem_step: Fixed(1e-6), duration: 0.01)");
    let mut sim = build(&scene("forces", (0.01, 0.01, 0.01), 0.5, ONE, &extra));
    sim.run_steps(2000).unwrap();
    let g = sim.grains();
    (g.positions[0], g.velocities[0], sim.clock().time)
}

/// Velocity Verlet is exact for a constant force: x = x₀ + u₀ t + a t²/2.
#[test]
fn body_acceleration_and_buoyant_gravity_are_exact() {
    let (x, v, t) = final_state("[BodyAcceleration((0.5, -0.25, 0))]", "");
    assert!((x.x - (0.005 + 0.01 * t + 0.25 * t * t)).abs() < 1e-16, "x = {}", x.x);
    assert!((x.y - (0.005 - 0.125 * t * t)).abs() < 1e-16);
    assert_eq!(x.z, 0.005, "no gravity unless listed");
    // 4000 half kicks of 2.5e-7 m/s each round at ~1e-18.
    assert!((v.x - (0.01 + 0.5 * t)).abs() < 1e-14, "u = {}", v.x);

    let fluid = "fluid: Fluid(density: 1000, kinematic_viscosity: 1e-6),";
    let (x, _, t) = final_state("[Gravity]", fluid);
    let g = 9.81 * (1.0 - 1000.0 / 1161.0);
    assert!((x.z - (0.005 - 0.5 * g * t * t)).abs() < 1e-16, "z = {}", x.z);

    let (x, _, t) = final_state("[Gravity, BodyAcceleration((0, 0, 1.0))]", fluid);
    assert!((x.z - (0.005 - 0.5 * (g - 1.0) * t * t)).abs() < 1e-16);
}

#[test]
fn a_force_listed_twice_is_refused() {
    let text = scene(
        "twice",
        (0.01, 0.01, 0.01),
        0.5,
        ONE,
        "forces: [Gravity, Gravity], time: TimeStepping(dem_step: Auto(0.02), duration: 0.01)",
    );
    let e = bedload::systems::simulation::Simulation::from_scene_text(&text, Path::new("t.ron")).err().unwrap().to_string();
    assert!(e.contains("`forces`") && e.contains("Gravity twice"), "{e}");
}

/// The schedules are built with ambiguity detection set to error: two systems that both
/// write `Force` with no order between them are refused, so sums cannot depend on scheduling.
#[test]
fn racing_force_systems_are_refused() {
    fn push_x(mut q: Query<&mut Force>) {
        q.iter_mut().for_each(|mut f| f.0.x += 1.0);
    }
    fn push_y(mut q: Query<&mut Force>) {
        q.iter_mut().for_each(|mut f| f.0.y += 1.0);
    }
    let mut world = World::new();
    world.spawn(Force::default());
    let mut racing = Registrations::default();
    racing.add(Phase::ParticleForces, |s| {
        s.add_systems((push_x, push_y).in_set(Phase::ParticleForces));
    });
    let mut schedule = racing.schedule(&[Phase::ParticleForces]);
    assert!(schedule.initialize(&mut world).is_err(), "ambiguous systems were accepted");
    let mut chained = Registrations::default();
    chained.add(Phase::ParticleForces, |s| {
        s.add_systems((push_x, push_y).chain().in_set(Phase::ParticleForces));
    });
    let mut ordered = chained.schedule(&[Phase::ParticleForces]);
    assert!(ordered.initialize(&mut world).is_ok());
}
