//! `bedload run` and `bedload sweep`: a scene (or several) to its run file, with progress,
//! checkpoints, `--resume` and the closing status.

use super::progress::Progress;
use bedload::scene::Scene;
use bedload::setup::checks::{missing_inputs, needs_lines};
use bedload::systems::simulation::Simulation;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The scene's simulation, refused (exit 2, reported) when it is invalid or an input run file
/// it starts from does not exist yet.
pub fn load(scene_path: &Path) -> Result<Simulation, ExitCode> {
    let fail = |e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let (scene, text) = Scene::from_file(scene_path).map_err(|e| fail(&e))?;
    let missing = missing_inputs(&scene, scene_path);
    if !missing.is_empty() {
        eprint!("error: {}: an input does not exist yet\n{}", scene_path.display(), needs_lines(&missing, scene_path));
        return Err(ExitCode::from(2));
    }
    Simulation::new(scene, text, scene_path).map_err(|e| fail(&e))
}

/// `bedload sweep`: each scene in turn into DIR/<name>.h5, the progress line labelled with the
/// scene's place in the sweep; a failed scene does not stop the others.
pub fn sweep(scenes: &[PathBuf], dir: &Path, threads: Option<usize>) -> ExitCode {
    if let Err(e) = std::fs::create_dir_all(dir) {
        eprintln!("error: {}: cannot create the folder: {e}", dir.display());
        return ExitCode::from(2);
    }
    let mut failed = Vec::new();
    for (k, scene) in scenes.iter().enumerate() {
        let name = match bedload::scene::Scene::from_file(scene) {
            Ok((s, _)) => s.name,
            Err(e) => {
                eprintln!("error: {e}");
                failed.push(scene.display().to_string());
                continue;
            }
        };
        let label = format!("[{}/{} {name}] ", k + 1, scenes.len());
        if run(scene, Some(dir.join(format!("{name}.h5"))), threads, &label) != ExitCode::SUCCESS {
            failed.push(scene.display().to_string());
        }
    }
    if failed.is_empty() {
        eprintln!("sweep: {} scenes done, files in {}", scenes.len(), dir.display());
        ExitCode::SUCCESS
    } else {
        eprintln!("sweep: {} of {} scenes failed: {}", failed.len(), scenes.len(), failed.join(", "));
        ExitCode::from(1)
    }
}

/// Close a run: its status into the file, then the outcome for the person at the terminal.
fn close<E: std::fmt::Display>(
    result: Result<(), E>,
    finish: impl FnOnce(&str) -> Result<(), bedload::output::OutputError>,
    done: String,
    out: &Path,
) -> ExitCode {
    let status = match &result {
        Ok(()) => "complete".to_string(),
        Err(f) => format!("stopped: {f}"),
    };
    if let Err(e) = finish(&status) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    match result {
        Ok(()) => {
            eprintln!("done: {done}; wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(f) => {
            eprintln!("error: run stopped at {f}\nthe file {} holds everything up to that step", out.display());
            ExitCode::from(1)
        }
    }
}

/// Threads, then the run file (`--out`, else the scene's output.path, else <scene name>.h5)
/// opened; its path, or the exit code of the failure (already reported).
fn prepare(sim: &mut Simulation, scene_path: &Path, out: Option<PathBuf>, threads: Option<usize>) -> Result<PathBuf, ExitCode> {
    if let Some(n) = threads {
        sim.set_threads(n).map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(2)
        })?;
    }
    let scene = &sim.scene;
    let out = out
        .or_else(|| scene.output.path.as_ref().map(|p| Scene::resolve(scene_path, p)))
        .unwrap_or_else(|| PathBuf::from(format!("{}.h5", scene.name)));
    // A scene may write into a folder of runs (`output.path: "../runs/x.h5"`).
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            eprintln!("error: {}: cannot create the folder: {e}", dir.display());
            ExitCode::from(2)
        })?;
    }
    sim.open_output(&out).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    Ok(out)
}

/// Run an opened flow simulation to the end of its scene, with progress, checkpoints and close.
fn run_flow_prepared(mut sim: Simulation, out: PathBuf, label: &str) -> ExitCode {
    sim.plan_checkpoints(bedload::systems::simulation::checkpoint_path_for(&out));
    let duration = sim.scene.time.duration;
    let g = sim.solver().geometry;
    eprintln!("bedload: {} — flow only, {} × {} × {} grid, {} s, writing {}", sim.scene.name, g.nx, g.ny, g.nz, duration, out.display());
    let mut progress = Progress::new();
    let first = sim.solver().step;
    let result = sim.run(1, |world| {
        let s = &world.resource::<bedload::systems::resources::FlowField>().solver;
        let rate = (s.step - first) as f64 / progress.elapsed().max(1e-9);
        let (_, re_tau) = s.friction();
        let msg = format!(
            "{label}t = {:.4e}/{:.4e} s, {:.1} steps/s, CFL {:.2}, U_b {:.4e}, Re_τ {:.1}",
            s.time,
            duration,
            rate,
            s.advection_rate * s.last_dt,
            s.bulk_velocity(),
            re_tau
        );
        progress.update(s.time / duration, msg);
    });
    progress.bar.finish_and_clear();
    let done = format!("{} flow steps in {:.1} s", sim.solver().step - first, progress.elapsed());
    close(result, |status| sim.finish(status), done, &out)
}

pub fn run(scene_path: &Path, out: Option<PathBuf>, threads: Option<usize>, label: &str) -> ExitCode {
    let mut sim = match load(scene_path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let out = match prepare(&mut sim, scene_path, out, threads) {
        Ok(path) => path,
        Err(code) => return code,
    };
    if let Some(w) = sim.derived.as_ref().and_then(|d| d.accuracy_warning()) {
        eprintln!("{w}");
    }
    run_prepared(sim, out, label)
}

/// `bedload run SCENE --resume CHECKPOINT`.
pub fn resume_run(scene_path: &Path, checkpoint: &Path, out: Option<PathBuf>, threads: Option<usize>) -> ExitCode {
    let fail = |e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    match Simulation::resume(scene_path, checkpoint) {
        Ok(mut sim) => match continue_output(&mut sim, checkpoint, out, threads) {
            Ok(out) => run_prepared(sim, out, ""),
            Err(code) => code,
        },
        Err(e) => fail(&e),
    }
}

/// Threads, then the run file of a resumed run (`--out`, else the one the checkpoint was
/// writing, else <scene name>.h5): continued when it exists, else started.
fn continue_output(sim: &mut Simulation, checkpoint: &Path, out: Option<PathBuf>, threads: Option<usize>) -> Result<PathBuf, ExitCode> {
    let fail = |e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    if let Some(n) = threads {
        sim.set_threads(n).map_err(|e| fail(&e))?;
    }
    let recorded = bedload::checkpoint::Checkpoint::read(checkpoint).map(|c| c.output).unwrap_or_default();
    let out = out
        .or_else(|| (!recorded.is_empty()).then(|| PathBuf::from(&recorded)))
        .unwrap_or_else(|| PathBuf::from(format!("{}.h5", sim.scene.name)));
    let time = sim.time();
    if out.exists() {
        eprintln!("resuming at t = {time:.6e} s from {}, continuing {}", checkpoint.display(), out.display());
        sim.reopen_output(&out).map_err(|e| fail(&e))?;
    } else {
        eprintln!(
            "resuming at t = {time:.6e} s from {}; {} does not exist, a new run file starts here",
            checkpoint.display(),
            out.display()
        );
        sim.open_output(&out).map_err(|e| fail(&e))?;
    }
    Ok(out)
}

/// Run an opened simulation to the end of its scene, with progress, checkpoints and close.
fn run_prepared(sim: Simulation, out: PathBuf, label: &str) -> ExitCode {
    let Some(derived) = sim.derived.clone() else {
        return run_flow_prepared(sim, out, label);
    };
    let mut sim = sim;
    sim.plan_checkpoints(bedload::systems::simulation::checkpoint_path_for(&out));
    let total = derived.steps;
    let duration = sim.scene.time.duration;
    eprintln!(
        "bedload: {} — {} grains, {} steps of {:.3e} s, writing {}",
        sim.scene.name,
        sim.contact_state().positions.len(),
        total,
        derived.dem_step,
        out.display()
    );
    let mut progress = Progress::new();
    let every = (total / 1000).max(1);
    let first = sim.clock().step;
    let result = sim.run(every, |world| {
        let clock = world.resource::<bedload::systems::resources::Clock>();
        let rate = (clock.step - first) as f64 / progress.elapsed().max(1e-9);
        let msg = format!("{label}t = {:.4e}/{:.4e} s, {:.0} steps/s", clock.time, duration, rate);
        progress.update(clock.step as f64 / total as f64, msg);
    });
    progress.bar.finish_and_clear();
    let done = format!("{} steps in {:.1} s", sim.clock().step - first, progress.elapsed());
    close(result, |status| sim.finish(status), done, &out)
}
