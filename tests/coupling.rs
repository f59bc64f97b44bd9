//! Grains in a flow (issue 4, verification 1 and 2): the fluid velocity interpolated at the
//! grain, the drag of PAPER.md Eqs. 4–5, and the time structure of one flow step followed by
//! DEM substeps in the frozen flow.

use bedload::coupling::drag::{drag_force, terminal_velocity};
use bedload::systems::simulation::Simulation;
use glam::DVec3;
use std::path::Path;

fn scene(gravity: &str, forcing: &str, position: (f64, f64, f64), coupling: &str) -> String {
    scene_with(gravity, forcing, position, coupling, "[Gravity, Drag]")
}

fn scene_with(gravity: &str, forcing: &str, position: (f64, f64, f64), coupling: &str, forces: &str) -> String {
    format!(
        r#"Scene(
    name: "coupled",
    domain: Domain(lx: 0.012, ly: 0.012, lz: 0.02),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
    gravity: {gravity},
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: List([GrainInit(position: {position:?})])),
    flow: Flow(
        grid: FlowGrid(nx: 8, ny: 8, nz: 16),
        stretching: 0.0,
        forcing: {forcing},
        step: Fixed(1e-3),
        coupling: {coupling},
    ),
    forces: {forces},
    time: TimeStepping(dem_step: Fixed(2e-6), duration: 0.3, impact_velocity: 0.05),
)"#
    )
}

fn build(text: &str) -> Simulation {
    Simulation::from_scene_text(text, Path::new("coupled.ron")).unwrap_or_else(|e| panic!("{e}"))
}

/// The scene `text` run to `until` into the run file `path`, closed as complete.
fn run_into(text: &str, path: &Path, until: f64) {
    let mut sim = build(text);
    sim.open_output(path).unwrap();
    sim.run_until(until).unwrap();
    sim.finish("complete").unwrap();
}

/// Single-grain answers need the flow to ignore the grain: these run one-way.
///
/// Test 1: a grain released in still water reaches the speed at which drag balances its
/// buoyant weight, solved independently by bisection (0.0253 m/s; Re_p ≈ 20).
#[test]
fn a_sphere_settles_at_its_terminal_velocity() {
    let mut sim = build(&scene("(0, 0, -9.81)", "PressureGradient(0.0)", (0.006, 0.006, 0.018), "OneWay"));
    sim.run_until(0.3).unwrap();
    let w = sim.grains().velocities[0].z;
    let exact = terminal_velocity(8e-4, 1161.0, 1000.0, 1.003e-6, 9.81);
    assert_eq!(sim.world.resource::<bedload::systems::resources::CouplingClock>().flow_steps, 300);
    // The issue asks for 0.5 %; after 7 relaxation times the engine is at 2.7e-10 (measured).
    assert!((-w / exact - 1.0).abs() < 1e-6, "settling speed {} vs {exact}", -w);
}

/// Test 2: a grain at rest in the laminar stream u = (G/2ν) z (2h − z), gravity off, relaxes to
/// the local fluid velocity as the drag law gives: the engine against an RK4 integration of
/// m du/dt = F_drag(U − u) with U from the analytic profile.
#[test]
fn a_grain_relaxes_to_the_stream_at_the_drag_rate() {
    let (g, nu, h, z0) = (2e-7, 1.003e-6, 0.02, 0.01);
    let mut sim = build(&scene("(0, 0, 0)", &format!("PressureGradient({g})"), (0.006, 0.006, z0), "OneWay"));
    let stream = g / (2.0 * nu) * z0 * (2.0 * h - z0);
    let mass = 1161.0 * std::f64::consts::PI / 6.0 * 8e-4f64.powi(3);
    let acceleration = |u: f64| drag_force(8e-4, 1000.0, nu, DVec3::new(stream, 0.0, 0.0), DVec3::new(u, 0.0, 0.0)).x / mass;
    let tau = mass / (3.0 * std::f64::consts::PI * 1000.0 * nu * 8e-4);
    let (mut u, dt) = (0.0, 1e-5);
    for _ in 0..(tau / dt).round() as usize {
        let k1 = acceleration(u);
        let k2 = acceleration(u + 0.5 * dt * k1);
        let k3 = acceleration(u + 0.5 * dt * k2);
        let k4 = acceleration(u + dt * k3);
        u += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    sim.run_until((tau / dt).round() * dt).unwrap();
    let v = sim.grains().velocities[0];
    // After one Stokes time the grain has reached about 1 − 1/e of the stream.
    assert!((u / stream - (1.0 - (-1.0f64).exp())).abs() < 0.03, "{}", u / stream);
    // 1.4e-5 measured: the drag sees the half-step velocity of velocity Verlet.
    assert!((v.x / u - 1.0).abs() < 1e-4, "engine {} vs ODE {u} (stream {stream})", v.x);
    assert!(v.y.abs() < 1e-12 * stream && v.z.abs() < 1e-9 * stream, "{v}");
}

/// Test 4: with the fluid forces acting back on the flow, the fluid's momentum plus the grain's
/// plus the impulse deposited and not yet handed to the flow stays what it was (x and y; no
/// external force: gravity off, no pressure gradient, the wall eight cells away), on a grid
/// stretched at γ = 2. The grain's
/// momentum is velocity Verlet's m v_{n+½} = m v_n + ½Δt F_n, whose changes are the Δt F_n
/// that the deposit hands over. With drag alone (the paper), and with lift and added mass too.
#[test]
fn two_way_coupling_conserves_momentum() {
    for forces in ["[Drag]", "[Drag, Lift, AddedMass]"] {
        // On the paper scenes' stretched grid (γ = 2), whose cells differ in height.
        let text = scene_with("(0, 0, 0)", "PressureGradient(0.0)", (0.006, 0.006, 0.01), "TwoWay", forces)
            .replace("stretching: 0.0,", "stretching: 2.0,");
        assert!(text.contains("stretching: 2.0,"));
        let mut sim = build(&text);
        let v0 = DVec3::new(0.02, -0.01, 0.0);
        for mut v in sim.world.query::<&mut bedload::systems::components::Velocity>().iter_mut(&mut sim.world) {
            v.0 = v0;
        }
        let mass = 1161.0 * std::f64::consts::PI / 6.0 * 8e-4f64.powi(3);
        let total = |sim: &mut Simulation| {
            use bedload::systems::components::{Force, HydrodynamicImpulse as DragForce};
            let (force, hydro) = sim.world.query::<(&Force, &DragForce)>().iter(&sim.world).map(|(f, d)| (f.0, *d)).next().unwrap();
            let grain = sim.grains().velocities[0] * mass + 0.5 * 2e-6 * force;
            let fluid = sim.world.resource::<bedload::systems::resources::FlowField>().solver.momentum();
            let feedback = sim.world.resource::<bedload::systems::resources::Feedback>();
            let deposited = feedback.grid.total(&feedback.fx, &feedback.fy, &feedback.fz);
            // Impulse not yet on the fluid: on the grid (deposited, not yet handed over) or
            // still with the grain (the current flow step's substeps).
            let pending = DVec3::new(deposited[0], deposited[1], 0.0) * 1000.0 - hydro.impulse;
            [grain.x + 1000.0 * fluid[0] + pending.x, grain.y + 1000.0 * fluid[1] + pending.y]
        };
        let before = total(&mut sim);
        // Part-way through a flow step, so that some impulse is still with the grain.
        sim.run_until(0.0503).unwrap();
        let after = total(&mut sim);
        let grain_now = sim.grains().velocities[0];
        // The grain has given most of its momentum to the water.
        assert!(grain_now.x < 0.5 * v0.x, "{forces}: {grain_now}");
        // Round-off: measured 2.1e-12 of the grain's momentum here (sums over cells of unequal
        // heights); a wrong node volume would be off by its relative error, 1e-2 or more.
        for i in 0..2 {
            assert!((after[i] - before[i]).abs() < 1e-11 * (mass * v0.length()), "{forces}, component {i}: {} vs {}", after[i], before[i]);
        }
    }
}

/// Added mass, solved (not lagged): a grain released in still water with gravity and added
/// mass only falls at a = g (s − 1)/(s + C_M) exactly (velocity Verlet is exact for a constant
/// force), not at g (s − 1)/s.
#[test]
fn added_mass_slows_the_release_in_still_water() {
    let text = scene_with("(0, 0, -9.81)", "PressureGradient(0.0)", (0.006, 0.006, 0.01), "OneWay", "[Gravity, AddedMass]");
    let mut sim = build(&text);
    sim.run_steps(500).unwrap();
    let (t, s) = (sim.clock().time, 1.161);
    let expected = -9.81 * (s - 1.0) / (s + 0.5) * t;
    let w = sim.grains().velocities[0].z;
    assert!((w - expected).abs() < 1e-12 * expected.abs(), "{w} vs {expected} (without added mass {})", -9.81 * (s - 1.0) / s * t);
}

/// Du/Dt at the grain, and the added mass it drives: water starting from rest under a constant
/// pressure gradient G accelerates at G outside the thin Stokes layer at the wall, so a grain
/// at mid-depth (no gravity, added mass only) accelerates at m_A G/(m + m_A); the first half
/// kick uses the initial force, taken before any flow step, when ∂u/∂t is not yet known.
#[test]
fn the_fluid_acceleration_drives_the_added_mass() {
    let g = 2e-3;
    let text = scene_with("(0, 0, 0)", &format!("PressureGradient({g})"), (0.006, 0.006, 0.01), "OneWay", "[AddedMass]");
    let mut sim = build(&text);
    // The scene starts from the steady laminar profile; start from rest instead.
    {
        use bedload::systems::resources::{FlowField, FrozenFlow};
        let (cells, faces) = (8 * 8 * 16, 8 * 8 * 17);
        sim.world.resource_mut::<FlowField>().solver.set_velocity(&vec![0.0; cells], &vec![0.0; cells], &vec![0.0; faces]);
        let mut frozen = sim.world.resource_mut::<FrozenFlow>();
        let frozen = &mut *frozen;
        for field in [&mut frozen.u, &mut frozen.v, &mut frozen.w].into_iter().chain(frozen.previous.iter_mut().flatten()) {
            field.fill(0.0);
        }
    }
    sim.run_steps(2000).unwrap();
    let d = *sim.world.query::<&bedload::systems::components::FluidDerivativesAtParticle>().iter(&sim.world).next().unwrap();
    assert!(
        (d.acceleration.x - g).abs() < 1e-12 * g && d.acceleration.y.abs() < 1e-12 && d.acceleration.z.abs() < 1e-12,
        "{:?}",
        d.acceleration
    );
    let (m, m_a) = (1161.0 * std::f64::consts::PI / 6.0 * 8e-4f64.powi(3), 500.0 * std::f64::consts::PI / 6.0 * 8e-4f64.powi(3));
    let (t, dt) = (sim.clock().time, 2e-6);
    let expected = m_a / (m + m_a) * g * (t - 0.5 * dt);
    let u = sim.grains().velocities[0].x;
    assert!((u - expected).abs() < 1e-12 * expected, "{u} vs {expected}");
}

/// Lift through the engine: a grain at rest in the laminar open channel, u = (3U/2)(2ζ − ζ²)
/// with ζ = z/h, feels the Saffman–Mei lift of its slip and of ω_y = du/dz, upwards; the
/// discrete laminar profile is quadratic, which the interpolants and their derivatives hold
/// exactly.
#[test]
fn lift_in_the_laminar_channel_matches_the_formula() {
    let (u_bulk, h, z) = (0.05, 0.02, 0.004);
    let text = scene_with("(0, 0, 0)", &format!("BulkVelocity({u_bulk})"), (0.006, 0.006, z), "OneWay", "[Lift]");
    let mut sim = build(&text);
    let force = sim.world.query::<&bedload::systems::components::Force>().iter(&sim.world).next().unwrap().0;
    let zeta = z / h;
    let (u, dudz) = (1.5 * u_bulk * (2.0 * zeta - zeta * zeta), 3.0 * u_bulk / h * (1.0 - zeta));
    let expected =
        bedload::coupling::lift::lift_force(8e-4, 1000.0, 1.003e-6, DVec3::new(u, 0.0, 0.0), DVec3::ZERO, DVec3::new(0.0, dudz, 0.0));
    assert!(expected.z > 0.0);
    assert!((force - expected).length() < 1e-12 * expected.length(), "{force} vs {expected}");
}

/// Optional forces cost nothing when absent: a drag-only scene keeps no previous field and no
/// fluid derivatives on its grains.
#[test]
fn scenes_without_lift_or_added_mass_compute_no_derivatives() {
    let mut sim = build(&scene("(0, 0, -9.81)", "PressureGradient(0.0)", (0.006, 0.006, 0.01), "OneWay"));
    assert!(sim.world.resource::<bedload::systems::resources::FrozenFlow>().previous.is_none());
    assert_eq!(sim.world.query::<&bedload::systems::components::FluidDerivativesAtParticle>().iter(&sim.world).count(), 0);
}

/// Test 5 through the engine: one grain drifting downstream twice through the plane (once
/// across the periodic seam in between), one drifting upstream through it: S = 2, counted in
/// the flow steps where the crossings happen; the upstream one counts nothing.
#[test]
fn the_control_plane_counts_downstream_crossings_only() {
    let text = r#"Scene(
    name: "plane",
    domain: Domain(lx: 0.012, ly: 0.012, lz: 0.02),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
    gravity: (0, 0, 0),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: List([
        GrainInit(position: (0.002, 0.003, 0.01), velocity: (0.1, 0, 0)),
        GrainInit(position: (0.008, 0.009, 0.012), velocity: (-0.1, 0, 0)),
    ])),
    flow: Flow(grid: FlowGrid(nx: 8, ny: 8, nz: 8), forcing: PressureGradient(0.0), step: Fixed(1e-3), control_plane: 0.006,
        trajectories: Trajectories(grains: [1, 0], every: 10)),
    forces: [],
    time: TimeStepping(dem_step: Fixed(2e-6), duration: 0.25, impact_velocity: 0.1),
)"#;
    let mut sim = build(text);
    sim.run_until(0.25).unwrap();
    let plane = sim.world.resource::<bedload::systems::resources::ControlPlane>();
    assert_eq!(plane.counts.len(), 250);
    let crossings: Vec<(f64, u64)> = plane.counts.iter().copied().filter(|c| c.1 > 0).collect();
    assert_eq!(crossings.len(), 2, "{crossings:?}");
    // x = 0.006 at t = 0.04 s and again one period (0.12 s) later.
    assert!((crossings[0].0 - 0.04).abs() <= 1e-3 + 1e-12 && (crossings[1].0 - 0.16).abs() <= 1e-3 + 1e-12, "{crossings:?}");
    assert_eq!(plane.counts.iter().map(|c| c.1).sum::<u64>(), 2);
    // The trajectories: every 10th flow step, the unwrapped x of grain 0 grows at 0.1 m/s.
    let t = sim.world.resource::<bedload::systems::resources::TrajectoryRecord>();
    assert_eq!(t.times.len(), 25);
    let last = &t.samples[(t.times.len() - 1) * 2..];
    assert!((last[1][0] - (0.002 + 0.1 * t.times[24])).abs() < 1e-9, "{:?} at {}", last[1], t.times[24]);
    assert!((last[0][0] - (0.008 - 0.1 * t.times[24])).abs() < 1e-9 && (last[0][3] + 0.1).abs() < 1e-12);
}

/// Test 6 (first half): the tiny coupled scene gives the same bits on 1 and 2 threads, grains
/// and flow alike, and writes the flow and the control plane into the run file with the
/// grains (two XDMF sidecars: grains and fields).
#[test]
fn the_tiny_coupled_scene_is_deterministic_and_recorded() {
    let run = |threads: usize, out: Option<&Path>| {
        let mut sim = Simulation::from_scene_file(Path::new("scenes/coupled_tiny.ron")).unwrap();
        sim.set_threads(threads).unwrap();
        if let Some(path) = out {
            sim.open_output(path).unwrap();
        }
        sim.run_until(0.005).unwrap();
        sim.finish("complete").unwrap();
        let g = sim.grains();
        let bits: Vec<u64> = g.positions.iter().chain(&g.velocities).flat_map(|v| v.to_array()).map(f64::to_bits).collect();
        (bits, sim.world.resource::<bedload::systems::resources::FlowField>().solver.state_bits())
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.h5");
    let one = run(1, Some(&path));
    assert!(one == run(2, None));
    let file = hdf5::File::open(&path).unwrap();
    for name in [
        "snapshots",
        "series/kinetic_energy",
        "flow/series/bulk_velocity",
        "flow/control_plane/crossings",
        "flow/fields/000000/u",
        "statistics/activity",
        "statistics/all/u/counts",
        "statistics/moving/w/edges",
        "statistics/jumps/lambda_d",
    ] {
        assert!(file.link_exists(name), "{name}");
    }
    // One activity sample and one crossing count per flow step; every grain sampled each time.
    let activity: Vec<u64> = file.dataset("statistics/activity").unwrap().read_raw().unwrap();
    let crossings: Vec<u64> = file.dataset("flow/control_plane/crossings").unwrap().read_raw().unwrap();
    assert!(!activity.is_empty());
    assert_eq!(activity.len(), crossings.len());
    let samples: f64 = file.group("statistics/all/u").unwrap().attr("samples").unwrap().read_scalar().unwrap();
    assert_eq!(samples as usize, 30 * activity.len());
    let steps: Vec<f64> = file.dataset("flow/series/step").unwrap().read_raw().unwrap();
    assert!(steps.len() > 5, "{steps:?}");
    assert!(dir.path().join("tiny.xmf").exists() && dir.path().join("tiny_flow.xmf").exists());
    // `bedload analyze online` reads the record back.
    let report = bedload::analyze::online(&path, Some(&dir.path().join("plots")), bedload::analyze::SeriesFrom::Start, None).unwrap();
    assert!(dir.path().join("plots/velocity_pdfs.png").exists() && dir.path().join("plots/velocity_pdfs.svg").exists());
    assert_eq!(report.output_steps, activity.len());
    assert_eq!(report.all.samples as usize, 30 * activity.len());
    assert!((report.mean_activity - activity.iter().sum::<u64>() as f64 / activity.len() as f64).abs() < 1e-12);
    assert_eq!(report.crossings, crossings.iter().sum::<u64>());
    // `--from`: the series statistics of the samples from that time on.
    let times: Vec<f64> = file.dataset("statistics/time").unwrap().read_raw().unwrap();
    let middle = times[times.len() / 2];
    let later = bedload::analyze::online(&path, None, bedload::analyze::SeriesFrom::Time(middle), None).unwrap();
    let kept = times.iter().filter(|&&t| t >= middle).count();
    assert_eq!((later.output_steps, later.series_from), (kept, middle));
    let tail = &activity[activity.len() - kept..];
    assert!((later.mean_activity - tail.iter().sum::<u64>() as f64 / kept as f64).abs() < 1e-12);
    assert_eq!(later.crossings, crossings[crossings.len() - kept..].iter().sum::<u64>());
    // The window the rule needs at the span's spread: the kernel's, on the span's samples.
    let tail: Vec<f64> = tail.iter().map(|&a| a as f64).collect();
    let dt = (times[times.len() - 1] - middle) / (kept - 1) as f64;
    let rule = bedload::analysis::stationarity::StationarityRule::default();
    assert_eq!(later.window_needed, bedload::analysis::stationarity::window_needed(&tail, dt, &rule));
    assert!(later.window_needed.is_some_and(|t| t > 0.0), "{:?}", later.window_needed);
    // Far shorter than four windows of 1 s: the stationarity rule has nothing to test.
    assert_eq!((report.stationarity.stationary_from, report.stationarity.span.is_none()), (None, true));
}

/// A later span (`--from T`, or the stationary span the sweep uses) takes every statistic over
/// [T, end]: the velocity statistics from the snapshots in the span, since the recorded ones
/// cover the whole record, and the jumps that start in it. Checked against the snapshots'
/// velocities read here and a two-pass mean and skewness.
#[test]
fn online_statistics_of_a_later_span_come_from_that_span() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron")
        .unwrap()
        .replace("duration: 0.02,", "duration: 0.006,")
        .replace("series_interval: 0.001", "series_interval: 0.001, snapshot_interval: 0.0005");
    let path = dir.path().join("tiny.h5");
    run_into(&text, &path, 0.006);
    let file = hdf5::File::open(&path).unwrap();
    let times: Vec<f64> = file.dataset("statistics/time").unwrap().read_raw().unwrap();
    let middle = times[times.len() / 2];
    let later = bedload::analyze::online(&path, None, bedload::analyze::SeriesFrom::Time(middle), None).unwrap();
    let (mut u, mut w_up, mut w_down, mut used) = (Vec::new(), 0, 0, 0);
    let snapshots = file.group("snapshots").unwrap();
    for name in snapshots.member_names().unwrap() {
        let g = snapshots.group(&name).unwrap();
        let t: f64 = g.attr("time").unwrap().read_scalar().unwrap();
        if t >= middle && g.attr("closing").is_err() {
            let v: Vec<f64> = g.dataset("velocity").unwrap().read_raw().unwrap();
            u.extend(v.chunks_exact(3).map(|v| v[0]));
            w_up += v.chunks_exact(3).filter(|v| v[2] >= 0.0).count();
            w_down += v.chunks_exact(3).filter(|v| v[2] < 0.0).count();
            used += 1;
        }
    }
    assert!(used >= 4, "{used} snapshots in the span");
    assert_eq!(later.velocity_source, format!("{used} snapshots from t = {middle} s"));
    assert_eq!(later.all.samples as usize, u.len());
    let n = u.len() as f64;
    let mean = u.iter().sum::<f64>() / n;
    let m2 = u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let m3 = u.iter().map(|x| (x - mean).powi(3)).sum::<f64>() / n;
    assert!((later.all.mean[0] / mean - 1.0).abs() < 1e-12, "{} vs {mean}", later.all.mean[0]);
    let skewness = m3 / m2.powf(1.5);
    assert!((later.all.skewness[0] - skewness).abs() < 1e-6 * skewness.abs().max(1.0), "{} vs {skewness}", later.all.skewness[0]);
    assert_eq!(later.all.up_down_ratio, w_up as f64 / w_down as f64);
    // The whole record's come from every flow step, as recorded; they differ from the span's.
    let whole = bedload::analyze::online(&path, None, bedload::analyze::SeriesFrom::Start, None).unwrap();
    let recorded: f64 = file.group("statistics/all/u").unwrap().attr("samples").unwrap().read_scalar().unwrap();
    assert_eq!((whole.velocity_source.as_str(), whole.all.samples), ("every flow step", recorded));
    assert!(whole.all.mean[0] != later.all.mean[0]);
    // The jumps: those that start in the span.
    let t_start: Vec<f64> = file.dataset("statistics/jumps/t_start").unwrap().read_raw().unwrap();
    let censored: Vec<u64> = file.dataset("statistics/jumps/censored").unwrap().read_raw().unwrap();
    let complete = t_start.iter().zip(&censored).filter(|&(&t, &c)| t >= middle && c == 0).count();
    assert_eq!(later.jumps, complete);
    // The intervals: blocks of the given length from the span's start; each estimate is the
    // statistic of the span's whole blocks, and its interval holds it.
    let blocked = bedload::analyze::online(&path, None, bedload::analyze::SeriesFrom::Time(middle), Some(2.5e-4)).unwrap();
    let u = blocked.uncertainty.expect("intervals over the span");
    assert_eq!((u.blocks.start, u.blocks.length, u.blocks.short_blocks), (middle, 2.5e-4, false));
    let activity: Vec<u64> = file.dataset("statistics/activity").unwrap().read_raw().unwrap();
    let in_blocks: Vec<f64> =
        times.iter().zip(&activity).filter(|(&t, _)| u.blocks.block_of(t).is_some()).map(|(_, &a)| a as f64).collect();
    assert!(in_blocks.len() > 2, "{in_blocks:?}");
    let mean_activity = u.mean_activity.expect("an activity interval");
    assert_eq!(mean_activity.estimate, in_blocks.iter().sum::<f64>() / in_blocks.len() as f64);
    let moving = u.all.expect("velocity intervals from the snapshots");
    let skew = moving.skewness[0].expect("an interval of the skewness of u");
    for i in [mean_activity, skew] {
        assert!(i.low <= i.estimate && i.estimate <= i.high, "{i:?}");
    }
}

/// `analyze sweep` over coupled runs: the recorded statistics, and θ (Eq. 6) from the stress at
/// the bed surface, u*² = ⟨G⟩ (h − z_b), over the second half of each run, ⟨G⟩ computed here
/// from the file; the wall's θ beside it.
#[test]
fn analyze_sweep_reads_coupled_runs() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap().replace("duration: 0.02,", "duration: 0.006,");
    let mut files = Vec::new();
    for density in [1161, 1347] {
        let path = dir.path().join(format!("tiny_{density}.h5"));
        run_into(&text.replace("density: 1161", &format!("density: {density}")), &path, 0.006);
        files.push(path);
    }
    let report = bedload::analyze::sweep(&files, None, 0.0125, None, Some(1e-3)).unwrap();
    assert_eq!(report.runs.len(), 2);
    for row in &report.runs {
        let file = hdf5::File::open(&row.file).unwrap();
        let g: Vec<f64> = file.dataset("flow/series/pressure_gradient").unwrap().read_raw().unwrap();
        let flow_times: Vec<f64> = file.dataset("flow/series/time").unwrap().read_raw().unwrap();
        // One span for everything in the row: far too short to be stationary, so the second
        // half of the statistics' series, which is where the activity statistics start too.
        let friction = row.friction.expect("a coupled run's u* both ways");
        let stats_times: Vec<f64> = file.dataset("statistics/time").unwrap().read_raw().unwrap();
        assert_eq!((friction.from, friction.stationary), (stats_times[stats_times.len() / 2], false));
        let online =
            bedload::analyze::online(std::path::Path::new(&row.file), None, bedload::analyze::SeriesFrom::Stationary, None).unwrap();
        assert_eq!(online.series_from, friction.from);
        let later = &g[flow_times.partition_point(|&t| t < friction.from)..];
        assert!(later.len() > 2 && later.len() < g.len() - 2, "{} of {}", later.len(), g.len());
        let density = if row.file.contains("1347") { 1347.0 } else { 1161.0 };
        let h_above = 0.01 - friction.bed_surface;
        let theta = 1000.0 * later.iter().sum::<f64>() / later.len() as f64 * h_above / ((density - 1000.0) * 9.81 * 8e-4);
        assert!((row.theta - theta).abs() < 1e-12 * theta, "{} vs {theta}", row.theta);
        assert!((friction.theta_wall / theta - 0.01 / h_above).abs() < 1e-12, "{friction:?}");
        assert!(row.skewness_u.is_some() || row.skewness_w.is_some(), "statistics read");
        // θ's interval comes from the span's blocks (of 1 ms, given, each holding a row of the
        // flow series); its estimate, from their whole blocks, is near the span's θ.
        let interval = friction.theta_bed_interval.expect("θ's interval");
        assert!(interval.low <= interval.estimate && interval.estimate <= interval.high, "{interval:?}");
        assert!((interval.estimate / row.theta - 1.0).abs() < 0.05, "{interval:?} for θ = {}", row.theta);
        assert!(row.uncertainty.as_ref().is_some_and(|u| u.mean_activity.is_some()), "the span's intervals");
        // How far the record goes and how the run ended.
        assert_eq!(row.record_end, stats_times.last().copied());
        assert_eq!((row.status.as_deref(), row.ended_stationary), (Some("complete"), false));
    }
    // Sorted by θ: the heavier grain has the smaller one.
    assert!(report.runs[0].theta < report.runs[1].theta && report.runs[0].file.contains("1347"));

    // A run whose file is gone joins a sweep through the report an earlier sweep wrote of it:
    // the same rows, bit for bit (JSON's numbers read back exactly), and its own figures,
    // copied from beside the report.
    let earlier = dir.path().join("earlier");
    let one = bedload::analyze::sweep(&files[..1], None, 0.0125, Some(&earlier), Some(1e-3)).unwrap();
    let report_file = earlier.join("sweep.json");
    std::fs::write(&report_file, serde_json::to_string_pretty(&one).unwrap()).unwrap();
    let out = dir.path().join("merged");
    let merged = bedload::analyze::sweep(&[report_file.clone(), files[1].clone()], None, 0.0125, Some(&out), Some(1e-3)).unwrap();
    assert_eq!(serde_json::to_string(&merged).unwrap(), serde_json::to_string(&report).unwrap());
    let stem = files[0].file_stem().unwrap();
    for figure in ["activity/activity_pdf.png", "stationarity.png"] {
        assert!(earlier.join(stem).join(figure).is_file(), "{figure} made beside the report");
        assert!(out.join(stem).join(figure).is_file(), "{figure} copied into the sweep");
    }
    // The same run twice (its file and its report) is refused, as is a file that is no report.
    let twice = bedload::analyze::sweep(&[report_file.clone(), files[0].clone()], None, 0.0125, None, Some(1e-3));
    assert!(twice.is_err_and(|e| e.message.contains("twice")));
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, "{\"runs\": [{\"file\": 3}]}").unwrap();
    let message = bedload::analyze::sweep(&[broken], None, 0.0125, None, None).err().expect("an error").to_string();
    assert!(message.contains("broken.json") && message.contains("line 1 column") && message.contains("analyze sweep --json"), "{message}");
}

/// `flow.statistics_from`: the transport statistics and the plane counts start there (after a
/// start-up transient), one sample per flow step from then on, every grain in each.
#[test]
fn transport_statistics_start_at_statistics_from() {
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron")
        .unwrap()
        .replace("field_interval: 0.01,", "field_interval: 0.01,\n        statistics_from: 0.003,");
    assert!(text.contains("statistics_from: 0.003"));
    let mut sim = build(&text);
    sim.run_until(0.006).unwrap();
    let flow_times: Vec<f64> = sim.world.resource::<bedload::systems::resources::FlowRecord>().rows.iter().map(|r| r.time).collect();
    let stats = &sim.world.resource::<bedload::systems::resources::TransportStatistics>().statistics;
    let plane = sim.world.resource::<bedload::systems::resources::ControlPlane>();
    assert!(!stats.activity.is_empty() && stats.activity.iter().all(|a| a.0 >= 0.003), "{:?}", stats.activity);
    assert!(stats.activity.first().unwrap().0 < 0.003 + 5e-4, "the first sample is the first flow step after 0.003 s");
    assert_eq!(plane.counts.len(), stats.activity.len());
    assert_eq!(stats.all.moments[0].count as usize, 30 * stats.activity.len());
    assert!(flow_times.iter().any(|&t| t < 0.003), "the flow record itself starts at 0");
}

/// The driving gradient that holds a laminar bulk velocity is G = 3νU/h² (the free-slip
/// channel's u = G z(2h − z)/(2ν)). The reported one (`flow/series/pressure_gradient`), once
/// the discrete profile is steady, meets it on the paper's stretched grid (γ = 2) with an error
/// that falls at second order, and the same for any Δt. ν = 1e-4 m²/s makes the viscous time h²/ν 1 s, so 4 s is steady.
/// (The analytic parabola itself, as a start, gives G with the first-order error of the wall
/// cell's one-sided gradient, Δz₀/(4h); it relaxes away on that time.)
#[test]
fn laminar_driving_gradient_is_three_nu_u_over_h_squared() {
    let (nu, u, h): (f64, f64, f64) = (1e-4, 0.05, 0.01);
    let laminar = 3.0 * nu * u / (h * h);
    let steady = |nz: usize, dt: f64| {
        let text = format!(
            r#"Scene(
    name: "laminar_bulk",
    domain: Domain(lx: 0.02, ly: 0.02, lz: {h}),
    fluid: Fluid(density: 1000, kinematic_viscosity: {nu:e}),
    flow: Flow(grid: FlowGrid(nx: 4, ny: 4, nz: {nz}), stretching: 2.0, forcing: BulkVelocity({u}), step: Fixed({dt}), initial: Laminar(perturbation: 0.0)),
    time: TimeStepping(duration: 4.0),
)"#
        );
        let mut sim = build(&text);
        sim.run_until(4.0).unwrap();
        let g = sim.world.resource::<bedload::systems::resources::FlowField>().solver.pressure_gradient;
        eprintln!("nz = {nz}, Δt = {dt}: G = {g:.10e}, 3νU/h² = {laminar:.10e}, relative error {:.3e}", g / laminar - 1.0);
        g
    };
    let errors: Vec<f64> = [16, 32, 64].iter().map(|&nz| (steady(nz, 0.01) / laminar - 1.0).abs()).collect();
    assert!(errors[0] < 1e-2, "{errors:?}");
    assert!(errors[1] < errors[0] / 3.5 && errors[2] < errors[1] / 3.5, "second order: {errors:?}");
    // The steady state is the grid's, not the step's (a forcing outside the implicit step
    // would move it by 1 % here).
    let (coarse, fine) = (steady(32, 0.01), steady(32, 0.002));
    assert!((coarse / fine - 1.0).abs() < 1e-9, "G = {coarse} at Δt = 0.01 s, {fine} at 0.002 s");
}

/// θ of a laminar, one-way coupled run from the wall's total stress (Eq. 6 with u*² = ⟨G⟩ h) against
/// the hand value at G = 3νU/h²: 1000 × 1.5045e-3 × 0.01 / (161 × 9.81 × 8e-4) = 0.0119071.
/// On 64 cells the start's G is within 4e-4 of 3νU/h² (the wall cell's Δz₀/(4h)).
#[test]
fn laminar_theta_is_the_hand_value() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron")
        .unwrap()
        .replace(
            "grid: FlowGrid(nx: 8, ny: 8, nz: 16),",
            "grid: FlowGrid(nx: 8, ny: 8, nz: 64), stretching: 2.0, initial: Laminar(perturbation: 0.0), coupling: OneWay,",
        )
        .replace("duration: 0.02,", "duration: 0.004,");
    let path = dir.path().join("laminar.h5");
    run_into(&text, &path, 0.004);
    let f = bedload::analyze::laden_friction(&path, None).unwrap();
    assert!((f.theta_wall / 0.0119071 - 1.0).abs() < 6e-4, "θ at the wall = {}", f.theta_wall);
    // At the bed surface the column above it, h − z_b, drives: θ scales by (h − z_b)/h (z_b is
    // tested in `analysis::bed`; here the 30 grains are still falling from where they were put).
    assert!(f.bed_surface > 0.0 && f.bed_surface < 0.005, "z_b = {}", f.bed_surface);
    assert!((f.theta_bed / (f.theta_wall * (0.01 - f.bed_surface) / 0.01) - 1.0).abs() < 1e-12, "{f:?}");
}

/// Under a fixed gradient the column may still be speeding up, and then the wall holds less
/// than ⟨G⟩ h: its momentum h dU/dt = G h − τ_w/ρ_f. A laminar channel at G₁ = 1.5e-3 m/s²
/// driven at G₂ = 2 G₁ (one-way, so that the grains take nothing from it) keeps nearly its old
/// wall stress G₁ h over 20 ms while U rises at about G₂ − G₁: u* from the wall's total stress
/// must be the mean of the wall shear the solver reports, not √(G₂ h) (a factor √2 off).
#[test]
fn theta_under_a_fixed_gradient_counts_the_column_speeding_up() {
    let dir = tempfile::tempdir().unwrap();
    let start = dir.path().join("start.h5");
    let flow = r#"Scene(
        name: "laminar_start",
        domain: Domain(lx: 0.006, ly: 0.006, lz: 0.01),
        fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
        flow: Flow(grid: FlowGrid(nx: 8, ny: 8, nz: 16), forcing: PressureGradient(1.5e-3), step: Fixed(5e-4)),
        time: TimeStepping(duration: 5e-4),
    )"#;
    run_into(flow, &start, 5e-4);
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap().replace(
        "forcing: BulkVelocity(0.05),",
        &format!("forcing: PressureGradient(3e-3), coupling: OneWay, initial: File(path: {start:?}),"),
    );
    let path = dir.path().join("speeding_up.h5");
    run_into(&text, &path, 0.02);
    let f = bedload::analyze::laden_friction(&path, None).unwrap();
    let file = hdf5::File::open(&path).unwrap();
    let shear: Vec<f64> = file.dataset("flow/series/wall_shear").unwrap().read_raw().unwrap();
    let later = &shear[shear.len() / 2..];
    let mean_shear = later.iter().sum::<f64>() / later.len() as f64;
    assert!((mean_shear / (1.5e-3 * 0.01) - 1.0).abs() < 0.05, "the wall still holds about G₁ h: {mean_shear:e}");
    assert!((f.u_star_wall.powi(2) / mean_shear - 1.0).abs() < 2e-3, "u*² = {:e}, ⟨τ_w⟩/ρ = {mean_shear:e}", f.u_star_wall.powi(2));
    // At the bed surface the same acceleration is taken off the column above the bed.
    let bed = 3e-3 * (0.01 - f.bed_surface) - (3e-3 - f.u_star_wall.powi(2) / 0.01) * 0.01;
    assert!((f.u_star_bed.powi(2) / bed - 1.0).abs() < 1e-9, "{f:?}");
    // The drive alone, as if U were steady: θ = ρ_f G (h − z_b) / ((ρ_s − ρ_f) g d), above the
    // bed's θ by what speeds the column up (here about half the drive).
    let drive = 1000.0 * 3e-3 * (0.01 - f.bed_surface) / (161.0 * 9.81 * 8e-4);
    let theta_drive = f.theta_drive.expect("the drive's θ");
    assert!((theta_drive / drive - 1.0).abs() < 1e-9, "{theta_drive} against {drive}");
    assert!(theta_drive > 1.5 * f.theta_bed, "{f:?}");
}

/// A run file whose series disagree in length (cut short in an odd way, or written by a
/// failing run) gets a clear error naming both series, not a panic: from θ's reading (as at
/// the close of a run) and from the statistics' reading.
#[test]
fn series_of_different_lengths_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap().replace("duration: 0.02,", "duration: 0.004,");
    let path = dir.path().join("tiny.h5");
    run_into(&text, &path, 0.004);
    assert!(bedload::analyze::laden_friction(&path, None).is_ok());
    let shorten = |name: &str| {
        let file = hdf5::File::open_rw(&path).unwrap();
        let d = file.dataset(name).unwrap();
        d.resize(d.size() - 1).unwrap();
    };
    shorten("flow/series/bulk_velocity");
    let e = bedload::analyze::laden_friction(&path, None).unwrap_err().to_string();
    assert!(e.contains("flow/series/bulk_velocity has") && e.contains("but flow/series/time has"), "{e}");
    shorten("statistics/activity");
    let Err(e) = bedload::analyze::online(&path, None, bedload::analyze::SeriesFrom::Stationary, None) else {
        panic!("statistics of uneven series read");
    };
    let e = e.to_string();
    assert!(e.contains("statistics/activity has") && e.contains("statistics/time has"), "{e}");
}
