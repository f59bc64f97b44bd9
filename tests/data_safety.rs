//! Nothing already written is lost (issue 11, "Data that is lost today"): each test reproduces
//! a way a run used to destroy or hide data, through the `bedload` binary as a user meets it.

use bedload::checkpoint::Checkpoint;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bedload(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bedload")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// 200 grains poured for `duration` s with a snapshot every 1 ms.
fn pour(duration: f64) -> String {
    format!(
        r#"Scene(
    name: "pour",
    domain: Domain(lx: 0.01, ly: 0.01, lz: 0.01),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Random(count: 200, z_min: 0.001, z_max: 0.009)),
    time: TimeStepping(dem_step: Auto(0.02), duration: {duration}),
    output: Output(snapshot_interval: 0.001, series_interval: 0.0005),
)
"#
    )
}

fn status(path: &Path) -> String {
    let file = hdf5::File::open(path).unwrap();
    file.attr("status").unwrap().read_scalar::<hdf5::types::VarLenUnicode>().unwrap().as_str().to_string()
}

/// A run into a file that another program holds open (as h5py does) used to truncate that
/// file to 0 bytes and then fail on HDF5's lock. The new run is written under another name and
/// moved into place once set up: it completes, and the reader keeps the file it opened.
#[test]
fn a_run_into_a_file_held_open_elsewhere_destroys_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("pour.ron");
    std::fs::write(&scene, pour(0.002)).unwrap();
    let out = dir.path().join("pour.h5");
    let (code, _, err) = bedload(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let held = hdf5::File::open(&out).unwrap();
    let before: Vec<f64> = held.dataset("series/time").unwrap().read_raw().unwrap();

    std::fs::write(&scene, pour(0.003)).unwrap();
    let (code, _, err) = bedload(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(status(&out), "complete");
    let again: Vec<f64> = held.dataset("series/time").unwrap().read_raw().unwrap();
    assert_eq!(again, before, "the reader's file changed under it");
    let new: Vec<f64> = hdf5::File::open(&out).unwrap().dataset("series/time").unwrap().read_raw().unwrap();
    assert!(new.last() > before.last(), "the new run is in place");
    assert!(!dir.path().join("pour.h5.partial").exists());
}

/// A run file is readable while the run goes on, by a reader with HDF5's default settings (the
/// writer used to hold HDF5's lock, which refused h5py and `bedload analyze` with errno 11);
/// snapshots appear as they are written, with the series up to the last of them.
#[test]
fn a_reader_polls_a_running_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("pour.ron");
    std::fs::write(&scene, pour(0.2)).unwrap();
    let out = dir.path().join("live.h5");
    let mut child = Command::new(env!("CARGO_BIN_EXE_bedload"))
        .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let mut seen = Vec::new();
    let mut analyzed = false;
    while child.try_wait().unwrap().is_none() && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(100));
        let Ok(file) = hdf5::File::open(&out) else { continue };
        let status =
            file.attr("status").and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>()).map(|s| s.to_string()).unwrap_or_default();
        let snapshots = file.group("snapshots").and_then(|g| g.member_names()).map(|m| m.len()).unwrap_or(0);
        // Without a lock between them, a read can meet the writer mid-flush: such a sample is
        // skipped, and enough whole ones must remain.
        let series: Vec<f64> = file.dataset("series/time").and_then(|d| d.read_raw()).unwrap_or_default();
        drop(file);
        if status == "running" && snapshots > 2 && !series.is_empty() {
            seen.push((snapshots, series.last().copied().unwrap_or(0.0)));
            if !analyzed {
                // `analyze` too can meet a flush in progress (HDF5 then reports the file truncated
                // or unreadable, README "Readable while it runs"): it is tried again at the next
                // poll, and must succeed before the run ends. Any other failure is a failure.
                let (code, _, err) = bedload(&["analyze", "run", out.to_str().unwrap(), "--json"]);
                let mid_flush = err.contains("cannot open as HDF5") || err.contains("unable to");
                assert!(code == 0 || mid_flush, "analyze on a live file: {err}");
                analyzed = code == 0;
            }
        }
    }
    let done = child.wait().unwrap();
    assert!(done.success());
    assert!(seen.len() >= 2 && analyzed, "the running file was read {} times", seen.len());
    assert!(seen.last().unwrap().0 > seen[0].0, "snapshots appear while it runs: {seen:?}");
    // The series is written right after each snapshot: a reader sees it reach the snapshot
    // before the last (the last may have been flushed just before its series), to within one
    // series interval (0.5 ms; the two intervals round to whole steps apart).
    for &(snapshots, last_row) in &seen {
        assert!(last_row >= 0.001 * (snapshots - 2) as f64 - 0.0005 - 1e-9, "{snapshots} snapshots, series to {last_row} s");
    }
}

/// Ctrl-C (SIGINT) and SIGTERM used to kill a run with no message, its status left "running"
/// and its series lost. Now the run finishes the step, writes its records and a checkpoint, sets
/// `status = "stopped: interrupted"` and exits with 130 or 143; the checkpoint resumes it.
#[test]
fn an_interrupted_run_keeps_its_records_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("pour.ron");
    std::fs::write(&scene, pour(0.03)).unwrap();
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let out = dir.path().join(format!("stopped{code}.h5"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_bedload"))
            .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Once a few snapshots are in the file, the run is well under way.
        let started = Instant::now();
        loop {
            std::thread::sleep(Duration::from_millis(50));
            let snapshots = hdf5::File::open(&out).and_then(|f| f.group("snapshots")?.member_names()).map(|m| m.len()).unwrap_or(0);
            if snapshots >= 3 || started.elapsed() > Duration::from_secs(30) {
                break;
            }
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before the signal");
        Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
        let output = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(code), "{err}");
        assert!(err.contains("interrupted at t =") && err.contains("--resume"), "{err}");
        assert_eq!(status(&out), "stopped: interrupted");
        let file = hdf5::File::open(&out).unwrap();
        let series: Vec<f64> = file.dataset("series/time").unwrap().read_raw().unwrap();
        let snapshots = file.group("snapshots").unwrap().member_names().unwrap().len();
        // A row every 0.5 ms up to the last snapshot of the schedule (1 ms apart; the last one
        // in the file may be the closing state's).
        assert!(
            series.len() > 2 * snapshots.saturating_sub(2) && *series.last().unwrap() >= 0.001 * (snapshots as f64 - 2.0),
            "{} rows to {:?}",
            series.len(),
            series.last()
        );
        drop(file);
        let checkpoint = dir.path().join(format!("stopped{code}.checkpoint.h5"));
        assert!(checkpoint.exists());
        let (resumed, _, err) = bedload(&["run", scene.to_str().unwrap(), "--resume", checkpoint.to_str().unwrap()]);
        assert_eq!(resumed, 0, "{err}");
        assert_eq!(status(&out), "complete");
    }
}

/// A small tmpfs, unmounted when dropped (mounting needs root, as CI and the sessions have).
struct SmallDisk(std::path::PathBuf);

impl SmallDisk {
    fn mount(kib: u64) -> SmallDisk {
        let dir = tempfile::tempdir().unwrap().keep();
        let status =
            Command::new("mount").args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs", dir.to_str().unwrap()]).status().unwrap();
        assert!(status.success(), "cannot mount a {kib} KiB tmpfs at {} (this test needs root)", dir.display());
        SmallDisk(dir)
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir(&self.0);
    }
}

/// A full disk used to leave a file no reader could open (the last snapshot broken, one series
/// row, status "running") and a message about HDF5's cache. Now the write that would not fit
/// is refused before it starts: the run stops naming the file and the cause, every earlier
/// snapshot and the series are readable, the status says why, and no `.partial` is left.
#[test]
fn a_full_disk_stops_the_run_with_every_earlier_record_readable() {
    for (case, checkpoints) in [("snapshots", ""), ("checkpoints", ", checkpoint_interval: 0.01")] {
        let disk = SmallDisk::mount(1500);
        let scene = disk.0.join("pour.ron");
        std::fs::write(&scene, pour(0.2).replace("series_interval: 0.0005)", &format!("series_interval: 0.0005{checkpoints})"))).unwrap();
        let out = disk.0.join("pour.h5");
        let (code, _, err) = bedload(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"]);
        assert_eq!(code, 1, "{case}: {err}");
        assert!(err.contains("no space left on the device") && err.contains(disk.0.to_str().unwrap()), "{case}: {err}");
        let status = status(&out);
        assert!(status.starts_with("stopped:") && status.contains("no space left"), "{case}: {status}");
        let file = hdf5::File::open(&out).unwrap();
        let snapshots = file.group("snapshots").unwrap();
        let names = snapshots.member_names().unwrap();
        assert!(names.len() > 10, "{case}: {} snapshots", names.len());
        for name in &names {
            let position = snapshots.group(name).unwrap().dataset("position").unwrap().read_2d::<f64>().unwrap();
            assert_eq!(position.nrows(), 200, "{case}: snapshot {name}");
        }
        let series: Vec<f64> = file.dataset("series/time").unwrap().read_raw().unwrap();
        assert!(*series.last().unwrap() >= 0.001 * (names.len() as f64 - 2.0), "{case}: series to {:?}", series.last());
        drop(file);
        let partial: Vec<_> = std::fs::read_dir(&disk.0)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.path().to_string_lossy().ends_with(".partial"))
            .collect();
        assert!(partial.is_empty(), "{case}: left {partial:?}");
        if !checkpoints.is_empty() {
            assert!(Checkpoint::read(&disk.0.join("pour.checkpoint.h5")).is_ok(), "the previous checkpoint is whole");
        }
    }
}

/// A coupled run rewrites its growing records (trajectories, statistics, crossings) at every
/// snapshot: 250 times here. They are extended in place, so the file stays near the size of what
/// it holds. When each write replaced them, the space of every earlier copy stayed in the file:
/// this one held 3.5× its data, 6.9× at twice the length (the waste grows with the square of
/// the run's length; reduced case 4 had 1.2 GB of waste in a 1.7 GB file at 26 s).
#[test]
fn records_rewritten_at_every_snapshot_do_not_fill_the_file_with_their_copies() {
    let dir = tempfile::tempdir().unwrap();
    let grains: Vec<String> = (0..30).map(|g| g.to_string()).collect();
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron")
        .unwrap()
        .replace(
            "field_interval: 0.01,",
            &format!("field_interval: 0.01,\n        trajectories: Trajectories(grains: [{}], every: 1),", grains.join(", ")),
        )
        .replace("Output(series_interval: 0.001)", "Output(series_interval: 0.001, snapshot_interval: 0.0002)")
        .replace("duration: 0.02,", "duration: 0.05,");
    assert!(text.contains("snapshot_interval: 0.0002") && text.contains("Trajectories"));
    let scene = dir.path().join("records.ron");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("records.h5");
    let (code, _, err) = bedload(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let file = hdf5::File::open(&out).unwrap();
    let mut held = 0;
    fn visit(group: &hdf5::Group, held: &mut u64) {
        for name in group.member_names().unwrap() {
            if let Ok(d) = group.dataset(&name) {
                *held += d.storage_size();
            } else if let Ok(g) = group.group(&name) {
                visit(&g, held);
            }
        }
    }
    visit(&file, &mut held);
    assert_eq!(file.dataset("trajectories/position").unwrap().shape(), vec![100, 30, 3], "the 30 grains at each of the 100 flow steps");
    let size = std::fs::metadata(&out).unwrap().len();
    assert!(size < 2 * held, "the file holds {held} B of data in {size} B");
}
