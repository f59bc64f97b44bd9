//! `bedload bench`: DEM throughput on a settled bed for several thread counts, and the
//! restitution error of a head-on wall impact against Δt_p next to the cost per simulated
//! second of that bed (speed against error). A driver, not a kernel.

use bedload::contact::{MaterialProperties, PairConstants};
use bedload::impact::head_on_impact;
use bedload::setup::dem::FEW_STEPS_PER_CONTACT;
use bedload::systems::resources::QuiescenceState;
use bedload::systems::simulation::Simulation;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// A bench scene named relative to the working folder, else to the sources the binary was
/// built from (so that `bedload bench` finds its default scene from any folder).
pub fn locate(scene: &Path) -> std::path::PathBuf {
    let beside_sources = Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    if scene.exists() || scene.is_absolute() || !beside_sources.exists() {
        scene.to_path_buf()
    } else {
        beside_sources
    }
}

/// The scene to time, with a laminar start in place of an initial flow field that has not been
/// made yet (said in a note): the cost of a flow step does not depend on the field (e.g. the
/// full paper cases, whose field `scenes/paper_open_channel.ron` takes hours to make). The
/// grains' cost may: the laminar start flows through the top of the bed and moves its grains,
/// so with quiescence almost none sleeps (0.1 % of the full case 4 bed after 8,000 steps).
/// Grains from a file not made yet are refused when the simulation is built, as `run` refuses
/// them: they are the work being timed.
fn bench_scene(scene_path: &Path) -> Result<(bedload::scene::Scene, String), bedload::scene::SceneError> {
    use bedload::setup::checks::{missing_inputs, without_missing_inputs};
    let (scene, text) = bedload::scene::Scene::from_file(scene_path)?;
    let missing: Vec<_> = missing_inputs(&scene, scene_path).into_iter().filter(|(field, _)| *field == "flow.initial").collect();
    if let Some((_, file)) = missing.first() {
        eprintln!(
            "note: {} is not made yet; timing from a laminar start instead (the flow step costs the same; the grains, which the laminar start moves and which then cannot sleep, may cost more than in a developed run)",
            file.display()
        );
    }
    Ok((without_missing_inputs(&scene, &missing), text))
}

pub fn run(scene_path: &Path, steps: u64, warm_up: u64, threads: &[usize]) -> ExitCode {
    let mut per_step_one_thread = None;
    let mut grains = 0usize;
    let mut scene = None;
    // Under mpirun every rank runs the bench and rank 0 reports (issue 13).
    let ranks = bedload::ranks::Ranks::world();
    let say = ranks.is_root();
    if say {
        println!("DEM throughput: {} ({steps} timed steps after {warm_up} warm-up steps)", scene_path.display());
        if ranks.size > 1 {
            println!("  on {} ranks (mpirun), each with the threads below; rank 0's times", ranks.size);
        }
    }
    let (timed, text) = match bench_scene(scene_path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for &n in threads {
        let built = Simulation::new(timed.clone(), text.clone(), scene_path);
        let mut sim = match built.and_then(|mut s| s.set_threads(n).and_then(|_| s.distribute(ranks)).map(|_| s)) {
            Ok(s) => s,
            Err(e) => {
                if say {
                    eprintln!("error: {e}");
                }
                return ExitCode::from(2);
            }
        };
        grains = sim.contact_state().positions.len();
        // Timed in twenty pieces, to sample how many grains sleep (scenes with quiescence).
        let (mut asleep_sum, mut evaluated_sum) = (0u64, 0u64);
        let result = sim.run_steps(warm_up).and_then(|_| {
            let started = Instant::now();
            let piece = steps.div_ceil(20).max(1);
            let mut done = 0;
            while done < steps {
                let n = piece.min(steps - done);
                sim.run_steps(n)?;
                if let Some(q) = sim.world.get_resource::<QuiescenceState>() {
                    asleep_sum += n * q.count;
                    // After a rebuild every contact is evaluated: then every grain counts.
                    evaluated_sum += n * (if q.full { grains } else { q.marked.len() }) as u64;
                }
                done += n;
            }
            Ok(started.elapsed().as_secs_f64())
        });
        let seconds = match result {
            Ok(s) => s,
            Err(f) => {
                eprintln!("error: the bench run stopped: {f}");
                return ExitCode::from(1);
            }
        };
        let split = sim.profile_steps(steps);
        if !say {
            continue;
        }
        let rate = grains as f64 * steps as f64 / seconds;
        let contacts = sim.contact_state().stats.contacts;
        println!(
            "  {n} thread(s): {grains} grains × {steps} steps in {seconds:.3} s = {:.3e} particle-steps/s ({:.3e} per thread); {:.2} contacts per grain ({:.2} grain and {:.2} bed candidates listed per grain), {} neighbour builds",
            rate,
            rate / (n * ranks.size) as f64,
            2.0 * contacts as f64 / grains as f64,
            sim.contact_state().lists.grains.index.len() as f64 / grains as f64,
            sim.contact_state().lists.bed.index.len() as f64 / grains as f64,
            sim.contact_state().lists.builds
        );
        if sim.world.contains_resource::<QuiescenceState>() {
            let asleep = asleep_sum as f64 / (steps as f64 * grains as f64);
            println!(
                "    quiescent grains: {:.1} % asleep on average, {:.1} % evaluated (awake, or asleep beside an awake grain); {:.1} ns per grain-step over all grains, {:.1} ns per awake grain-step",
                100.0 * asleep,
                100.0 * evaluated_sum as f64 / (steps as f64 * grains as f64),
                1e9 * seconds / (grains as f64 * steps as f64),
                1e9 * seconds / ((1.0 - asleep) * grains as f64 * steps as f64)
            );
        }
        let per_simulated_second = seconds / steps as f64 / sim.clock().dem_step;
        println!(
            "    wall time per simulated second: {per_simulated_second:.0} s ({} for the scene's {} s)",
            super::check::duration_text(per_simulated_second * sim.scene.time.duration),
            sim.scene.time.duration
        );
        if n == 1 || per_step_one_thread.is_none() {
            per_step_one_thread = Some(seconds / steps as f64);
        }
        match split {
            Ok(parts) => {
                let total: f64 = parts.iter().map(|p| p.1).sum();
                println!("    split by system set over {steps} more steps ({:.3} s; ns per grain-step):", total);
                for (name, s) in parts.iter().filter(|p| p.1 > 0.0) {
                    println!("      {name:<20} {:8.3} s {:6.1} % {:8.1}", s, 100.0 * s / total, 1e9 * s / (grains as f64 * steps as f64));
                }
            }
            Err(f) => eprintln!("    (no split: {f})"),
        }
        scene = Some((sim.scene.clone(), sim.derived.as_ref().map(|d| d.contact_time).unwrap_or(f64::INFINITY)));
    }
    let (Some(per_step), Some((scene, contact_time))) = (per_step_one_thread, scene) else {
        return ExitCode::SUCCESS;
    };
    if ranks.size > 1 {
        // The table is the same on any rank count; it is one rank's.
        return ExitCode::SUCCESS;
    }

    println!("\nSpeed against error: head-on impact on the wall at 0.1 m/s (the paper's grain and material)");
    println!("  cost = wall seconds per simulated second of this bed on {} thread(s), at the measured step cost", threads[0]);
    println!(
        "  plain: the paper's setting; predicted: contact.predict_velocity = true (damping sees v_(n+1) estimated from the last force)"
    );
    let restitution_error = |e: f64, dt: f64, predict: bool| {
        let m = MaterialProperties {
            youngs_modulus: scene.material_spec().youngs_modulus,
            poisson_ratio: scene.material_spec().poisson_ratio,
            restitution: e,
            friction: scene.material_spec().friction,
        };
        let c = PairConstants::between(&m, &m, scene.contact.clip_attractive_normal);
        let radius = 0.5 * scene.grains_spec().diameter;
        let mass = scene.grains_spec().density * std::f64::consts::PI / 6.0 * scene.grains_spec().diameter.powi(3);
        (head_on_impact(&c, radius, mass, 0.1, dt, predict).restitution - e) / e
    };
    let mut header = format!("  {:>10}", "dt_p (s)");
    for e in RESTITUTIONS {
        header += &format!(" {:>16} {:>16}", format!("e={e} plain"), "predicted");
    }
    println!("{header} {:>14}", "cost (s/s)");
    for dt in [5e-8, 1e-7, 2e-7, 5e-7, 1e-6, 1.5e-6, 2e-6, 3e-6, 4e-6] {
        let mut row = format!("  {dt:>10.1e}");
        for e in RESTITUTIONS {
            row += &format!(" {:>15.3}% {:>15.3}%", 100.0 * restitution_error(e, dt, false), 100.0 * restitution_error(e, dt, true));
        }
        // The bed's cost scales with the number of steps per simulated second.
        println!("{row} {:>14.1}", per_step / dt);
    }
    // The largest predicted step whose restitution error, for every e, stays inside the paper's
    // own error band (its worst |error|, plain at Δt_p = 5e-7 s: e = 0.01), and which resolves a
    // contact at the scene's impact velocity by at least FEW_STEPS_PER_CONTACT steps.
    let band = RESTITUTIONS.iter().map(|&e| restitution_error(e, PAPER_STEP, false).abs()).fold(0.0, f64::max);
    let within =
        |dt: f64| contact_time / dt >= FEW_STEPS_PER_CONTACT && RESTITUTIONS.iter().all(|&e| restitution_error(e, dt, true).abs() <= band);
    let candidates: Vec<f64> = (0..=60).map(|k| PAPER_STEP * (1.0 + 0.1 * k as f64)).collect();
    match candidates.iter().take_while(|&&dt| within(dt)).last() {
        Some(dt) => println!(
            "  largest predicted step with every |error| ≤ the paper's worst ({:.2}%) and ≥ {FEW_STEPS_PER_CONTACT} steps per contact ({contact_time:.3e} s): {dt:.2e} s, {:.1}× fewer steps",
            100.0 * band,
            dt / PAPER_STEP
        ),
        None => println!("  no predicted step from {PAPER_STEP:e} s up keeps every error within the paper's band"),
    }
    println!("\nThe LAMMPS peer on the same bed: bash ../shared/bench/lammps/run.sh {grains} {steps} 5e-7");
    ExitCode::SUCCESS
}

/// The restitutions the error table covers: the paper's grain and two livelier ones.
const RESTITUTIONS: [f64; 3] = [0.01, 0.5, 0.9];

/// The paper's Δt_p (PAPER.md Table 1).
const PAPER_STEP: f64 = 5e-7;

/// Cost of the flow solver's RK3 step on an NXxNYxNZ closed channel with turbulent-like
/// perturbations, for each thread count, next to its FFT floor: the 27 horizontal transforms
/// a step makes (per substep u, v, w back and six products forward), timed alone
/// (`bedload bench --flow 128x256x128`).
pub fn flow_step(size: &str, steps: u64, threads: &[usize]) -> ExitCode {
    use bedload::flow::grid::Top;
    use bedload::flow::solver::{ChannelFlow, ChannelGeometry, Forcing, StepRule};
    let dims: Vec<usize> = size.split('x').filter_map(|v| v.parse().ok()).collect();
    let [nx, ny, nz] = dims[..] else {
        eprintln!("error: --flow {size}: expected NXxNYxNZ, e.g. 128x256x128");
        return ExitCode::from(2);
    };
    if nx < 4 || ny < 4 || nz < 4 {
        eprintln!("error: --flow {size}: each size must be at least 4");
        return ExitCode::from(2);
    }
    let points = (nx * ny * nz) as f64;
    let ranks = bedload::ranks::Ranks::world();
    let say = ranks.is_root();
    if say {
        println!("Flow step: {nx} x {ny} x {nz} = {points:.0} points, {steps} timed steps after 3 warm-up steps");
        if ranks.size == 1 {
            println!("  floor = the 27 horizontal FFTs of one RK3 step (3 substeps x (3 inverse + 6 forward)), timed alone");
        } else {
            println!("  on {} ranks (mpirun), each with the threads below; rank 0's times", ranks.size);
        }
    }
    let geometry = ChannelGeometry { nx, ny, nz, lx: 0.12, ly: 0.06, height: 0.04, stretching: 1.5, top: Top::NoSlip };
    for &n in threads {
        let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build() else { return ExitCode::from(2) };
        // One rank also times the FFT floor; several report the bytes each step sends.
        let result: Result<(f64, f64, Option<usize>), String> = pool.install(|| {
            let mut flow = ChannelFlow::new(geometry, 1e-6, Forcing::BulkVelocity(0.1));
            flow.set_laminar();
            flow.perturb(0.01, 1);
            flow.distribute(ranks)?;
            let rule = StepRule::Cfl { target: 1.0, max: 1e-2 };
            for _ in 0..3 {
                flow.step(rule).expect("a stable bench flow");
            }
            let started = Instant::now();
            for _ in 0..steps {
                flow.step(rule).expect("a stable bench flow");
            }
            let step = started.elapsed().as_secs_f64() / steps as f64;
            if let Some(split) = flow.split() {
                return Ok((step, 0.0, Some(split.bytes_sent_per_step())));
            }
            let started = Instant::now();
            for _ in 0..steps {
                flow.transforms_of_one_step();
            }
            Ok((step, started.elapsed().as_secs_f64() / steps as f64, None))
        });
        let (step, floor, sent) = match result {
            Ok(r) => r,
            Err(e) => {
                if say {
                    eprintln!("error: --flow {size}: {e}");
                }
                return ExitCode::from(2);
            }
        };
        if !say {
            continue;
        }
        match sent {
            Some(bytes) => println!(
                "  {n} thread(s) per rank: {:8.2} ms per step ({:6.1} ns per point), {:.1} MB sent by rank 0 per step",
                1e3 * step,
                1e9 * step / points,
                bytes as f64 / 1e6
            ),
            None => println!(
                "  {n} thread(s): {:8.2} ms per step ({:6.1} ns per point), FFT floor {:8.2} ms ({:6.1} ns per point): step = {:.2} x floor",
                1e3 * step,
                1e9 * step / points,
                1e3 * floor,
                1e9 * floor / points,
                step / floor
            ),
        }
    }
    ExitCode::SUCCESS
}
