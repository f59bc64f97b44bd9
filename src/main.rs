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
    },
    /// Validate a scene and print the numbers derived from it.
    Check { scene: PathBuf },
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
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { scene, out, threads } => run(&scene, out, threads),
        Command::Check { scene } => check(&scene),
        Command::Bench { scene, steps, threads } => bench(&scene, steps, &threads),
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
    let d = sim.derived.clone();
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
        scene.grains.diameter, scene.grains.density, d.mass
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

fn run(scene_path: &Path, out: Option<PathBuf>, threads: Option<usize>) -> ExitCode {
    let mut sim = match load(scene_path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if let Some(n) = threads {
        if let Err(e) = sim.set_threads(n) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    let out = out
        .or_else(|| sim.scene.output.path.as_ref().map(|p| bedload::scene::Scene::resolve(scene_path, p)))
        .unwrap_or_else(|| PathBuf::from(format!("{}.h5", sim.scene.name)));
    if let Err(e) = sim.open_output(&out) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    if let Some(w) = sim.derived.accuracy_warning() {
        eprintln!("{w}");
    }
    let total = sim.derived.steps;
    let duration = sim.scene.time.duration;
    eprintln!(
        "bedload: {} — {} grains, {} steps of {:.3e} s, writing {}",
        sim.scene.name,
        sim.contact_state().positions.len(),
        total,
        sim.derived.dem_step,
        out.display()
    );
    let started = Instant::now();
    let terminal = std::io::stderr().is_terminal();
    let bar = indicatif::ProgressBar::new(total);
    if terminal {
        bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg} ETA {eta}").expect("valid template"));
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut last_log = Instant::now();
    let every = (total / 1000).max(1);
    let result = sim.run(every, |clock, _| {
        let elapsed = started.elapsed().as_secs_f64();
        let rate = clock.step as f64 / elapsed.max(1e-9);
        let msg = format!("t = {:.4e}/{:.4e} s, {:.0} steps/s", clock.time, duration, rate);
        if terminal {
            bar.set_position(clock.step);
            bar.set_message(msg);
        } else if last_log.elapsed().as_secs_f64() > 10.0 {
            last_log = Instant::now();
            let eta = (total - clock.step) as f64 / rate;
            eprintln!("{:5.1}% {msg}, ETA {eta:.0} s", 100.0 * clock.step as f64 / total as f64);
        }
    });
    bar.finish_and_clear();
    let (status, code) = match &result {
        Ok(()) => ("complete".to_string(), ExitCode::SUCCESS),
        Err(f) => (format!("stopped: {f}"), ExitCode::from(1)),
    };
    if let Err(e) = sim.finish(&status) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    match result {
        Ok(()) => eprintln!("done: {} steps in {:.1} s; wrote {}", sim.clock().step, started.elapsed().as_secs_f64(), out.display()),
        Err(f) => eprintln!("error: run stopped at {f}\nthe file {} holds everything up to that step", out.display()),
    }
    code
}

fn bench(scene_path: &Path, steps: u64, threads: &[usize]) -> ExitCode {
    bedload::bench::run(scene_path, steps, threads)
}
