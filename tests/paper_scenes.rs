//! Every paper scene holds PAPER.md's Table 1 and Table 2 (issue 14): the full cases
//! (`scenes/paper_case_*.ron`), the reduced set (`paper_reduced_case_*.ron`) and the reduced
//! set at the larger DEM step (`paper_reduced_fast_case_*.ron`, whose step `tests/step_choice.rs`
//! checks), and the fixed-gradient set of `docs/results/pressure_drive/`, whose gradient gives
//! Table 2's θ. And `bedload check`'s θ line on each is Eq. 6 at PAPER.md's laden u*.

use bedload::dimensionless::{froude, reynolds, shields};
use bedload::scene::{BedLayout, DemStep, FlowForcing, FlowStep, FlowTop, ForceSpec, Placement, Scene};

/// Table 2: case, Re_p*, θ, ρ_s (kg/m³).
const TABLE_2: [(&str, f64, f64, f64); 8] = [
    ("0A", 6.47, 0.84, 1010.0),
    ("0B", 7.09, 0.59, 1017.0),
    ("1", 6.88, 0.12, 1080.0),
    ("2", 6.97, 0.10, 1096.0),
    ("3", 7.00, 0.08, 1121.0),
    ("4", 6.88, 0.06, 1161.0),
    ("5", 7.03, 0.04, 1241.0),
    ("6", 6.95, 0.03, 1347.0),
];

/// Table 1 and the method's settings that every set shares.
fn assert_table_1(scene: &Scene, what: &str) {
    let fluid = scene.fluid.expect("a coupled scene");
    assert_eq!((fluid.density, fluid.kinematic_viscosity), (1000.0, 1.003e-6), "{what}: ρ_f, ν");
    let m = scene.material_spec();
    assert_eq!((m.youngs_modulus, m.poisson_ratio, m.restitution, m.friction), (2.5e7, 0.45, 0.01, 0.6), "{what}: material");
    assert_eq!(scene.grains_spec().diameter, 8e-4, "{what}: d");
    assert_eq!(scene.domain.lz, 0.04, "{what}: z_L");
    assert_eq!(scene.gravity, (0.0, 0.0, -9.81), "{what}: g");
    assert_eq!(scene.forces, vec![ForceSpec::Gravity, ForceSpec::Drag], "{what}: drag is the paper's only fluid force");
    let flow = scene.flow.as_ref().expect("a flow");
    assert_eq!(flow.step, FlowStep::Fixed(7.28e-4), "{what}: Δt");
    assert_eq!(flow.top, FlowTop::FreeSlip, "{what}: the lid");
    assert_eq!(flow.stretching, 2.0, "{what}: the stretched grid");
    let grid = &flow.grid;
    assert!(matches!((grid.nx, grid.ny, grid.nz), (128, 256, 128) | (32, 32, 64)), "{what}: the paper's or the reduced grid");
}

/// Table 1's bulk velocity, and Re = 3632 and Fr = 0.15 from it.
fn assert_table_1_bulk_velocity(scene: &Scene, what: &str) {
    let fluid = scene.fluid.unwrap();
    assert_eq!(scene.flow.as_ref().unwrap().forcing, FlowForcing::BulkVelocity(0.091), "{what}: U");
    // Table 1's Re = 3632 and Fr = 0.15 from U, z_L and ν (3632 needs ν = 1.0022e-6; with
    // Table 1's own ν = 1.003e-6 it is 3629.1, 0.08 % below).
    let re = reynolds(0.091, scene.domain.lz, fluid.kinematic_viscosity);
    assert!((re / 3632.0 - 1.0).abs() < 1e-3, "{what}: Re = {re}");
    let fr = froude(0.091, 9.81, scene.domain.lz);
    assert!((fr - 0.15).abs() < 0.005, "{what}: Fr = {fr}");
}

fn dem_step(scene: &Scene) -> f64 {
    match scene.time.dem_step {
        Some(DemStep::Fixed(dt)) => dt,
        other => panic!("{}: a fixed DEM step, not {other:?}", scene.name),
    }
}

fn load(path: &str) -> Scene {
    Scene::from_file(path.as_ref()).unwrap_or_else(|e| panic!("{path}: {e}")).0
}

fn csv_rows(scene_path: &str, csv: &str) -> usize {
    let path = std::path::Path::new(scene_path).parent().unwrap().join(csv);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines().filter(|l| l.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '.')).count()
}

#[test]
fn every_paper_scene_holds_table_1_and_table_2() {
    for (case, _, _, density) in TABLE_2 {
        let full_path = format!("scenes/paper_case_{case}.ron");
        let full = load(&full_path);
        assert_table_1(&full, &full_path);
        assert_table_1_bulk_velocity(&full, &full_path);
        assert_eq!(full.grains_spec().density, density, "{full_path}: ρ_s");
        assert_eq!((full.domain.lx, full.domain.ly), (0.12, 0.06), "{full_path}: the box");
        let grid = &full.flow.as_ref().unwrap().grid;
        assert_eq!((grid.nx, grid.ny, grid.nz), (128, 256, 128), "{full_path}: the grid");
        // Δt_p = 5e-7 s, 1,456 DEM steps per flow step.
        assert_eq!(dem_step(&full), 5e-7, "{full_path}: Δt_p");
        assert_eq!(7.28e-4 / dem_step(&full), 1456.0, "{full_path}: Δt/Δt_p");
        // 48,510 grains on 4,851 hemispheres, the shared bed of the LAMMPS peer.
        let Placement::Csv { path } = &full.grains_spec().placement else { panic!("{full_path}: the shared bed's grains") };
        assert_eq!(csv_rows(&full_path, path), 48_510, "{full_path}: grains");
        let Some(BedLayout::Csv { path }) = full.bed.as_ref().map(|b| &b.layout) else { panic!("{full_path}: the shared bed") };
        assert_eq!(csv_rows(&full_path, path), 4_851, "{full_path}: hemispheres");
        assert_eq!(full.bed.as_ref().unwrap().radius, 4e-4, "{full_path}: hemisphere radius");

        for (set, ratio) in [("paper_reduced_case", 1456.0), ("paper_reduced_fast_case", 400.0)] {
            let path = format!("scenes/{set}_{case}.ron");
            let reduced = load(&path);
            assert_table_1(&reduced, &path);
            assert_table_1_bulk_velocity(&reduced, &path);
            assert_eq!(reduced.grains_spec().density, density, "{path}: ρ_s");
            let grid = &reduced.flow.as_ref().unwrap().grid;
            assert_eq!((grid.nx, grid.ny, grid.nz), (32, 32, 64), "{path}: the reduced grid");
            assert!((7.28e-4 / dem_step(&reduced) / ratio - 1.0).abs() < 1e-12, "{path}: Δt/Δt_p");
            // The full box's x:y ratio of hemispheres kept: 33 × 16 on 0.04 × 0.0196 m.
            assert_eq!(reduced.bed.as_ref().map(|b| &b.layout), Some(&BedLayout::Grid { nx: 33, ny: 16 }), "{path}: the bed");
        }
    }
}

/// The fixed-gradient set (`docs/results/pressure_drive/make_scenes.py`): Table 1 but for U,
/// which is its outcome, Table 2's ρ_s, and a gradient whose stress at the bed surface,
/// u*² = G (h − z_b) with z_b = 3.31 mm, gives Table 2's θ by Eq. 6 (computed here by hand) and
/// Re_p* within 5 % of Table 2's. Each run starts from its own spin-up, which holds a U that
/// scales with u* (case 4's 0.114 m/s at u* = 8.71e-3 m/s), from the shared bed and flow.
#[test]
fn every_fixed_gradient_case_is_driven_at_table_2s_shields_number() {
    let dir = "docs/results/pressure_drive";
    for (case, re_p, theta, density) in TABLE_2 {
        let (path, spinup_path) = (format!("{dir}/case{case}.ron"), format!("{dir}/case{case}_spinup.ron"));
        let (run, spinup) = (load(&path), load(&spinup_path));
        for (scene, what) in [(&run, &path), (&spinup, &spinup_path)] {
            assert_table_1(scene, what);
            assert_eq!(scene.grains_spec().density, density, "{what}: ρ_s");
            assert_eq!(dem_step(scene), 1.82e-6, "{what}: the fast set's Δt_p");
            assert_eq!(scene.bed.as_ref().map(|b| &b.layout), Some(&BedLayout::Grid { nx: 33, ny: 16 }), "{what}: the bed");
        }
        let FlowForcing::PressureGradient(g) = run.flow.as_ref().unwrap().forcing else { panic!("{path}: a fixed gradient") };
        let u_star = (g * (0.04 - 3.31e-3)).sqrt();
        let by_hand = 1000.0 * u_star * u_star / ((density - 1000.0) * 9.81 * 8e-4);
        assert!((by_hand / theta - 1.0).abs() < 1e-3, "{path}: θ = {by_hand} from G = {g}, Table 2 says {theta}");
        let re_p_run = u_star * 8e-4 / 1.003e-6;
        assert!((re_p_run / re_p - 1.0).abs() < 0.05, "{path}: Re_p* = {re_p_run}, Table 2 says {re_p}");
        let FlowForcing::BulkVelocity(u) = spinup.flow.as_ref().unwrap().forcing else { panic!("{spinup_path}: a held U") };
        assert!((u / (0.114 * u_star / 8.707e-3) - 1.0).abs() < 1e-3, "{spinup_path}: U = {u}");
        assert_eq!(spinup.time.duration, 1.0, "{spinup_path}: 1 s");
        // The chain: the run starts from its own spin-up's grains and flow, and writes its own file.
        let spun = format!("../../../runs/pressure_case_{case}_spinup.h5");
        assert_eq!(spinup.output.path.as_ref(), Some(&spun), "{spinup_path}: output");
        assert_eq!(run.grains_spec().placement, Placement::Run { path: spun, tiles: (1, 1) }, "{path}: grains");
        assert_eq!(run.output.path, Some(format!("../../../runs/pressure_case_{case}.h5")), "{path}: output");
    }
}

/// Table 2's own numbers agree through Eq. 6: θ from u* = Re_p* ν/d and the scene's ρ_s is
/// Table 2's θ to its printed digits. (This holds the densities to the table's θ.)
#[test]
fn table_2_theta_follows_from_its_particle_reynolds_number_and_the_scene_density() {
    for (case, re_p, theta, _) in TABLE_2 {
        let path = format!("scenes/paper_case_{case}.ron");
        let scene = load(&path);
        let fluid = scene.fluid.unwrap();
        let d = scene.grains_spec().diameter;
        let u_star = re_p * fluid.kinematic_viscosity / d;
        let from_table = shields(u_star, fluid.density, scene.grains_spec().density, 9.81, d);
        assert!((from_table - theta).abs() <= 0.005, "case {case}: θ = {from_table:.4} from Re_p* = {re_p}, Table 2 says {theta}");
    }
}

/// `bedload check` prints θ over PAPER.md's laden u* range (Eq. 6), and Table 2's θ at
/// Table 2's u* lies within its printed digits of that range; computed here by hand.
#[test]
fn check_prints_theta_at_the_papers_friction_velocity_for_every_case() {
    for (case, re_p, theta, density) in TABLE_2 {
        for path in [format!("scenes/paper_case_{case}.ron"), format!("scenes/paper_reduced_case_{case}.ron")] {
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_bedload")).args(["check", &path]).output().unwrap();
            let text = String::from_utf8_lossy(&out.stdout);
            let line = text.lines().find(|l| l.starts_with("θ at laden u*")).unwrap_or_else(|| panic!("{path}: no θ line in\n{text}"));
            let range = line.trim_start_matches("θ at laden u*").split_whitespace().next().unwrap();
            let (low, high) = range.split_once('–').unwrap_or_else(|| panic!("{path}: {line}"));
            let (low, high): (f64, f64) = (low.parse().unwrap(), high.parse().unwrap());
            // Eq. 6 by hand: ρ_f u*² / ((ρ_s − ρ_f) g d).
            let by_hand = |u: f64| 1000.0 * u * u / ((density - 1000.0) * 9.81 * 8e-4);
            assert!((low - by_hand(0.0081)).abs() <= 5e-4 && (high - by_hand(0.0089)).abs() <= 5e-4, "{path}: {line}");
            let at_table = by_hand(re_p * 1.003e-6 / 8e-4);
            assert!(at_table >= low - 5e-4 && at_table <= high + 5e-4, "{path}: θ = {at_table} at Table 2's u*, outside {line}");
            assert!((at_table - theta).abs() <= 0.005, "{path}: {at_table} vs Table 2's {theta}");
        }
    }
}
