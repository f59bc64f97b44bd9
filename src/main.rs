//! `bedload`: run, check and benchmark scenes.

use bedload::setup::slab_solid_fraction;
use bedload::systems::simulation::Simulation;
use clap::{Parser, Subcommand};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "bedload", version, about = "DEM (and, as it grows, DNS-coupled) simulation of bedload transport")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its HDF5 file (and an XDMF sidecar for ParaView).
    Run {
        scene: PathBuf,
        /// Output file; default: the scene's output.path, else <scene name>.h5.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores). Results are identical for any count.
        #[arg(long)]
        threads: Option<usize>,
        /// Continue the run of SCENE from this checkpoint (written at the scene's
        /// output.checkpoint_interval): the same bits as a run that never stopped. Its run
        /// file (or `--out`) is continued when it exists, else a new one is started.
        #[arg(long, value_name = "CHECKPOINT")]
        resume: Option<PathBuf>,
    },
    /// Run several scenes one after another (e.g. the Shields series), one file each in DIR.
    Sweep {
        scenes: Vec<PathBuf>,
        /// Folder for the run files, named <scene name>.h5.
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Validate a scene and print the numbers derived from it.
    Check { scene: PathBuf },
    /// Transport statistics of a flux series, an activity series or particle trajectories.
    Analyze {
        #[command(subcommand)]
        what: Analyze,
    },
    /// DEM throughput on a settled bed, and restitution error against Δt_p.
    Bench {
        /// Scene of the bed to time.
        #[arg(long, default_value = "scenes/bench_bed_4998.ron")]
        scene: PathBuf,
        /// DEM steps timed per thread count.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Thread counts to time.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Time the flow solver's RK3 step and its FFT floor on an NXxNYxNZ grid instead
        /// (e.g. 128x256x128); `--steps` timed steps.
        #[arg(long)]
        flow: Option<String>,
    },
}

#[derive(Subcommand)]
enum Analyze {
    /// One non-negative integer per line (grains crossing the plane per step): D0 and the
    /// multifractal spectrum of the staircase.
    Flux {
        file: PathBuf,
        /// Scales r in steps (default: powers of 2 up to T/16).
        #[arg(long, value_delimiter = ',')]
        scales: Option<Vec<u64>>,
        #[arg(long, default_value_t = -5.0, allow_hyphen_values = true)]
        q_min: f64,
        #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
        q_max: f64,
        #[arg(long, default_value_t = 0.25)]
        q_step: f64,
        /// box (default) or event (the paper's Eq. 11).
        #[arg(long, default_value = "box")]
        partition: String,
        #[arg(long)]
        json: bool,
        /// Write PNG and SVG figures and report.md into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// One value per line (active grains per step): Gamma and negative-binomial fits.
    Activity {
        file: PathBuf,
        #[arg(long)]
        json: bool,
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// A run's HDF5 file: its snapshots as trajectories, their activity fits and flux statistics.
    Run {
        file: PathBuf,
        #[arg(long, default_value_t = 0.0125)]
        vcr: f64,
        /// Control plane x (m); default L/2.
        #[arg(long)]
        plane: Option<f64>,
        #[arg(long)]
        json: bool,
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// Several runs: k(θ), β(θ), D0(θ), skewness(θ), P(w≥0)/P(w<0) against θ, and where k = 1.
    Sweep {
        files: Vec<PathBuf>,
        /// θ of each file, in order (default: each file's `theta` attribute).
        #[arg(long, value_delimiter = ',')]
        theta: Option<Vec<f64>>,
        #[arg(long, default_value_t = 0.0125)]
        vcr: f64,
        #[arg(long)]
        json: bool,
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// A coupled run's HDF5 file: the statistics it recorded as it ran (activity and its fits,
    /// the control plane's flux, velocity pdfs and skewness, jumps).
    Online {
        file: PathBuf,
        #[arg(long)]
        json: bool,
        /// Write the activity and flux figures into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// A flow run's HDF5 file: its averaged profiles in wall units against Spalding's law.
    Flow {
        file: PathBuf,
        #[arg(long)]
        json: bool,
        /// Write flow_profiles.png and .svg into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// CSV `particle_id,t,x,y,z,u,v,w` (SI): jumps, activity, crossings, velocity statistics.
    Trajectories {
        file: PathBuf,
        /// Periodic streamwise length (m).
        #[arg(long)]
        lx: f64,
        /// Grain diameter (m), the unit of jump lengths.
        #[arg(long)]
        diameter: f64,
        /// Critical velocity (m/s).
        #[arg(long, default_value_t = 0.0125)]
        vcr: f64,
        /// Control plane x (m); default L/2.
        #[arg(long)]
        plane: Option<f64>,
        /// Output step (s); default: the median gap between distinct times.
        #[arg(long)]
        dt: Option<f64>,
        #[arg(long)]
        json: bool,
        #[arg(long)]
        plots: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { scene, out, threads, resume } => match resume {
            Some(checkpoint) => resume_run(&scene, &checkpoint, out, threads),
            None => run(&scene, out, threads, ""),
        },
        Command::Sweep { scenes, out, threads } => sweep(&scenes, &out, threads),
        Command::Check { scene } => check(&scene),
        Command::Bench { flow: Some(size), steps, threads, .. } => bedload::bench::flow_step(&size, steps, &threads),
        Command::Bench { scene, steps, threads, flow: None } => bedload::bench::run(&scene, steps, &threads),
        Command::Analyze { what } => analyze(what),
    }
}

fn load(scene: &Path) -> Result<Simulation, ExitCode> {
    Simulation::from_scene_file(scene).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

fn check(scene_path: &Path) -> ExitCode {
    let mut sim = match load(scene_path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let Some(d) = sim.derived.clone() else {
        return check_flow(&sim, scene_path);
    };
    let scene = sim.scene.clone();
    let state = sim.contact_state();
    let n = state.positions.len();
    let bed_count = state.bed.centres.len();
    let bed_top = state.bed.centres.iter().map(|c| c.z).fold(0.0f64, f64::max) + state.bed.max_radius;
    let grains = sim.grains();
    let top = grains.positions.iter().map(|p| p.z + d.radius).fold(0.0f64, f64::max);
    let area = scene.domain.lx * scene.domain.ly;
    let mut out = String::new();
    let _ = writeln!(out, "scene            {} ({})", scene.name, scene_path.display());
    let _ = writeln!(
        out,
        "domain           {:.4e} × {:.4e} × {:.4e} m, periodic in x and y",
        scene.domain.lx, scene.domain.ly, scene.domain.lz
    );
    let _ = writeln!(
        out,
        "grains           {n} (d = {:.3e} m, ρ_s = {} kg/m³, m = {:.4e} kg)",
        scene.grains_spec().diameter,
        scene.grains_spec().density,
        d.mass
    );
    let _ = writeln!(out, "bed hemispheres  {bed_count}");
    if n > 0 && top > bed_top {
        let _ = writeln!(
            out,
            "packing          {:.3} (solid fraction of the grains between the bed top {:.3e} m and the highest grain top {:.3e} m)",
            slab_solid_fraction(&grains.positions, d.radius, bed_top, top, area),
            bed_top,
            top
        );
    }
    let _ = writeln!(out, "buoyant gravity  {:.6} m/s² (|g|(1 − ρ_f/ρ_s))", d.buoyant_gravity.length());
    let _ = writeln!(
        out,
        "contact time     {:.4e} s (Hertz, grain–grain at {} m/s); Rayleigh time {:.4e} s",
        d.contact_time, scene.time.impact_velocity, d.rayleigh_time
    );
    let _ = writeln!(
        out,
        "DEM step         {:.4e} s = contact time / {:.1}; stability limit {:.4e} s ({:.1}× the step)",
        d.dem_step,
        d.contact_time / d.dem_step,
        d.stable_step,
        d.stable_step / d.dem_step
    );
    let _ = writeln!(out, "steps            {} for {} s", d.steps, scene.time.duration);
    if let Some(w) = d.accuracy_warning() {
        let _ = writeln!(out, "{w}");
    }
    if let (Some(flow), Some(fluid)) = (sim.world.get_resource::<bedload::systems::resources::FlowField>(), scene.fluid) {
        // PAPER.md Table 1 and Eqs. 6–7, with u* from the wall stress of the initial field.
        let solver = &flow.solver;
        let (u, h, nu, d_p) = (solver.bulk_velocity(), solver.geometry.height, fluid.kinematic_viscosity, scene.grains_spec().diameter);
        let g = (scene.gravity.0.powi(2) + scene.gravity.1.powi(2) + scene.gravity.2.powi(2)).sqrt();
        let (u_star, _) = solver.friction();
        let rho_s = scene.grains_spec().density;
        let shields = |u_star: f64| fluid.density * u_star * u_star / ((rho_s - fluid.density) * g * d_p);
        let g_ = solver.geometry;
        let _ = writeln!(
            out,
            "flow             {} × {} × {} grid, {:?} top, {:?}, coupling {:?}",
            g_.nx,
            g_.ny,
            g_.nz,
            g_.top,
            solver.forcing,
            scene.flow.as_ref().map(|f| f.coupling).unwrap_or_default()
        );
        let _ = writeln!(out, "Re = U z_L/ν     {:.1} (U = {u:.4e} m/s, the bulk velocity of the initial field)", u * h / nu);
        let _ = writeln!(out, "Fr = U/√(g z_L)  {:.3}", u / (g * h).sqrt());
        let _ = writeln!(out, "St (Eq. 7)       {:.3}", rho_s * d_p * d_p * u / (18.0 * fluid.density * nu * h));
        let _ = writeln!(
            out,
            "u*, θ, Re_p*     {u_star:.4e} m/s, θ = {:.4}, Re_p* = {:.2} (from the wall stress of the initial field, which has no grains)",
            shields(u_star),
            u_star * d_p / nu
        );
        // Eq. 6 with the u* that PAPER.md reports over its grain bed (Table 1).
        let _ = writeln!(
            out,
            "θ at laden u*    {:.3}–{:.3} for u* = 0.0081–0.0089 m/s (PAPER.md's range over the grain bed; Eq. 6)",
            shields(0.0081),
            shields(0.0089)
        );
    }
    let work = n as f64 * d.steps as f64;
    let _ = writeln!(
        out,
        "estimated cost   {:.3e} particle-steps ≈ {:.0} s on one core at {:.0e} particle-steps/s (see `bedload bench`)",
        work,
        work / NOMINAL_THROUGHPUT,
        NOMINAL_THROUGHPUT
    );
    // A closed pipe (`bedload check scene | head`) is not an error worth a panic.
    let _ = std::io::Write::write_all(&mut std::io::stdout(), out.as_bytes());
    ExitCode::SUCCESS
}

/// A round figure from `bedload bench` on the 4,998-grain bed, for cost estimates only.
const NOMINAL_THROUGHPUT: f64 = 5e6;

fn check_flow(sim: &Simulation, scene_path: &Path) -> ExitCode {
    let solver = sim.solver();
    let g = solver.geometry;
    let grid = solver.grid();
    let nu = solver.viscosity;
    let (u_star, re_tau) = solver.friction();
    let u_b = solver.bulk_velocity();
    let mut out = String::new();
    let _ = writeln!(out, "scene            {} ({})", sim.scene.name, scene_path.display());
    let _ = writeln!(out, "domain           {:.4e} × {:.4e} × {:.4e} m, periodic in x and y, {:?} top", g.lx, g.ly, g.height, g.top);
    let _ = writeln!(
        out,
        "grid             {} × {} Fourier modes × {} cells ({} modes kept by the 2/3 rule); Δz {:.3e} m at the wall, {:.3e} m largest",
        g.nx,
        g.ny,
        g.nz,
        solver.modes.len(),
        grid.widths[0],
        grid.widths.iter().fold(0.0f64, |a, &b| a.max(b))
    );
    let _ = writeln!(out, "forcing          {:?}", solver.forcing);
    let _ = writeln!(
        out,
        "initial state    U_b {:.4e} m/s, Re_b = U_b h/ν = {:.1}, u* {:.4e} m/s, Re_τ {:.1}",
        u_b,
        u_b * g.height / nu,
        u_star,
        re_tau
    );
    if u_star > 0.0 {
        let _ = writeln!(
            out,
            "wall units       ν/u* = {:.3e} m: Δx+ {:.2}, Δy+ {:.2}, first centre z+ {:.2} (initial u*; turbulence raises it)",
            nu / u_star,
            g.lx / g.nx as f64 * u_star / nu,
            g.ly / g.ny as f64 * u_star / nu,
            grid.centres[0] * u_star / nu
        );
    }
    let _ = writeln!(out, "duration         {} s", sim.scene.time.duration);
    let _ = std::io::Write::write_all(&mut std::io::stdout(), out.as_bytes());
    ExitCode::SUCCESS
}

/// `bedload sweep`: each scene in turn into DIR/<name>.h5, the progress line labelled with the
/// scene's place in the sweep; a failed scene does not stop the others.
fn sweep(scenes: &[PathBuf], dir: &Path, threads: Option<usize>) -> ExitCode {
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

/// The progress display of a run: a bar on a terminal, else a plain line every 10 s.
struct Progress {
    bar: indicatif::ProgressBar,
    terminal: bool,
    started: Instant,
    last_log: Instant,
}

impl Progress {
    fn new() -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = indicatif::ProgressBar::new(1000);
        if terminal {
            bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg} ETA {eta}").expect("valid template"));
        } else {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        Progress { bar, terminal, started: Instant::now(), last_log: Instant::now() }
    }

    fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// `fraction` of the run done, with a message.
    fn update(&mut self, fraction: f64, msg: String) {
        let fraction = fraction.clamp(0.0, 1.0);
        if self.terminal {
            self.bar.set_position((1000.0 * fraction) as u64);
            self.bar.set_message(msg);
        } else if self.last_log.elapsed().as_secs_f64() > 10.0 {
            self.last_log = Instant::now();
            let eta = self.elapsed() * (1.0 - fraction) / fraction.max(1e-9);
            eprintln!("{:5.1}% {msg}, ETA {eta:.0} s", 100.0 * fraction);
        }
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
        .or_else(|| scene.output.path.as_ref().map(|p| bedload::scene::Scene::resolve(scene_path, p)))
        .unwrap_or_else(|| PathBuf::from(format!("{}.h5", scene.name)));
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

fn run(scene_path: &Path, out: Option<PathBuf>, threads: Option<usize>, label: &str) -> ExitCode {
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
fn resume_run(scene_path: &Path, checkpoint: &Path, out: Option<PathBuf>, threads: Option<usize>) -> ExitCode {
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

fn analyze(what: Analyze) -> ExitCode {
    use bedload::analyze as a;
    let printed = match what {
        Analyze::Flux { file, scales, q_min, q_max, q_step, partition, json, plots } => {
            let partition = match partition.as_str() {
                "box" => bedload::analysis::flux::Partition::Box,
                "event" => bedload::analysis::flux::Partition::Event,
                other => {
                    eprintln!("error: --partition {other}: allowed values are box and event");
                    return ExitCode::from(2);
                }
            };
            a::flux(&file, &a::FluxOptions { scales, q_min, q_max, q_step, partition }, plots.as_deref()).map(|r| {
                if json {
                    to_json(&r)
                } else {
                    let (b, sp) = (&r.boxes, &r.spectrum);
                    let mut out = format!("{} steps, {} crossings; D0 = {:.4} (R² = {:.4}) over scales {:?}\n", r.steps, r.total_flux, b.d0, b.r2, b.scales);
                    let _ = writeln!(out, "{:>7} {:>10} {:>8} {:>8} {:>8}", "q", "zeta", "R2", "alpha", "f");
                    for k in 0..sp.q.len() {
                        let _ = writeln!(out, "{:>7.2} {:>10.5} {:>8.4} {:>8.4} {:>8.4}", sp.q[k], sp.zeta[k], sp.zeta_r2[k], sp.alpha[k], sp.f[k]);
                    }
                    for w in &r.warnings {
                        let _ = writeln!(out, "warning: {w}");
                    }
                    out
                }
            })
        }
        Analyze::Activity { file, json, plots } => a::activity(&file, plots.as_deref()).map(|r| {
            if json {
                to_json(&r)
            } else {
                let g = &r.gamma;
                let nb = match (&r.negative_binomial, &r.negative_binomial_reason) {
                    (Some(nb), _) => format!("negative binomial r = {:.4}, p = {:.4}", nb.r, nb.p),
                    (None, Some(why)) => format!("negative binomial: none ({why})"),
                    _ => String::new(),
                };
                format!(
                    "{} samples, mean {:.4}\nGamma k = {:.4} ± {:.4}, β = {:.4} ± {:.4} ({} fitted, zero fraction {:.4})\n{nb}\n",
                    r.samples, r.mean, g.k, g.k_stderr, g.beta, g.beta_stderr, g.n_fitted, g.zero_fraction
                )
            }
        }),
        Analyze::Online { file, json, plots } => a::online(&file, plots.as_deref()).map(|r| if json { to_json(&r) } else { a::online_text(&r) }),
        Analyze::Flow { file, json, plots } => a::flow(&file, plots.as_deref()).map(|r| if json { to_json(&r) } else { a::flow_text(&r) }),
        Analyze::Run { file, vcr, plane, json, plots } => a::run(&file, vcr, plane, plots.as_deref()).map(|r| {
            if json {
                to_json(&r)
            } else {
                let t = &r.trajectories;
                let mut out = format!("{} snapshots ({} skipped) of {} grains, Δt = {:.4e} s\n{} jumps, {} excluded; {} crossings of x = {}\n", r.snapshots_used, r.snapshots_skipped, t.particles, t.dt, t.jumps.len(), t.excluded.len(), t.crossings.iter().sum::<u64>(), t.plane);
                match (&r.activity_fit, &r.activity_fit_reason) {
                    (Some(a), _) => out += &format!("activity: Gamma k = {:.4} ± {:.4}, β = {:.4}\n", a.gamma.k, a.gamma.k_stderr, a.gamma.beta),
                    (None, Some(why)) => out += &format!("activity: no fit ({why})\n"),
                    _ => {}
                }
                match (&r.flux, &r.flux_reason) {
                    (Some(f), _) => out += &format!("flux: D0 = {:.4}\n", f.boxes.d0),
                    (None, Some(why)) => out += &format!("flux: none ({why})\n"),
                    _ => {}
                }
                out
            }
        }),
        Analyze::Sweep { files, theta, vcr, json, plots } => a::sweep(&files, theta.as_deref(), vcr, plots.as_deref()).map(|r| {
            if json {
                to_json(&r)
            } else {
                let mut out = format!("{:>8} {:>8} {:>10} {:>7} {:>8}  file\n", "theta", "k", "beta", "D0", "skew_u");
                let cell = |v: Option<f64>| v.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into());
                for row in &r.runs {
                    let _ = writeln!(out, "{:>8.4} {:>8} {:>10} {:>7} {:>8}  {}", row.theta, cell(row.k), cell(row.beta), cell(row.d0), cell(row.skewness_u), row.file);
                }
                let _ = writeln!(out, "k crosses 1 at theta = {:?}", r.theta_k_equals_1);
                out
            }
        }),
        Analyze::Trajectories { file, lx, diameter, vcr, plane, dt, json, plots } => a::trajectories(&file, &a::TrajectoryOptions { lx, diameter, v_cr: vcr, plane, dt }, plots.as_deref()).map(|r| {
            if json {
                to_json(&r)
            } else {
                let mean_jump = if r.jumps.is_empty() { f64::NAN } else { r.jumps.iter().map(|j| j.lambda_d).sum::<f64>() / r.jumps.len() as f64 };
                format!(
                    "{} particles × {} output times (Δt = {:.4e} s)\n{} jumps (mean λ = {:.3} d), {} excluded episodes\ncrossings of x = {}: {} in {} intervals\nskewness u {:?}, v {:?}, w {:?}; P(w≥0)/P(w<0) = {:?}\n",
                    r.particles,
                    r.output_times,
                    r.dt,
                    r.jumps.len(),
                    mean_jump,
                    r.excluded.len(),
                    r.plane,
                    r.crossings.iter().sum::<u64>(),
                    r.crossings.len(),
                    r.skewness.u,
                    r.skewness.v,
                    r.skewness.w,
                    r.w_up_down_ratio
                )
            }
        }),
    };
    match printed {
        Ok(text) => {
            let _ = std::io::Write::write_all(&mut std::io::stdout(), text.as_bytes());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn to_json(value: &impl serde::Serialize) -> String {
    serde_json::to_string_pretty(value).map(|s| s + "\n").unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}\n"))
}
