//! Checkpoint and restart (issue 4, test 6): a coupled run stopped at a checkpoint and resumed
//! gives the same bits as the run that never stopped, in its state and in its run file.

use bedload::systems::resources::{ControlPlane, FlowField, TransportStatistics};
use bedload::systems::simulation::Simulation;
use std::process::Command;

mod common;
use common::same_datasets;

/// The tiny coupled scene with every record switched on (snapshots, fields, trajectories,
/// checkpoints) and its grains dropped closer to the bed under stronger gravity, so that they
/// are in contact, with tangential histories, when the run stops.
fn scene_text(duration: f64) -> String {
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap();
    let text = text
        .replace("field_interval: 0.01,", "field_interval: 0.002,\n        trajectories: Trajectories(grains: [0, 7, 29], every: 1),")
        .replace(
            "output: Output(series_interval: 0.001)",
            "output: Output(series_interval: 0.001, snapshot_interval: 0.002, checkpoint_interval: 0.003)",
        )
        .replace("z_min: 0.0013, z_max: 0.004", "z_min: 0.0009, z_max: 0.0022")
        .replace("    forces: [Gravity, Drag],", "    gravity: (0.0, 0.0, -100.0),\n    forces: [Gravity, Drag],")
        .replace("duration: 0.02,", &format!("duration: {duration},"));
    for changed in ["Trajectories", "checkpoint_interval", "z_max: 0.0022", "-100.0", &format!("duration: {duration},")] {
        assert!(text.contains(changed), "{changed}");
    }
    text
}

/// Every dataset of a run file, as f64 bits, by path; wall-clock columns left out.
/// What the rest of a run depends on, as bits: grains, flow, transport records.
fn fingerprint(sim: &mut Simulation) -> Vec<u64> {
    let g = sim.grains();
    let mut bits: Vec<u64> =
        g.positions.iter().chain(&g.velocities).chain(&g.angular_velocities).flat_map(|v| v.to_array()).map(f64::to_bits).collect();
    bits.extend(sim.world.resource::<FlowField>().solver.state_bits());
    let s = &sim.world.resource::<TransportStatistics>().statistics;
    bits.extend(s.activity.iter().flat_map(|a| [a.0.to_bits(), a.1]));
    bits.extend(s.jumps.iter().flat_map(|j| [j.t_start.to_bits(), j.t_end.to_bits(), j.lambda_d.to_bits(), j.grain as u64]));
    bits.extend(s.all.moments.iter().flat_map(|m| [m.sum.to_bits(), m.sum2.to_bits(), m.sum3.to_bits(), m.count]));
    bits.extend(sim.world.resource::<ControlPlane>().counts.iter().flat_map(|c| [c.0.to_bits(), c.1]));
    let lists = &sim.contact_state().lists;
    bits.extend(
        lists.grains.history.iter().chain(&lists.bed.history).chain(&lists.wall_history).flat_map(|v| v.to_array()).map(f64::to_bits),
    );
    bits.push(lists.builds);
    bits
}

/// One test, so that no `bedload` child process (which inherits the open HDF5 files and
/// their locks) runs while the in-process part reopens its file.
#[test]
fn restart_is_bit_exact() {
    a_run_resumed_from_a_checkpoint_has_the_same_bits_as_one_that_never_stopped("[Gravity, Drag]");
    // The optional fluid forces keep state of their own: the previous field, the derivatives.
    a_run_resumed_from_a_checkpoint_has_the_same_bits_as_one_that_never_stopped("[Gravity, Drag, Lift, AddedMass]");
    bedload_run_resume_extends_a_run_into_the_same_file();
    a_flow_only_run_resumes_bit_exactly();
}

/// Datasets the coupled comparisons must see, so that they cannot pass on empty files.
const COUPLED_RECORDS: &[&str] =
    &["/snapshots/000006/position", "/flow/fields/000006/u", "/trajectories/position", "/statistics/jumps/lambda_d"];

fn a_run_resumed_from_a_checkpoint_has_the_same_bits_as_one_that_never_stopped(forces: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("tiny.ron");
    std::fs::write(&scene, scene_text(0.02).replace("forces: [Gravity, Drag]", &format!("forces: {forces}"))).unwrap();
    // N = 16001 DEM steps; the stop at 8000 falls inside a flow step (about 460 substeps each)
    // with a dozen contacts open.
    let (n, half) = (16001, 8000);

    let mut straight = Simulation::from_scene_file(&scene).unwrap();
    straight.open_output(&dir.path().join("straight.h5")).unwrap();
    straight.run_steps(n).unwrap();
    straight.finish("complete").unwrap();

    let checkpoint = dir.path().join("stopped.checkpoint.h5");
    {
        let mut first = Simulation::from_scene_file(&scene).unwrap();
        first.set_threads(1).unwrap();
        first.open_output(&dir.path().join("stopped.h5")).unwrap();
        first.run_steps(half).unwrap();
        assert!(first.contact_state().stats.contacts >= 3, "{:?}", first.contact_state().stats);
        first.write_checkpoint(&checkpoint).unwrap();
        // More steps after the checkpoint, then the process "dies" without closing its file:
        // the resumed run must drop what those steps wrote.
        first.run_steps(700).unwrap();
    }
    let mut resumed = Simulation::resume(&scene, &checkpoint).unwrap();
    resumed.set_threads(2).unwrap();
    assert_eq!(resumed.clock().step, half);
    resumed.reopen_output(&dir.path().join("stopped.h5")).unwrap();
    resumed.run_steps(n - half).unwrap();
    resumed.finish("complete").unwrap();

    assert_eq!(resumed.clock().step, straight.clock().step);
    let (a, b) = (fingerprint(&mut straight), fingerprint(&mut resumed));
    assert_eq!(a.len(), b.len());
    assert!(a == b, "state differs at {} of {} words", a.iter().zip(&b).position(|(x, y)| x != y).unwrap(), a.len());

    same_datasets(&dir.path().join("straight.h5"), &dir.path().join("stopped.h5"), COUPLED_RECORDS);
}

/// The command line: a run of half the duration leaves its final checkpoint; the scene with
/// the full duration resumes it into the same file, which ends as the straight run's file.
/// A checkpoint of another scene is refused with the reason.
fn bedload_run_resume_extends_a_run_into_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let bedload = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_bedload")).args(args).current_dir(dir.path()).output().unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    std::fs::write(dir.path().join("full.ron"), scene_text(0.016)).unwrap();
    std::fs::write(dir.path().join("half.ron"), scene_text(0.008)).unwrap();
    let (code, err) = bedload(&["run", "full.ron", "--out", "straight.h5", "--threads", "2"]);
    assert_eq!(code, Some(0), "{err}");
    let (code, err) = bedload(&["run", "half.ron", "--out", "resumed.h5", "--threads", "1"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(dir.path().join("resumed.checkpoint.h5").exists() && !dir.path().join("resumed.checkpoint.h5.partial").exists());
    std::fs::copy(dir.path().join("resumed.checkpoint.h5"), dir.path().join("half.checkpoint.h5")).unwrap();
    let (code, err) = bedload(&["run", "full.ron", "--resume", "resumed.checkpoint.h5", "--threads", "2"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("resuming at t = ") && err.contains("continuing resumed.h5"), "{err}");
    same_datasets(&dir.path().join("straight.h5"), &dir.path().join("resumed.h5"), COUPLED_RECORDS);
    let status = |p: &str| {
        hdf5::File::open(dir.path().join(p))
            .unwrap()
            .attr("status")
            .unwrap()
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .to_string()
    };
    assert_eq!(status("resumed.h5"), "complete");

    // A run file of another scene is not overwritten.
    let (code, err) = bedload(&["run", "full.ron", "--resume", "half.checkpoint.h5", "--out", "other.h5"]);
    assert_eq!(code, Some(0), "{err}"); // a new file: fine
    std::fs::write(dir.path().join("longer.ron"), scene_text(0.016).replace("z_max: 0.0022", "z_max: 0.0023")).unwrap();
    let (code, _) = bedload(&["run", "longer.ron", "--out", "foreign.h5"]);
    assert_eq!(code, Some(0));
    let before = std::fs::read(dir.path().join("foreign.h5")).unwrap();
    let (code, err) = bedload(&["run", "full.ron", "--resume", "half.checkpoint.h5", "--out", "foreign.h5"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("written by another scene"), "{err}");
    assert!(std::fs::read(dir.path().join("foreign.h5")).unwrap() == before, "the foreign file was touched");

    // A scene that names another output than the checkpoint's file is asked which is meant,
    // and neither file is touched.
    let named = scene_text(0.016).replace("output: Output(", "output: Output(path: \"named.h5\", ");
    assert!(named.contains("path: \"named.h5\""));
    std::fs::write(dir.path().join("named.ron"), named).unwrap();
    let before = std::fs::read(dir.path().join("resumed.h5")).unwrap();
    let (code, err) = bedload(&["run", "named.ron", "--resume", "resumed.checkpoint.h5"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("was writing resumed.h5") && err.contains("--out resumed.h5") && err.contains("named.h5"), "{err}");
    assert!(std::fs::read(dir.path().join("resumed.h5")).unwrap() == before && !dir.path().join("named.h5").exists());

    // Another density is another scene.
    std::fs::write(dir.path().join("other.ron"), scene_text(0.016).replace("density: 1161", "density: 1347")).unwrap();
    let (code, err) = bedload(&["run", "other.ron", "--resume", "half.checkpoint.h5"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("another scene") && err.contains("half.checkpoint.h5"), "{err}");
}

/// A flow-only run (turbulence spin-up, the input of the paper's cases) stopped at a checkpoint
/// and resumed: the same solver bits and the same file as the run that never stopped.
fn a_flow_only_run_resumes_bit_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let scene = flow_only_scene(dir.path());
    let (n, half) = (60, 27);
    let mut straight = Simulation::from_scene_file(&scene).unwrap();
    straight.open_output(&dir.path().join("straight.h5")).unwrap();
    straight.run_steps(n).unwrap();
    straight.finish("complete").unwrap();
    let checkpoint = dir.path().join("stopped.checkpoint.h5");
    {
        let mut first = Simulation::from_scene_file(&scene).unwrap();
        first.set_threads(1).unwrap();
        first.open_output(&dir.path().join("stopped.h5")).unwrap();
        first.run_steps(half).unwrap();
        first.write_checkpoint(&checkpoint).unwrap();
        first.run_steps(11).unwrap();
    }
    let mut resumed = Simulation::resume(&scene, &checkpoint).unwrap();
    resumed.set_threads(2).unwrap();
    resumed.reopen_output(&dir.path().join("stopped.h5")).unwrap();
    resumed.run_steps(n - half).unwrap();
    resumed.finish("complete").unwrap();
    assert!(resumed.solver().state_bits() == straight.solver().state_bits());
    same_datasets(
        &dir.path().join("straight.h5"),
        &dir.path().join("stopped.h5"),
        &["/flow/fields/000002/u", "/flow/profiles/u_rms", "/flow/series/re_tau"],
    );
}

/// A checkpoint whose spectral state is grouped otherwise than this build groups it (the values
/// would have the same count) is refused, naming the entry; one without the entry (written
/// before it was) is read as groups of 4, as those were.
#[test]
fn a_checkpoint_of_another_spectral_layout_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = flow_only_scene(dir.path());
    let checkpoint = dir.path().join("flow.checkpoint.h5");
    let mut sim = Simulation::from_scene_file(&scene).unwrap();
    sim.run_steps(3).unwrap();
    sim.write_checkpoint(&checkpoint).unwrap();
    let mut c = bedload::checkpoint::Checkpoint::read(&checkpoint).unwrap();
    let key = c.integers.keys().find(|k| k.ends_with(".group_columns")).expect("the layout is recorded").clone();
    assert_eq!(c.integers[&key], vec![4]);
    c.integers.remove(&key);
    c.write(&checkpoint).unwrap();
    assert!(Simulation::resume(&scene, &checkpoint).is_ok(), "a checkpoint from before the entry");
    c.integers.insert(key.clone(), vec![2]);
    c.write(&checkpoint).unwrap();
    let Err(e) = Simulation::resume(&scene, &checkpoint) else {
        panic!("a state grouped by 2 was read as grouped by 4");
    };
    let e = e.to_string();
    assert!(e.contains(&key) && e.contains("groups of 2") && e.contains("groups of 4"), "{e}");
}

/// A small flow-only scene (a turbulence spin-up's kind) written into `dir`.
fn flow_only_scene(dir: &std::path::Path) -> std::path::PathBuf {
    let scene = dir.join("flow.ron");
    std::fs::write(
        &scene,
        r#"Scene(
    name: "flow",
    domain: Domain(lx: 0.02, ly: 0.01, lz: 0.01),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
    flow: Flow(
        grid: FlowGrid(nx: 16, ny: 16, nz: 16),
        forcing: BulkVelocity(0.05),
        step: Cfl(cfl: 1.0, max: 0.002),
        initial: Laminar(perturbation: 0.01),
        statistics_from: 0.0,
        field_interval: 0.02,
    ),
    time: TimeStepping(duration: 1.0),
    output: Output(series_interval: 0.01, checkpoint_interval: 0.05),
)"#,
    )
    .unwrap();
    scene
}
