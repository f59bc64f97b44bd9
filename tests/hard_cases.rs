//! Hard cases: violent and heavily damped impacts, a grain dropped onto a dense bed, and runs
//! that must stop with a diagnostic (step, grain, numbers) and a valid file.

mod common;
use bedload::contact::{hertz_peak_overlap, MaterialProperties, PairConstants};
use bedload::systems::components::Velocity;
use bedload::systems::simulation::Simulation;
use common::*;
use std::io::Write;
use std::path::Path;

/// Two of the paper's grains meet head-on at 1 m/s with the Auto step: the run stays stable
/// and the peak overlap is Hertz's, (15 m* v² / (16 Y* √R*))^{2/5} (3.4 % of R), within 0.5 %.
#[test]
fn head_on_impact_at_one_metre_per_second() {
    let placement = "List([GrainInit(position: (0.0045, 0.005, 0.005), velocity: (0.5, 0, 0)), GrainInit(position: (0.0055, 0.005, 0.005), velocity: (-0.5, 0, 0))])";
    let text =
        scene("hard", (0.01, 0.01, 0.01), 1.0, placement, "gravity: (0, 0, 0), time: TimeStepping(dem_step: Auto(0.02), duration: 0.002)");
    let mut sim = build(&text);
    let mut peak = 0.0f64;
    while sim.clock().time < 0.002 {
        sim.step().expect("stable");
        peak = peak.max(sim.contact_state().stats.max_overlap_ratio * RADIUS);
    }
    let m = MaterialProperties { youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 1.0, friction: 0.6 };
    let c = PairConstants::between(&m, &m, false);
    let theory = hertz_peak_overlap(0.5 * mass(), 0.5 * RADIUS, c.effective_youngs, 1.0);
    assert!((peak / theory - 1.0).abs() < 5e-3, "peak overlap {peak:e} vs Hertz {theory:e}");
    let g = sim.grains();
    assert!((g.velocities[1].x - g.velocities[0].x - 1.0).abs() < 1e-3, "elastic rebound: {:?}", g.velocities);
}

/// e = 0.01 at the largest step the engine accepts for the scene's impact speed (0.2 m/s):
/// the wall impact stays bounded and rebounds with 0 < e_measured < 0.01.
#[test]
fn heavily_damped_impact_at_the_largest_accepted_step() {
    let placement = "List([GrainInit(position: (0.005, 0.005, 0.0004), velocity: (0, 0, -0.2))])";
    let base = scene(
        "damped",
        (0.01, 0.01, 0.01),
        0.01,
        placement,
        "gravity: (0, 0, 0), time: TimeStepping(dem_step: Fixed(1e-7), duration: 0.002, impact_velocity: 0.2)",
    );
    let limit = build(&base).derived.unwrap().stable_step;
    let text = base.replace("Fixed(1e-7)", &format!("Fixed({:e})", limit * 0.999));
    let mut sim = build(&text);
    sim.run_until(0.002).expect("stable at the limit");
    let w = sim.grains().velocities[0].z;
    let e = w / 0.2;
    assert!(e > 0.0 && e < 0.01, "restitution {e} at dt = {:e} s", limit * 0.999);
    // One step beyond the limit is refused with the value that would work.
    let refused = Simulation::from_scene_text(&base.replace("Fixed(1e-7)", &format!("Fixed({:e})", limit * 1.01)), Path::new("t.ron"));
    let message = refused.err().expect("refused").to_string();
    assert!(message.contains("time.dem_step") && message.contains("stability limit") && message.contains("use Fixed("), "{message}");
}

/// A grain thrown at 1 m/s onto the top of the settled 4,998-grain LAMMPS bed: no
/// failure, it is caught by the bed, and nothing escapes.
#[test]
fn grain_dropped_onto_a_dense_bed() {
    let bed = std::fs::read_to_string("../shared/bench/lammps/bed_4998_mobile.csv").unwrap();
    let rows: Vec<Vec<f64>> = bed.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let top = rows.iter().max_by(|a, b| a[2].total_cmp(&b[2])).unwrap().clone();
    let mut csv = tempfile::Builder::new().suffix(".csv").tempfile().unwrap();
    write!(csv, "{bed}").unwrap();
    writeln!(csv, "{},{},{},0,0,-1", top[0], top[1], top[2] + 2.0 * RADIUS + 2e-5).unwrap();
    let text = format!(
        r#"Scene(
    name: "drop",
    domain: Domain(lx: 0.0388571428571414, ly: 0.0190909090909089, lz: 0.04),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Csv(path: "{}")),
    bed: Bed(radius: 4e-4, layout: Csv(path: "{}/../shared/bench/lammps/bed_4998_fixed.csv")),
    time: TimeStepping(dem_step: Fixed(5e-7), duration: 0.001),
)"#,
        csv.path().display(),
        std::env::current_dir().unwrap().display()
    );
    let mut sim = build(&text);
    let n = rows.len();
    let start = sim.grains().positions[n].z;
    // Watched at every step: the grain never climbs back above where it started (e = 0.01),
    // no bed grain is thrown up by more than a quarter radius, and none goes through the wall.
    let (mut dropped_highest, mut bed_highest, mut lowest) = (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::INFINITY);
    for _ in 0..2000 {
        sim.step().expect("the bed must take the impact");
        let g = sim.grains();
        dropped_highest = dropped_highest.max(g.positions[n].z);
        bed_highest = g.positions[..n].iter().map(|p| p.z).fold(bed_highest, f64::max);
        lowest = g.positions.iter().map(|p| p.z).fold(lowest, f64::min);
    }
    assert!((sim.clock().time - 0.001).abs() < 1e-12);
    let g = sim.grains();
    assert!(g.velocities[n].z > -0.01 && g.velocities[n].length() < 0.05, "dropped grain still moving: {:?}", g.velocities[n]);
    assert!(dropped_highest <= start, "the dropped grain rose to {dropped_highest} from {start}");
    assert!(bed_highest < top[2] + 0.25 * RADIUS, "a bed grain rose to {bed_highest}, the top was {}", top[2]);
    assert!(lowest > RADIUS * 0.5, "a grain went down to z = {lowest}");
}

fn failing_run(placement: &str, velocity_nan: bool, warm_up: u64) -> (bedload::systems::resources::RunFailure, tempfile::TempDir) {
    let text = scene(
        "fail",
        (0.01, 0.01, 0.01),
        0.5,
        placement,
        "gravity: (0, 0, 0), time: TimeStepping(dem_step: Auto(0.02), duration: 0.01), output: Output(snapshot_interval: 0.0001)",
    );
    let mut sim = build(&text);
    let dir = tempfile::tempdir().unwrap();
    sim.open_output(&dir.path().join("fail.h5")).unwrap();
    sim.run_steps(warm_up).unwrap();
    if velocity_nan {
        let mut q = sim.world.query::<&mut Velocity>();
        for mut v in q.iter_mut(&mut sim.world) {
            v.0.y = f64::NAN;
        }
    }
    let failure = sim.run_until(0.01).expect_err("the run must stop");
    sim.finish(&format!("stopped: {failure}")).unwrap();
    (failure, dir)
}

fn assert_valid_stopped_file(dir: &tempfile::TempDir, failure: &str) {
    let file = hdf5::File::open(dir.path().join("fail.h5")).unwrap();
    let status: hdf5::types::VarLenUnicode = file.attr("status").unwrap().read_scalar().unwrap();
    assert_eq!(status.as_str(), format!("stopped: {failure}"));
    assert!(file.group("snapshots").unwrap().member_names().unwrap().len() >= 2);
    assert!(file.dataset("series/time").unwrap().shape()[0] >= 1);
}

#[test]
fn non_finite_state_stops_the_run() {
    let (f, dir) = failing_run("List([GrainInit(position: (0.005, 0.005, 0.005))])", true, 10);
    assert_eq!((f.step, f.grain), (11, 0));
    assert!(f.what.contains("non-finite") && f.what.contains("NaN"), "{f}");
    assert_valid_stopped_file(&dir, &f.to_string());
}

#[test]
fn runaway_overlap_stops_the_run() {
    let (f, dir) = failing_run(
        "List([GrainInit(position: (0.004, 0.005, 0.005), velocity: (15, 0, 0)), GrainInit(position: (0.006, 0.005, 0.005), velocity: (-15, 0, 0))])",
        false,
        0,
    );
    assert_eq!(f.grain, 0);
    assert!(f.what.contains("overlap") && f.what.contains("max_overlap_fraction = 0.25"), "{f}");
    assert_valid_stopped_file(&dir, &f.to_string());
}

#[test]
fn grain_leaving_through_the_lid_stops_the_run() {
    let (f, dir) = failing_run("List([GrainInit(position: (0.005, 0.005, 0.0095), velocity: (0, 0, 1000))])", false, 0);
    assert_eq!(f.step, 1);
    assert!(f.what.contains("left the domain") && f.what.contains("z = "), "{f}");
    assert_valid_stopped_file(&dir, &f.to_string());
}
