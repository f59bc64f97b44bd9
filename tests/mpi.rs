//! Runs split over MPI ranks (issue 13), through `mpirun --oversubscribe` on this machine's
//! cores: a flow-only run, a DEM run and a coupled run on 1, 2, 3 and 4 ranks (the first two
//! also on 2 ranks of 2 threads) and a run with sleeping grains on 2 (and resumed on 3) give the bits of the
//! run without mpirun, in their files and checkpoints; a checkpoint written on 2 ranks resumes
//! on 3 to the bits of one rank; a run ended by its stationarity rule ends at the same step on 2
//! ranks; what cannot be split is refused up front,
//! naming what would work; a failing run check or a signal stops every rank and leaves a valid
//! file.
//!
//! Only with `cargo test --release --features mpi --test mpi` (Open MPI installed).
#![cfg(feature = "mpi")]

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{datasets, same_datasets};

/// 24 × 16 × 13: the 9 kept k_x columns make 3 groups of modes, so that on 4 ranks one rank has
/// no group and waits in the z solves; the 13 planes split unevenly on 2, 3 and 4 ranks.
const FLOW: &str = r#"Scene(
    name: "flow_ranks",
    domain: Domain(lx: 0.12, ly: 0.06, lz: 0.04),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.0e-6),
    flow: Flow(
        grid: FlowGrid(nx: 24, ny: 16, nz: 13),
        stretching: 2.0,
        forcing: BulkVelocity(0.1),
        step: Cfl(cfl: 1.0, max: 0.02),
        initial: Laminar(perturbation: 0.01),
        field_interval: 0.2,
    ),
    time: TimeStepping(duration: DURATION),
    output: Output(series_interval: 0.05, checkpoint_interval: 0.25),
)"#;

/// Datasets the comparisons must see, so that they cannot pass on empty files.
const FLOW_RECORDS: &[&str] = &["/flow/fields/000002/u", "/flow/fields/000002/w", "/flow/series/pressure_gradient", "/flow/profiles/uw"];

/// 300 grains poured onto a bed (`SETTLE`, 60 ms: about 600 contacts at the end), then driven
/// along x and y by a body force, so that in 8 ms about 100 of them change slab (of two), the
/// lists are rebuilt about 40 times and ownership moves with the grains and their contact
/// histories (without the histories' hand-over the runs part at the first rebuild).
const SETTLE: &str = r#"Scene(
    name: "pile_settling",
    domain: Domain(lx: 0.006, ly: 0.006, lz: 0.012),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Random(count: 300, z_min: 0.0012, z_max: 0.0095)),
    bed: Bed(radius: 4e-4, layout: Hexagonal),
    time: TimeStepping(dem_step: Auto(0.02), duration: 0.06),
    seed: 7,
)"#;

const PILE: &str = r#"Scene(
    name: "pile_sliding",
    domain: Domain(lx: 0.006, ly: 0.006, lz: 0.012),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Run(path: "settled.h5")),
    bed: Bed(radius: 4e-4, layout: Hexagonal),
    forces: [Gravity, BodyAcceleration((40.0, 10.0, 0.0))],
    time: TimeStepping(dem_step: Auto(0.02), duration: DURATION),
    output: Output(snapshot_interval: 0.002, checkpoint_interval: 0.004),
    seed: 7,
)"#;

const PILE_RECORDS: &[&str] =
    &["/snapshots/000004/position", "/snapshots/000004/angular_velocity", "/series/contacts", "/series/kinetic_energy"];

/// The settled pile in a flow: driven by the flow (two-way, with lift and added mass, whose fluid
/// derivatives are per-grain state too) and by a body force, so that grains change slab with
/// their fluid values and partial impulses while the flow's share differs from the grains'.
const FLOWING: &str = r#"Scene(
    name: "pile_in_a_flow",
    domain: Domain(lx: 0.006, ly: 0.006, lz: 0.012),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Run(path: "settled.h5")),
    bed: Bed(radius: 4e-4, layout: Hexagonal),
    flow: Flow(
        grid: FlowGrid(nx: 8, ny: 8, nz: 13),
        forcing: BulkVelocity(0.3),
        step: Cfl(cfl: 1.0, max: 5e-4),
        initial: Laminar(perturbation: 0.02),
        field_interval: 0.004,
        trajectories: Trajectories(grains: [0, 100, 200], every: 1),
    ),
    forces: [Gravity, Drag, Lift, AddedMass, BodyAcceleration((40.0, 10.0, 0.0))],
    time: TimeStepping(dem_step: Auto(0.02), duration: DURATION),
    output: Output(series_interval: 0.0005, snapshot_interval: 0.002, checkpoint_interval: 0.004),
    seed: 7,
)"#;

const FLOWING_RECORDS: &[&str] = &[
    "/snapshots/000004/position",
    "/flow/fields/000002/w",
    "/flow/series/pressure_gradient",
    "/flow/control_plane/crossings",
    "/statistics/moving/u/counts",
    "/statistics/jumps/lambda_d",
    "/trajectories/velocity",
    "/series/contacts",
];

/// A pile of inelastic grains (e = 0.01, settled for 80 ms: `SETTLE` with its restitution)
/// pushed along x below the force that slides it, with quiescence at a speed that lets it sleep
/// in milliseconds: grains fall asleep and wake by the hundred, next to ghosts whose sleep
/// comes from their owners, and sleeping pairs keep their terms across a checkpoint.
const SLEEPING: &str = r#"Scene(
    name: "pile_sleeping",
    domain: Domain(lx: 0.006, ly: 0.006, lz: 0.012),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Run(path: "inelastic.h5")),
    bed: Bed(radius: 4e-4, layout: Hexagonal),
    forces: [Gravity, BodyAcceleration((2.0, 0.0, 0.0))],
    time: TimeStepping(dem_step: Auto(0.02), duration: DURATION),
    contact: Contact(quiescence: Some(Quiescence(speed: 2e-3))),
    output: Output(series_interval: 5e-5, snapshot_interval: 0.002, checkpoint_interval: 0.006),
    seed: 7,
)"#;

const SLEEPING_RECORDS: &[&str] = &["/snapshots/000005/position", "/snapshots/000005/velocity", "/series/quiescent", "/series/contacts"];

/// The settled pile the sliding scenes start from, and the sliding scene of `duration` as `name`.
fn write_pile(dir: &Path, name: &str, duration: &str) {
    write_settled_pile(dir);
    std::fs::write(dir.join(name), PILE.replace("DURATION", duration)).unwrap();
}

fn write_settled_pile(dir: &Path) {
    if !dir.join("settled.h5").exists() {
        std::fs::write(dir.join("settle.ron"), SETTLE).unwrap();
        succeeded(&bedload(&["run", "settle.ron", "--out", "settled.h5"], dir));
    }
}

/// The sleeping pile (after its settled start) of `duration` as `name`.
fn write_sleeping_pile(dir: &Path, name: &str, duration: &str) {
    if !dir.join("inelastic.h5").exists() {
        let settle = SETTLE.replace("restitution: 0.5", "restitution: 0.01").replace("duration: 0.06", "duration: 0.08");
        std::fs::write(dir.join("settle_inelastic.ron"), settle).unwrap();
        succeeded(&bedload(&["run", "settle_inelastic.ron", "--out", "inelastic.h5"], dir));
    }
    std::fs::write(dir.join(name), SLEEPING.replace("DURATION", duration)).unwrap();
}

/// The pile in a flow (after the settled pile) of `duration` as `name`.
fn write_flowing_pile(dir: &Path, name: &str, duration: &str) {
    write_settled_pile(dir);
    std::fs::write(dir.join(name), FLOWING.replace("DURATION", duration)).unwrap();
}

/// `half.ron` on 2 ranks, then `whole` resumed from its checkpoint on 3: the bits of
/// `alone.h5`, the run of `whole` without mpirun.
fn resumed_on_three(d: &Path, whole: &str, records: &[&str]) {
    succeeded(&mpirun(2, &["run", "half.ron", "--out", "split.h5"], d));
    std::fs::rename(d.join("split.checkpoint.h5"), d.join("split_at_half.h5")).unwrap();
    succeeded(&mpirun(3, &["run", whole, "--resume", "split_at_half.h5", "--out", "split.h5"], d));
    same_datasets(&d.join("alone.h5"), &d.join("split.h5"), records);
}

fn write_scene(dir: &Path, name: &str, duration: f64) {
    std::fs::write(dir.join(name), FLOW.replace("DURATION", &format!("{duration:?}"))).unwrap();
}

/// `bedload ARGS` on `ranks` ranks (one thread each), in `dir`.
fn mpirun(ranks: usize, args: &[&str], dir: &Path) -> Output {
    mpirun_threads(ranks, 1, args, dir)
}

/// `bedload ARGS` on `ranks` ranks of `threads` threads each, in `dir`.
fn mpirun_threads(ranks: usize, threads: usize, args: &[&str], dir: &Path) -> Output {
    Command::new("mpirun")
        // Idle ranks yield the core, so that four ranks share two cores without spinning.
        .args(["--oversubscribe", "--mca", "mpi_yield_when_idle", "1", "-np", &ranks.to_string(), env!("CARGO_BIN_EXE_bedload")])
        .args(args)
        .args(["--threads", &threads.to_string()])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .current_dir(dir)
        .output()
        .expect("mpirun (Open MPI) is installed")
}

fn bedload(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bedload")).args(args).current_dir(dir).output().unwrap()
}

fn succeeded(out: &Output) {
    assert!(out.status.success(), "failed: {}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_flow_run_has_the_same_bits_on_any_rank_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "flow.ron", 0.5);
    succeeded(&bedload(&["run", "flow.ron", "--out", "alone.h5"], d));
    for ranks in 1..=4 {
        let out = format!("ranks{ranks}.h5");
        let run = mpirun(ranks, &["run", "flow.ron", "--out", &out], d);
        succeeded(&run);
        if ranks > 1 {
            let said = String::from_utf8_lossy(&run.stderr);
            assert!(said.contains(&format!("on {ranks} ranks")), "the banner names the ranks: {said}");
        }
        same_datasets(&d.join("alone.h5"), &d.join(&out), FLOW_RECORDS);
        // The checkpoints hold the same state; their series rows differ only in wall time.
        let state = |path: &Path| {
            let mut all = datasets(path);
            all.remove("/floats/flow_record.rows").expect("the checkpoint keeps the series rows");
            all
        };
        let (alone, split) = (state(&d.join("alone.checkpoint.h5")), state(&d.join(format!("ranks{ranks}.checkpoint.h5"))));
        assert!(alone.contains_key("/floats/flow.state"));
        assert!(alone == split, "the checkpoint on {ranks} ranks differs");
    }
    // Ranks and threads together (hybrid MPI + rayon).
    succeeded(&mpirun_threads(2, 2, &["run", "flow.ron", "--out", "hybrid.h5"], d));
    same_datasets(&d.join("alone.h5"), &d.join("hybrid.h5"), FLOW_RECORDS);
}

#[test]
fn a_dem_run_has_the_same_bits_on_any_rank_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_pile(d, "pile.ron", "0.008");
    succeeded(&bedload(&["run", "pile.ron", "--out", "alone.h5"], d));
    let file = hdf5::File::open(d.join("alone.h5")).unwrap();
    let builds: Vec<u64> = file.dataset("series/neighbour_builds").unwrap().read_raw().unwrap();
    let contacts: Vec<u64> = file.dataset("series/contacts").unwrap().read_raw().unwrap();
    assert!(*builds.last().unwrap() > 20, "the grains must move enough for ownership to change: {builds:?}");
    assert!(contacts.iter().all(|&c| c > 50), "the grains must touch, so that histories matter: {contacts:?}");
    for ranks in 2..=4 {
        let out = format!("ranks{ranks}.h5");
        succeeded(&mpirun(ranks, &["run", "pile.ron", "--out", &out], d));
        same_datasets(&d.join("alone.h5"), &d.join(&out), PILE_RECORDS);
        // The checkpoints hold the same state; their series rows differ only in wall time (the
        // fourth value of each row).
        let state = |path: &Path| {
            let mut all = datasets(path);
            let rows = all.get_mut("/floats/series.time_energy_overlap_wall").expect("the checkpoint keeps the series rows");
            rows.iter_mut().skip(3).step_by(4).for_each(|wall| *wall = 0);
            all
        };
        assert!(
            state(&d.join("alone.checkpoint.h5")) == state(&d.join(format!("ranks{ranks}.checkpoint.h5"))),
            "checkpoint on {ranks} ranks"
        );
    }
    succeeded(&mpirun_threads(2, 2, &["run", "pile.ron", "--out", "hybrid.h5"], d));
    same_datasets(&d.join("alone.h5"), &d.join("hybrid.h5"), PILE_RECORDS);
}

#[test]
fn a_coupled_run_has_the_same_bits_on_any_rank_count_and_resumes_on_another() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_flowing_pile(d, "flowing.ron", "0.008");
    write_flowing_pile(d, "half.ron", "0.004");
    succeeded(&bedload(&["run", "flowing.ron", "--out", "alone.h5"], d));
    let file = hdf5::File::open(d.join("alone.h5")).unwrap();
    let builds: Vec<u64> = file.dataset("series/neighbour_builds").unwrap().read_raw().unwrap();
    let jumps: Vec<f64> = file.dataset("statistics/jumps/lambda_d").unwrap().read_raw().unwrap();
    assert!(*builds.last().unwrap() > 20, "ownership must change: {builds:?}");
    assert!(!jumps.is_empty(), "grains must move for the statistics to see them");
    for ranks in 2..=4 {
        let out = format!("ranks{ranks}.h5");
        succeeded(&mpirun(ranks, &["run", "flowing.ron", "--out", &out], d));
        same_datasets(&d.join("alone.h5"), &d.join(&out), FLOWING_RECORDS);
    }
    resumed_on_three(d, "flowing.ron", FLOWING_RECORDS);
}

#[test]
fn a_run_with_sleeping_grains_has_the_same_bits_on_two_ranks_and_resumed_on_three() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sleeping_pile(d, "sleeping.ron", "0.012");
    write_sleeping_pile(d, "half.ron", "0.006");
    succeeded(&bedload(&["run", "sleeping.ron", "--out", "alone.h5"], d));
    let file = hdf5::File::open(d.join("alone.h5")).unwrap();
    let asleep: Vec<u64> = file.dataset("series/quiescent").unwrap().read_raw().unwrap();
    let most = *asleep.iter().max().unwrap();
    let woken = asleep.windows(2).map(|w| w[0].saturating_sub(w[1])).max().unwrap();
    assert!(most > 100 && woken > 30, "grains must fall asleep and wake by the many: {asleep:?}");
    succeeded(&mpirun(2, &["run", "sleeping.ron", "--out", "ranks2.h5"], d));
    same_datasets(&d.join("alone.h5"), &d.join("ranks2.h5"), SLEEPING_RECORDS);
    // Resumed on other ranks (the second half on 3), the sleepers' kept forces and pair terms must be the owners'
    // (without their hand-over the run parts after the resume: checked by removing it).
    resumed_on_three(d, "sleeping.ron", SLEEPING_RECORDS);
}

#[test]
fn a_dem_checkpoint_written_on_two_ranks_resumes_on_three_as_on_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_pile(d, "pile.ron", "0.008");
    write_pile(d, "half.ron", "0.004");
    succeeded(&bedload(&["run", "half.ron", "--out", "alone.h5"], d));
    std::fs::rename(d.join("alone.checkpoint.h5"), d.join("alone_at_half.h5")).unwrap();
    succeeded(&bedload(&["run", "pile.ron", "--resume", "alone_at_half.h5", "--out", "alone.h5"], d));
    resumed_on_three(d, "pile.ron", PILE_RECORDS);
}

#[test]
fn a_checkpoint_written_on_two_ranks_resumes_on_three_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "flow.ron", 0.5);
    write_scene(d, "half.ron", 0.25);
    succeeded(&bedload(&["run", "flow.ron", "--out", "straight.h5"], d));
    succeeded(&mpirun(2, &["run", "half.ron", "--out", "split.h5"], d));
    std::fs::rename(d.join("split.checkpoint.h5"), d.join("at_quarter.h5")).unwrap();
    succeeded(&mpirun(3, &["run", "flow.ron", "--resume", "at_quarter.h5", "--out", "split.h5"], d));
    same_datasets(&d.join("straight.h5"), &d.join("split.h5"), FLOW_RECORDS);
}

#[test]
fn what_cannot_be_split_is_refused_with_what_would_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "flow.ron", 0.5);
    let thin = FLOW.replace("nz: 13", "nz: 4").replace("DURATION", "0.1");
    std::fs::write(d.join("thin.ron"), thin).unwrap();
    let out = mpirun(5, &["run", "thin.ron", "--out", "thin.h5"], d);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(said.contains("4 planes cannot be split over 5 ranks: run it on at most 4 ranks"), "{said}");
    assert!(!d.join("thin.h5").exists(), "nothing is written for a refused run");
    assert_eq!(said.matches("error:").count(), 1, "rank 0 alone reports an error every rank meets: {said}");

    let out = Command::new("mpirun")
        .args(["--oversubscribe", "-np", "2", env!("CARGO_BIN_EXE_bedload"), "check", "flow.ron"])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .current_dir(d)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("only `bedload run` and `bedload bench` are split over ranks yet"));
}

/// The settled pile crushed into its bed (3e5 m/s² downwards) overruns the overlap limit at
/// step 47: on 2 and 3 ranks every rank stops at that step with the message of one rank, given
/// by the worst grain's owner (whose velocity is current), and rank 0 leaves the file with
/// that status.
#[test]
fn a_run_check_that_fails_on_one_rank_stops_every_rank_with_its_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_pile(d, "crush.ron", "0.004");
    let crush = std::fs::read_to_string(d.join("crush.ron"))
        .unwrap()
        .replace("BodyAcceleration((40.0, 10.0, 0.0))", "BodyAcceleration((0.0, 0.0, -3e5))");
    std::fs::write(d.join("crush.ron"), crush).unwrap();
    let message = |out: &Output| -> String {
        assert!(!out.status.success());
        let said = String::from_utf8_lossy(&out.stderr).into_owned();
        let line = said.lines().find(|l| l.starts_with("error: run stopped at step")).unwrap_or_else(|| panic!("{said}")).to_string();
        // The rank that reported, named after the entity, is the only difference.
        match line.split_once(": on rank ") {
            Some((head, tail)) => format!("{head}: {}", tail.split_once(": ").unwrap().1),
            None => line,
        }
    };
    let alone = message(&bedload(&["run", "crush.ron", "--out", "alone.h5"], d));
    assert!(alone.contains("step 47") && alone.contains("exceeds contact.max_overlap_fraction"), "{alone}");
    for ranks in [2, 3] {
        let file = format!("split{ranks}.h5");
        assert_eq!(message(&mpirun(ranks, &["run", "crush.ron", "--out", &file], d)), alone, "{ranks} ranks");
        let status: hdf5::types::VarLenUnicode = hdf5::File::open(d.join(&file)).unwrap().attr("status").unwrap().read_scalar().unwrap();
        assert!(status.as_str().starts_with("stopped") && status.as_str().contains("max_overlap_fraction"), "{}", status.as_str());
    }
}

#[test]
fn a_signal_stops_every_rank_and_leaves_a_file_and_a_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "long.ron", 1000.0);
    let run = Command::new("mpirun")
        .args(["--oversubscribe", "--mca", "mpi_yield_when_idle", "1", "-np", "2", env!("CARGO_BIN_EXE_bedload")])
        .args(["run", "long.ron", "--out", "long.h5", "--threads", "1"])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .current_dir(d)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run has written its first field, then interrupt mpirun (which forwards
    // the signal to every rank).
    let started = std::time::Instant::now();
    while !d.join("long.h5").exists() && started.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    std::thread::sleep(std::time::Duration::from_millis(1500));
    unsafe { libc::kill(run.id() as i32, libc::SIGINT) };
    let out = run.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(said.contains("interrupted at t ="), "{said}");
    let file = hdf5::File::open(d.join("long.h5")).unwrap();
    let status: hdf5::types::VarLenUnicode = file.attr("status").unwrap().read_scalar().unwrap();
    assert_eq!(status.as_str(), "stopped: interrupted");
    // The checkpoint resumes (on one rank, to a little past the interruption).
    let time: f64 = said.split("interrupted at t = ").nth(1).and_then(|r| r.split(' ').next()).unwrap().parse().unwrap();
    write_scene(d, "long.ron", time + 0.05);
    succeeded(&bedload(&["run", "long.ron", "--resume", "long.checkpoint.h5", "--out", "long.h5"], d));
}

/// `time.until_stationary` on 2 ranks: the tiny coupled scene without gravity (its 30 grains
/// float with the laminar flow, so the rule holds once four 1 s windows exist), made so soft
/// (E = 5 Pa; the grains hardly touch) that its DEM step is the flow's and 5 s cost about
/// 10,000 steps. Every rank judges the same record, so both end at the judgement at 5 s, and
/// rank 0's file is the one-rank run's, the end of the transient included.
#[test]
fn a_run_ended_by_its_stationarity_rule_ends_at_the_same_step_on_two_ranks() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = common::floating_scene("5.0", 4.0);
    std::fs::write(d.join("floating.ron"), scene).unwrap();
    succeeded(&bedload(&["run", "floating.ron", "--out", "alone.h5"], d));
    let end = |name: &str, attr: &str| -> f64 {
        hdf5::File::open(d.join(name)).unwrap().group("statistics").unwrap().attr(attr).unwrap().read_scalar().unwrap()
    };
    let alone = end("alone.h5", "stationary_judged_at");
    assert!((5.0..6.0).contains(&alone), "ended at {alone} s of 20");
    succeeded(&mpirun(2, &["run", "floating.ron", "--out", "ranks2.h5"], d));
    same_datasets(
        &d.join("alone.h5"),
        &d.join("ranks2.h5"),
        &["/statistics/activity", "/flow/control_plane/crossings", "/series/kinetic_energy"],
    );
    for attr in ["stationary_judged_at", "stationary_from"] {
        assert_eq!(end("ranks2.h5", attr), end("alone.h5", attr), "{attr}");
    }
}
