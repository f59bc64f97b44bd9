//! `bedload run` and `bedload sweep`: a scene (or several) to its run file, with progress,
//! checkpoints, `--resume` and the closing status.

use super::progress::Progress;
use bedload::ranks::Ranks;
use bedload::scene::Scene;
use bedload::setup::checks::{lexically_normal, missing_inputs, needs_lines};
use bedload::systems::resources::{Clock, FlowField, RunFailure, StationaryEnd};
use bedload::systems::simulation::{checkpoint_path_for, Simulation};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Arc;

/// The scene's simulation, refused (exit 2, reported) when it is invalid or an input run file
/// it starts from does not exist yet.
pub fn load(scene_path: &Path) -> Result<Simulation, ExitCode> {
    let (scene, text) = Scene::from_file(scene_path).map_err(|e| refuse(&e))?;
    let missing = missing_inputs(&scene, scene_path);
    if !missing.is_empty() {
        if Ranks::world().is_root() {
            eprint!("error: {}: an input does not exist yet\n{}", scene_path.display(), needs_lines(&missing, scene_path));
        }
        return Err(ExitCode::from(2));
    }
    Simulation::new(scene, text, scene_path).map_err(|e| refuse(&e))
}

/// Report an error that every rank meets alike (a scene's, a checkpoint's) once, and exit 2.
fn refuse(e: &dyn std::fmt::Display) -> ExitCode {
    if Ranks::world().is_root() {
        eprintln!("error: {e}");
    }
    ExitCode::from(2)
}

/// Split the run over the ranks mpirun started (one without it); only rank 0 writes files.
fn distribute(sim: &mut Simulation) -> Result<(), ExitCode> {
    sim.distribute(Ranks::world()).map_err(|e| refuse(&e))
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
        let name = match Scene::from_file(scene) {
            Ok((s, _)) => s.name,
            Err(e) => {
                eprintln!("error: {e}");
                failed.push(scene.display().to_string());
                continue;
            }
        };
        let label = format!("[{}/{} {name}] ", k + 1, scenes.len());
        let code = run(scene, Some(dir.join(format!("{name}.h5"))), threads, &label);
        if code == ExitCode::from(130) || code == ExitCode::from(143) {
            eprintln!("sweep: interrupted at {}; the scenes after it did not run", scene.display());
            return code;
        }
        if code != ExitCode::SUCCESS {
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

/// Close a run: its status into the file, then the outcome for the person at the terminal. An
/// interrupted run (SIGINT, SIGTERM) also leaves a checkpoint to resume from, and exits with
/// 128 + the signal's number (130, 143), as a shell expects.
fn close(mut sim: Simulation, result: Result<(), RunFailure>, done: String, out: &Path, scene_path: &Path) -> ExitCode {
    // On several ranks a signal may have reached another rank only; every rank then stops
    // as interrupted (`Simulation::run` agrees on it), and all take part in the checkpoint.
    let signal = match &result {
        Err(f) if f.entity == "signal" => Some(sim.stopped_by().unwrap_or(libc::SIGINT)),
        _ => None,
    };
    let status = match (&result, signal) {
        (Ok(()), _) => "complete".to_string(),
        (Err(_), Some(_)) => "stopped: interrupted".to_string(),
        (Err(f), None) => format!("stopped: {f}"),
    };
    let checkpoint = checkpoint_path_for(out);
    if signal.is_some() {
        if let Err(e) = sim.write_checkpoint(&checkpoint) {
            eprintln!("error: {e}");
        }
    }
    if let Err(e) = sim.finish(&status) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    if !sim.ranks().is_root() {
        // Rank 0 wrote the checkpoint and the file, and reports; the others end with its code.
        return match (&result, signal) {
            (Ok(()), _) => ExitCode::SUCCESS,
            (Err(_), Some(number)) => ExitCode::from((128 + number).min(255) as u8),
            (Err(_), None) => ExitCode::from(1),
        };
    }
    let coupled = sim.has_grains() && sim.world.contains_resource::<bedload::systems::resources::FlowField>();
    drop(sim);
    if coupled {
        // The numbers the run achieved, beside what it was asked for (issue 14); a run too
        // short to have them says why and loses nothing.
        match bedload::analyze::record_achieved(out) {
            Ok(f) => eprintln!(
                "achieved from t = {:.4} s ({}): θ = {:.4} at the bed surface z_b = {:.3e} m (u* = {:.4e} m/s; {:.4} from the wall's total stress; {:.4} from the drive alone, as if U were steady), Re_p* = {:.2}, Re = {:.0}, Fr = {:.3}, St = {:.3}",
                f.from,
                if f.stationary { "stationary from there" } else { "the second half; not stationary" },
                f.theta_bed, f.bed_surface, f.u_star_bed, f.theta_wall, f.theta_drive.unwrap_or(f64::NAN), f.particle_reynolds, f.reynolds, f.froude, f.stokes
            ),
            Err(e) => eprintln!("note: no achieved θ recorded: {e}"),
        }
    }
    match (result, signal) {
        (Ok(()), _) => {
            eprintln!("done: {done}; wrote {}", out.display());
            ExitCode::SUCCESS
        }
        (Err(f), Some(number)) => {
            eprintln!(
                "interrupted at t = {:.6e} s (step {}); {} holds everything up to here and {} the state to go on from:\n  bedload run {} --resume {}",
                f.time,
                f.step,
                out.display(),
                checkpoint.display(),
                scene_path.display(),
                checkpoint.display()
            );
            ExitCode::from((128 + number).min(255) as u8)
        }
        (Err(f), None) => {
            eprintln!("error: run stopped at {f}\nthe file {} holds everything up to that step", out.display());
            ExitCode::from(1)
        }
    }
}

/// SIGINT and SIGTERM ask the run to stop after the current step (a second one ends the
/// process at once): the flag holds the signal's number.
fn watch_signals() -> Arc<AtomicUsize> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicUsize::new(0));
    let seen = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        // Registered first, so that it sees the flag of an earlier signal.
        let _ = signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, Arc::clone(&seen));
        let _ = signal_hook::flag::register(signal, Arc::clone(&seen));
        let _ = signal_hook::flag::register_usize(signal, Arc::clone(&flag), signal as usize);
    }
    flag
}

/// Threads, then the run file (`--out`, else the scene's output.path, else <scene name>.h5)
/// opened; its path, or the exit code of the failure (already reported).
fn prepare(sim: &mut Simulation, scene_path: &Path, out: Option<PathBuf>, threads: Option<usize>) -> Result<PathBuf, ExitCode> {
    if let Some(n) = threads {
        sim.set_threads(n).map_err(|e| refuse(&e))?;
    }
    let scene = &sim.scene;
    let out = out
        .or_else(|| scene.output.path.as_ref().map(|p| Scene::resolve(scene_path, p)))
        .unwrap_or_else(|| PathBuf::from(format!("{}.h5", scene.name)));
    if !sim.ranks().is_root() {
        return Ok(out);
    }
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

pub fn run(scene_path: &Path, out: Option<PathBuf>, threads: Option<usize>, label: &str) -> ExitCode {
    let mut sim = match load(scene_path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if let Err(code) = distribute(&mut sim) {
        return code;
    }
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
    let mut sim = match Simulation::resume(scene_path, checkpoint) {
        Ok(sim) => sim,
        Err(e) => return refuse(&e),
    };
    if let Err(code) = distribute(&mut sim) {
        return code;
    }
    match continue_output(&mut sim, checkpoint, out, threads) {
        Ok(out) => run_prepared(sim, out, ""),
        Err(code) => code,
    }
}

/// Threads, then the run file of a resumed run (`--out`, else the one the checkpoint was
/// writing, else <scene name>.h5): continued when it exists, else started.
fn continue_output(sim: &mut Simulation, checkpoint: &Path, out: Option<PathBuf>, threads: Option<usize>) -> Result<PathBuf, ExitCode> {
    if let Some(n) = threads {
        sim.set_threads(n).map_err(|e| refuse(&e))?;
    }
    let recorded = bedload::checkpoint::Checkpoint::read(checkpoint).map(|c| c.output).unwrap_or_default();
    // A scene that names another output than the file the checkpoint was writing is asked
    // which one is meant, rather than the checkpoint's file being continued behind its back.
    let named = sim.scene.output.path.as_ref().map(|p| Scene::resolve(&sim.scene_path, p));
    if let (None, Some(named)) = (&out, &named) {
        let normal = |p: &Path| lexically_normal(&std::env::current_dir().unwrap_or_default().join(p));
        if !recorded.is_empty() && normal(named) != normal(Path::new(&recorded)) {
            eprintln!(
                "error: {} was writing {recorded}, but the scene's output.path is {}: give --out {recorded} to continue that run file, or --out {} to start a new one at the checkpoint",
                checkpoint.display(),
                named.display(),
                named.display()
            );
            return Err(ExitCode::from(2));
        }
    }
    let out = out
        .or_else(|| (!recorded.is_empty()).then(|| PathBuf::from(&recorded)))
        .unwrap_or_else(|| PathBuf::from(format!("{}.h5", sim.scene.name)));
    if !sim.ranks().is_root() {
        return Ok(out);
    }
    let time = sim.time();
    if out.exists() {
        eprintln!("resuming at t = {time:.6e} s from {}, continuing {}", checkpoint.display(), out.display());
        sim.reopen_output(&out).map_err(|e| refuse(&e))?;
    } else {
        eprintln!(
            "resuming at t = {time:.6e} s from {}; {} does not exist, a new run file starts here",
            checkpoint.display(),
            out.display()
        );
        sim.open_output(&out).map_err(|e| refuse(&e))?;
    }
    Ok(out)
}

/// Run an opened simulation to the end of its scene, with progress, checkpoints, signals and
/// the close.
fn run_prepared(mut sim: Simulation, out: PathBuf, label: &str) -> ExitCode {
    sim.stop_on(watch_signals());
    // Every rank keeps the plan, since every rank takes part in a checkpoint; rank 0 writes it.
    sim.plan_checkpoints(checkpoint_path_for(&out));
    if !sim.ranks().is_root() {
        let result = sim.run(u64::MAX, |_| {});
        let scene_path = sim.scene_path.clone();
        return close(sim, result, String::new(), &out, &scene_path);
    }
    let duration = sim.scene.time.duration;
    let total = sim.derived.as_ref().map(|d| d.steps);
    match &sim.derived {
        Some(d) => eprintln!(
            "bedload {}: {} — {} grains, {} steps of {:.3e} s, {}writing {}",
            bedload::BUILD,
            sim.scene.name,
            sim.contact_state().positions.len(),
            d.steps,
            d.dem_step,
            match sim.ranks().size {
                1 => String::new(),
                n => format!("on {n} ranks, "),
            },
            out.display()
        ),
        None => {
            let g = sim.solver().geometry;
            let ranks = sim.ranks().size;
            eprintln!(
                "bedload {}: {} — flow only, {} × {} × {} grid, {} s, {}writing {}",
                bedload::BUILD,
                sim.scene.name,
                g.nx,
                g.ny,
                g.nz,
                duration,
                match sim.solver().split() {
                    Some(split) =>
                        format!("on {ranks} ranks ({:.1} MB sent by rank 0 per step), ", split.bytes_sent_per_step() as f64 / 1e6),
                    None => String::new(),
                },
                out.display()
            )
        }
    }
    let now = match sim.world.get_resource::<Clock>() {
        Some(clock) => clock.time,
        None => sim.world.resource::<FlowField>().solver.time,
    };
    let mut progress = Progress::new().resuming_at(now / duration);
    let every = total.map_or(1, |t| (t / 1000).max(1));
    let first = sim.run_steps_done();
    let result = sim.run(every, |world| {
        let (fraction, msg) = match world.get_resource::<Clock>() {
            Some(clock) => {
                let rate = (clock.step - first) as f64 / progress.elapsed().max(1e-9);
                let judged = world.get_resource::<StationaryEnd>().and_then(|e| Some((e.until.span, e.last?)));
                let verdict = match judged {
                    Some((span, (at, Some(from)))) => format!(", stationary from {from:.1} s ({:.1} of {span} s)", at - from),
                    Some((_, (at, None))) => format!(", not stationary at {at:.0} s"),
                    None => String::new(),
                };
                (clock.time / duration, format!("{label}t = {:.4e}/{:.4e} s, {:.0} steps/s{verdict}", clock.time, duration, rate))
            }
            None => {
                let s = &world.resource::<FlowField>().solver;
                let rate = (s.step - first) as f64 / progress.elapsed().max(1e-9);
                let (_, re_tau) = s.friction();
                let cfl = s.advection_rate * s.last_dt;
                let msg = format!(
                    "{label}t = {:.4e}/{:.4e} s, {:.1} steps/s, CFL {cfl:.2}, U_b {:.4e}, Re_τ {re_tau:.1}",
                    s.time,
                    duration,
                    rate,
                    s.bulk_velocity()
                );
                (s.time / duration, msg)
            }
        };
        progress.update(fraction, msg);
    });
    progress.bar.finish_and_clear();
    let kind = if sim.has_grains() { "steps" } else { "flow steps" };
    let ended = sim.stationary_end().map_or(String::new(), |(from, at)| {
        format!(", ended at t = {at:.4} s: stationary from {from:.4} s, over {:.4} s (time.until_stationary)", at - from)
    });
    let done = format!("{} {kind} in {:.1} s{ended}", sim.run_steps_done() - first, progress.elapsed());
    let scene_path = sim.scene_path.clone();
    close(sim, result, done, &out, &scene_path)
}
