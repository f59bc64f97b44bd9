//! Starting a larger box from a smaller one (`File(path, tiles)`, `Run(path, tiles)`): the flow
//! and the grains repeated into every tile are the small box's state, and they stay so as they
//! evolve (a periodic state on the small box is one on the large box), to round-off.

use bedload::systems::simulation::Simulation;
use std::path::Path;

fn simulation(text: &str, path: &Path) -> Simulation {
    std::fs::write(path, text).unwrap();
    Simulation::from_scene_file(path).unwrap_or_else(|e| panic!("{e}"))
}

/// The largest |big − small repeated| over a field on nx × ny planes, against the largest |small|.
fn tiling_error(small: &[f64], big: &[f64], (nx, ny): (usize, usize), tiles: (usize, usize)) -> f64 {
    let repeated = bedload::setup::flow::tiled(small, (nx, ny), tiles);
    assert_eq!(repeated.len(), big.len());
    let scale = small.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    repeated.iter().zip(big).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale
}

/// A perturbed open channel on 8 × 8 × 16, its field repeated 2 × 3 times on 16 × 24 × 16: equal
/// at the start and after 30 steps, to 1e-12 of the largest velocity.
#[test]
fn a_tiled_flow_is_the_small_flow_repeated_and_stays_so() {
    let dir = tempfile::tempdir().unwrap();
    let channel = |lx: f64, ly: f64, nx: usize, ny: usize, initial: &str| {
        format!(
            "Scene(name: \"channel\", domain: Domain(lx: {lx}, ly: {ly}, lz: 0.04),
                fluid: Fluid(density: 1000, kinematic_viscosity: 1.0e-6),
                flow: Flow(grid: FlowGrid(nx: {nx}, ny: {ny}, nz: 16), stretching: 2.0, forcing: BulkVelocity(0.05),
                    step: Fixed(0.01), initial: {initial}),
                time: TimeStepping(duration: 0.3))"
        )
    };
    let start = dir.path().join("start.h5");
    let mut first = simulation(&channel(0.04, 0.02, 8, 8, "Laminar(perturbation: 0.01)"), &dir.path().join("start.ron"));
    first.open_output(&start).unwrap();
    first.run_until(0.2).unwrap();
    first.finish("complete").unwrap();

    let from = |tiles: &str| format!("File(path: {:?}, tiles: {tiles})", start.display().to_string());
    let mut small = simulation(&channel(0.04, 0.02, 8, 8, &from("(1, 1)")), &dir.path().join("small.ron"));
    let mut big = simulation(&channel(0.08, 0.06, 16, 24, &from("(2, 3)")), &dir.path().join("big.ron"));
    for steps in [0, 30] {
        small.run_steps(steps).unwrap();
        big.run_steps(steps).unwrap();
        let (a, b) = (small.solver().velocity(), big.solver().velocity());
        for (name, s, l) in [("u", &a.0, &b.0), ("v", &a.1, &b.1), ("w", &a.2, &b.2)] {
            let error = tiling_error(s, l, (8, 8), (2, 3));
            assert!(error < 1e-12, "{name} after {steps} steps: {error:e}");
        }
        let (gs, gb) = (small.solver().pressure_gradient, big.solver().pressure_gradient);
        // The gradient that holds U is a difference of near-equal numbers: round-off shows more.
        assert!((gs - gb).abs() <= 1e-9 * gs.abs(), "G {gs:e} and {gb:e} after {steps} steps");
    }
    assert!(small.solver().time > 0.29, "{}", small.solver().time);

    // A grid or box that is not the tiles' is refused with the one that would be.
    let error =
        Simulation::from_scene_text(&channel(0.08, 0.06, 16, 16, &from("(2, 3)")), &dir.path().join("bad.ron")).err().unwrap().to_string();
    assert!(error.contains("flow.initial") && error.contains("16 x 24 x 16"), "{error}");
    let error =
        Simulation::from_scene_text(&channel(0.08, 0.05, 16, 24, &from("(2, 3)")), &dir.path().join("bad.ron")).err().unwrap().to_string();
    assert!(error.contains("flow.initial") && error.contains("ly: 0.06"), "{error}");
}

/// The tiny coupled scene on a grid bed, its grains and flow repeated 2 × 2 times: every copy of
/// a grain moves as the grain does in the small box over 400 DEM steps (contacts across the
/// tiles' seams included), to 1e-12 m.
#[test]
fn tiled_grains_in_a_tiled_flow_move_as_the_small_boxs_do() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap();
    // Dropped close to the bed under stronger gravity, so that they touch it and each other.
    let small_text = tiny
        .replace("layout: Hexagonal", "layout: Grid(nx: 7, ny: 7)")
        .replace("z_min: 0.0013, z_max: 0.004", "z_min: 0.0009, z_max: 0.0022")
        .replace("    forces: [Gravity, Drag],", "    gravity: (0.0, 0.0, -100.0),\n    forces: [Gravity, Drag],");
    assert!(small_text.contains("Grid(nx: 7") && small_text.contains("z_max: 0.0022") && small_text.contains("-100.0"));
    let start = dir.path().join("start.h5");
    let mut first = simulation(&small_text, &dir.path().join("start.ron"));
    first.open_output(&start).unwrap();
    first.run(u64::MAX, |_| {}).unwrap();
    first.finish("complete").unwrap();
    assert!(first.contact_state().stats.contacts > 10, "{:?}", first.contact_state().stats);

    let from = |text: &str, tiles: &str| {
        let file = format!("{:?}", start.display().to_string());
        let placement = text.find("placement: Random").unwrap();
        let end = placement + text[placement..].find("))").unwrap() + 1;
        let text = format!("{}placement: Run(path: {file}, tiles: {tiles}){}", &text[..placement], &text[end..]);
        text.replace("field_interval: 0.01,", &format!("field_interval: 0.01, initial: File(path: {file}, tiles: {tiles}),"))
    };
    let small = from(&small_text, "(1, 1)");
    let big = from(
        &small_text
            .replace("lx: 0.006, ly: 0.006", "lx: 0.012, ly: 0.012")
            .replace("Grid(nx: 7, ny: 7)", "Grid(nx: 14, ny: 14)")
            .replace("FlowGrid(nx: 8, ny: 8,", "FlowGrid(nx: 16, ny: 16,"),
        "(2, 2)",
    );
    assert!(
        big.contains("Run(path: ") && big.contains("tiles: (2, 2))") && big.contains("lx: 0.012") && big.contains("nx: 16, ny: 16"),
        "{big}"
    );
    let mut small = simulation(&small, &dir.path().join("small.ron"));
    let mut big = simulation(&big, &dir.path().join("big.ron"));
    // At the start each copy is its grain moved by whole tiles, x fastest.
    let (s, b) = (small.grains(), big.grains());
    for (k, p) in b.positions.iter().enumerate() {
        let (tile, i) = (k / s.positions.len(), k % s.positions.len());
        let shift = glam::DVec3::new((tile % 2) as f64 * 0.006, (tile / 2) as f64 * 0.006, 0.0);
        assert_eq!(*p, s.positions[i] + shift, "copy {k}");
    }
    small.run_steps(400).unwrap();
    big.run_steps(400).unwrap();
    let (s, b) = (small.grains(), big.grains());
    let n = s.positions.len();
    assert_eq!(b.positions.len(), 4 * n);
    // Copies in tile order (x fastest); a grain that crossed the small box's seam is in the
    // next tile of the big box, so positions compare modulo the small box.
    let modulo = |d: f64| d - (d / 0.006).round() * 0.006;
    let mut largest = 0.0f64;
    for tile in 0..4 {
        let shift = glam::DVec3::new((tile % 2) as f64 * 0.006, (tile / 2) as f64 * 0.006, 0.0);
        for (i, p) in s.positions.iter().enumerate() {
            let d = b.positions[tile * n + i] - *p - shift;
            largest = largest.max(modulo(d.x).abs()).max(modulo(d.y).abs()).max(d.z.abs());
        }
    }
    assert!(largest < 1e-12, "{largest:e} m");
    assert!(s.velocities.iter().any(|v| v.length() > 1e-3), "the grains move");
}
