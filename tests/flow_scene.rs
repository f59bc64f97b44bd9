//! Flow-only scenes: the ECS runner (FlowField, FlowSolve → FlowMeasure → FlowOutput), the
//! run file and its sidecar, restarts from a file, and the scene checks (issue 3, "Scenes",
//! "Initial conditions", "Diagnostics and output", verification 8).

use bedload::systems::simulation::Simulation;
use std::path::Path;

fn flow_scene(grid: (usize, usize, usize), forcing: &str, step: &str, initial: &str, duration: f64) -> String {
    format!(
        r#"Scene(
    name: "flow_test",
    domain: Domain(lx: 0.12, ly: 0.06, lz: 0.04),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.0e-6),
    flow: Flow(
        grid: FlowGrid(nx: {}, ny: {}, nz: {}),
        forcing: {forcing},
        step: {step},
        initial: {initial},
        field_interval: 0.05,
    ),
    time: TimeStepping(duration: {duration}),
    output: Output(series_interval: 0.01),
)"#,
        grid.0, grid.1, grid.2
    )
}

fn build(text: &str, path: &Path) -> Simulation {
    Simulation::from_scene_text(text, path).unwrap_or_else(|e| panic!("{e}"))
}

fn error(text: &str) -> String {
    match Simulation::from_scene_text(text, Path::new("flow.ron")) {
        Ok(_) => panic!("the scene should be refused"),
        Err(e) => e.to_string(),
    }
}

/// The laminar scene keeps its exact bulk velocity; the file holds the series, profiles and
/// fields that the README documents, and the XDMF names only datasets that exist.
#[test]
fn laminar_run_writes_a_complete_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = flow_scene((8, 8, 16), "PressureGradient(1.875e-5)", "Cfl(cfl: 1.0, max: 0.02)", "Laminar(perturbation: 0.0)", 0.2);
    let mut sim = build(&text, &dir.path().join("flow.ron"));
    let path = dir.path().join("laminar.h5");
    sim.open_output(&path).unwrap();
    let bulk = sim.solver().bulk_velocity();
    // The default stretching makes the discrete profile second-order accurate, not exact
    // (2.2e-3 off at n_z = 16, measured).
    let exact = 1.875e-5 * 0.04f64.powi(2) / (3.0 * 1e-6);
    assert!((bulk / exact - 1.0).abs() < 4e-3, "{bulk} vs {exact}");
    sim.run(1, |_| {}).unwrap();
    sim.finish("complete").unwrap();

    let file = hdf5::File::open(&path).unwrap();
    let status: hdf5::types::VarLenUnicode = file.attr("status").unwrap().read_scalar().unwrap();
    assert_eq!(status.as_str(), "complete");
    let series = file.group("flow/series").unwrap();
    let time: Vec<f64> = series.dataset("time").unwrap().read_raw().unwrap();
    assert!(time.len() >= 10 && time[0] == 0.0 && (time.last().unwrap() - 0.2).abs() < 1e-9, "{time:?}");
    let u_b: Vec<f64> = series.dataset("bulk_velocity").unwrap().read_raw().unwrap();
    assert!(u_b.iter().all(|u| (u / bulk - 1.0).abs() < 1e-12));
    for name in ["step", "dt", "cfl", "pressure_gradient", "wall_shear", "friction_velocity", "re_tau", "kinetic_energy", "max_divergence"]
    {
        assert!(series.link_exists(name), "{name}");
    }
    let samples: f64 = file.group("flow/profiles").unwrap().attr("samples").unwrap().read_scalar().unwrap();
    assert!(samples >= 10.0);
    let fields = file.group("flow/fields").unwrap().member_names().unwrap();
    assert_eq!(fields.len(), 5, "{fields:?}"); // t = 0, 0.05, 0.1, 0.15 and the last
    let w = file.dataset("flow/fields/000001/w").unwrap();
    assert_eq!(w.shape(), vec![17, 8, 8]);

    let xmf = std::fs::read_to_string(path.with_extension("xmf")).unwrap();
    for item in xmf.split("laminar.h5:").skip(1) {
        let name = item.split('<').next().unwrap();
        assert!(file.link_exists(name), "{name} in the XDMF but not in the file");
    }
}

/// `initial: File(...)` continues from the last field of an earlier run on the same grid,
/// and refuses a field from another grid, naming both.
#[test]
fn a_run_restarts_from_the_last_field_of_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let first = flow_scene((8, 8, 12), "BulkVelocity(0.05)", "Cfl(cfl: 1.0, max: 0.02)", "Laminar(perturbation: 0.005)", 0.1);
    let mut sim = build(&first, &dir.path().join("first.ron"));
    sim.open_output(&dir.path().join("first.h5")).unwrap();
    sim.run(1, |_| {}).unwrap();
    sim.finish("complete").unwrap();
    let (u, _, w) = sim.solver().velocity();

    let second = flow_scene((8, 8, 12), "BulkVelocity(0.05)", "Cfl(cfl: 1.0, max: 0.02)", r#"File(path: "first.h5")"#, 0.1);
    let restarted = build(&second, &dir.path().join("second.ron"));
    let (u2, _, w2) = restarted.solver().velocity();
    let scale = 0.05;
    assert!(u.iter().zip(&u2).chain(w.iter().zip(&w2)).all(|(a, b)| (a - b).abs() < 1e-12 * scale));

    let other = flow_scene((8, 8, 16), "BulkVelocity(0.05)", "Cfl(cfl: 1.0, max: 0.02)", r#"File(path: "first.h5")"#, 0.1);
    let e = match Simulation::from_scene_text(&other, &dir.path().join("other.ron")) {
        Ok(_) => panic!("a field of another grid must be refused"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("flow.initial") && e.contains("8 x 8 x 12") && e.contains("8 x 8 x 16"), "{e}");
}

/// A fixed Δt above the RK3 limit for the initial field is refused up front with the value
/// that would work, located in the file.
#[test]
fn an_unstable_fixed_step_is_refused_with_the_step_that_works() {
    let text = flow_scene((8, 8, 16), "BulkVelocity(0.091)", "Fixed(0.5)", "Laminar(perturbation: 0.0)", 1.0);
    let e = error(&text);
    assert!(e.contains("flow.ron:8:") && e.contains("flow.step") && e.contains("Fixed(5e-1)") && e.contains("dt ≤"), "{e}");
    let suggested: f64 = e.split("dt ≤ ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    let fixed = text.replace("Fixed(0.5)", &format!("Fixed({})", 0.99 * suggested));
    let mut sim = build(&fixed, Path::new("flow.ron"));
    sim.run_steps(3).unwrap();
}

/// Bad flow settings name the field, the value and what is allowed.
#[test]
fn bad_flow_settings_are_refused_clearly() {
    let base = flow_scene((8, 8, 16), "BulkVelocity(0.091)", "Cfl(cfl: 1.0, max: 0.02)", "Laminar(perturbation: 0.0)", 1.0);
    let e = error(&base.replace("nx: 8", "nx: 7"));
    assert!(e.contains("flow.grid") && e.contains("nx: 7") && e.contains("even"), "{e}");
    let e = error(&base.replace("cfl: 1.0", "cfl: 2.5"));
    assert!(e.contains("flow.step") && e.contains("√3"), "{e}");
    let e = error(&base.replace("BulkVelocity(0.091)", "BulkVelocity(-1)"));
    assert!(e.contains("flow.forcing") && e.contains("> 0"), "{e}");
    let e = error(&base.replace("    fluid: Fluid(density: 1000, kinematic_viscosity: 1.0e-6),\n", ""));
    assert!(e.contains("`fluid`") && e.contains("a flow needs a fluid"), "{e}");
    let e = error(&base.replace("initial: Laminar(perturbation: 0.0)", "initial: Turbulent"));
    assert!(e.contains("flow.ron:") && e.contains("Turbulent"), "{e}");
}

/// A flow-only scene spawns no entity at all: no grains, no bed.
#[test]
fn a_flow_only_scene_spawns_no_grains() {
    let text = flow_scene((8, 8, 16), "BulkVelocity(0.091)", "Cfl(cfl: 1.0, max: 0.02)", "Laminar(perturbation: 0.0)", 1.0);
    let mut sim = build(&text, Path::new("flow.ron"));
    let grains = sim.world.query::<&bedload::systems::components::Position>().iter(&sim.world).count();
    assert_eq!(grains, 0);
    sim.run_steps(2).unwrap();
    assert_eq!(sim.solver().step, 2);
}
