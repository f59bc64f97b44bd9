//! The force registry: each listed force acts, in scene order, and nothing else does; the
//! schedule refuses systems that would race on the same data.

mod common;
use bedload::scene::ForceSpec;
use bedload::systems::components::{Force, Velocity};
use bedload::systems::schedule::{Phase, Registrations};
use bedload::systems::simulation::Simulation;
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

/// A registered force with drag beside it (so that every case is two-way coupled), on two free
/// grains moving through still water in a stretched channel (γ = 2, as the paper's scenes).
fn registry_scene(force: &ForceSpec) -> String {
    let forces = if *force == ForceSpec::Drag { "[Drag]".to_string() } else { format!("[Drag, {force:?}]") };
    format!(
        r#"Scene(
    name: "registry",
    domain: Domain(lx: 0.012, ly: 0.012, lz: 0.02),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: List([
        GrainInit(position: (0.004, 0.006, 0.012), velocity: (0.02, -0.01, 0.0)),
        GrainInit(position: (0.009, 0.003, 0.010), velocity: (-0.01, 0.015, 0.005)),
    ])),
    flow: Flow(grid: FlowGrid(nx: 8, ny: 8, nz: 16), stretching: 2.0, forcing: PressureGradient(0.0), step: Fixed(1e-3)),
    forces: {forces},
    time: TimeStepping(dem_step: Fixed(2e-6), duration: 0.05, impact_velocity: 0.05),
)"#
    )
}

/// Grain momentum (x, y) as velocity Verlet carries it (m v + ½ Δt F), plus the fluid's, plus
/// the impulse on its way from the grains to the fluid.
fn horizontal_momentum(sim: &mut Simulation) -> [f64; 2] {
    use bedload::systems::components::HydrodynamicImpulse;
    use bedload::systems::resources::{Feedback, FlowField};
    let mut total = glam::DVec3::ZERO;
    for (v, f, hydro) in sim.world.query::<(&Velocity, &Force, &HydrodynamicImpulse)>().iter(&sim.world) {
        total += mass() * v.0 + 0.5 * 2e-6 * f.0 - hydro.impulse;
    }
    let fluid = sim.world.resource::<FlowField>().solver.momentum();
    let feedback = sim.world.resource::<Feedback>();
    let deposited = feedback.grid.total(&feedback.fx, &feedback.fy, &feedback.fz);
    [total.x + 1000.0 * (fluid[0] + deposited[0]), total.y + 1000.0 * (fluid[1] + deposited[1])]
}

fn bits(sim: &mut Simulation) -> Vec<u64> {
    let g = sim.grains();
    let mut bits: Vec<u64> =
        g.positions.iter().chain(&g.velocities).chain(&g.angular_velocities).flat_map(|v| v.to_array()).map(f64::to_bits).collect();
    bits.extend(sim.solver().state_bits());
    bits
}

/// Every line of the force registry: two-way momentum is conserved up to the force's own
/// external impulse, the bits do not depend on the thread count, and a run stopped inside a
/// flow step and resumed from its checkpoint has the bits of one that never stopped.
#[test]
fn every_registered_force_conserves_momentum_is_deterministic_and_restarts_exactly() {
    use bedload::systems::forces::REGISTRY;
    let dir = tempfile::tempdir().unwrap();
    for (force, _) in REGISTRY {
        let text = registry_scene(&force);
        let path = dir.path().join("registry.ron");
        std::fs::write(&path, &text).unwrap();

        let mut straight = Simulation::from_scene_file(&path).unwrap();
        straight.set_threads(1).unwrap();
        let before = horizontal_momentum(&mut straight);
        straight.run_until(0.0303).unwrap();
        let after = horizontal_momentum(&mut straight);
        let elapsed = straight.clock().time;
        let external = match force {
            ForceSpec::BodyAcceleration(a) => [2.0 * mass() * a.0 * elapsed, 2.0 * mass() * a.1 * elapsed],
            _ => [0.0, 0.0],
        };
        // Measured: at most 7e-12 of the grains' momentum (Gravity), 2e-13 for the fluid forces.
        let scale = mass() * 0.02;
        for i in 0..2 {
            let error = after[i] - before[i] - external[i];
            assert!(error.abs() < 1e-10 * scale, "{force:?}, component {i}: momentum changed by {error:e} beyond the external impulse");
        }
        let straight_bits = bits(&mut straight);

        let mut two_threads = Simulation::from_scene_file(&path).unwrap();
        two_threads.set_threads(2).unwrap();
        two_threads.run_until(0.0303).unwrap();
        assert!(bits(&mut two_threads) == straight_bits, "{force:?}: 1 and 2 threads differ");

        let checkpoint = dir.path().join("registry.checkpoint.h5");
        let mut first = Simulation::from_scene_file(&path).unwrap();
        first.run_until(0.0151).unwrap();
        first.write_checkpoint(&checkpoint).unwrap();
        first.run_until(0.02).unwrap();
        let mut resumed = Simulation::resume(&path, &checkpoint).unwrap();
        assert_eq!(resumed.clock().step, 7550, "{force:?}: resumed at the checkpoint, inside a flow step");
        resumed.run_until(0.0303).unwrap();
        assert!(bits(&mut resumed) == straight_bits, "{force:?}: the resumed run differs from the straight one");
    }
}
