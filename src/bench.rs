//! `bedload bench`: DEM throughput on a settled bed for several thread counts, and the
//! restitution error of a head-on wall impact against Δt_p next to the cost per simulated
//! second of that bed (speed against error). A driver, not a kernel.

use crate::contact::{MaterialProperties, PairConstants};
use crate::impact::head_on_impact;
use crate::systems::simulation::Simulation;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

pub fn run(scene_path: &Path, steps: u64, threads: &[usize]) -> ExitCode {
    let mut per_step_one_thread = None;
    let mut grains = 0usize;
    let mut scene = None;
    println!("DEM throughput: {} ({} timed steps after 50 warm-up steps)", scene_path.display(), steps);
    for &n in threads {
        let mut sim = match Simulation::from_scene_file(scene_path).and_then(|mut s| s.set_threads(n).map(|_| s)) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        };
        grains = sim.contact_state().positions.len();
        let result = sim.run_steps(50).and_then(|_| {
            let started = Instant::now();
            sim.run_steps(steps)?;
            Ok(started.elapsed().as_secs_f64())
        });
        let seconds = match result {
            Ok(s) => s,
            Err(f) => {
                eprintln!("error: the bench run stopped: {f}");
                return ExitCode::from(1);
            }
        };
        let rate = grains as f64 * steps as f64 / seconds;
        let contacts = sim.contact_state().stats.contacts;
        println!(
            "  {n} thread(s): {grains} grains × {steps} steps in {seconds:.3} s = {:.3e} particle-steps/s ({:.3e} per thread); {:.2} contacts per grain, {} neighbour builds",
            rate,
            rate / n as f64,
            2.0 * contacts as f64 / grains as f64,
            sim.contact_state().lists.builds
        );
        if n == 1 || per_step_one_thread.is_none() {
            per_step_one_thread = Some(seconds / steps as f64);
        }
        scene = Some(sim.scene.clone());
    }
    let (Some(per_step), Some(scene)) = (per_step_one_thread, scene) else {
        return ExitCode::SUCCESS;
    };

    println!("\nSpeed against error: head-on impact on the wall at 0.1 m/s (the paper's grain and material)");
    println!("  cost = wall seconds per simulated second of this bed on {} thread(s), at the measured step cost", threads[0]);
    println!("  predicted: contact.predict_velocity = true (damping sees v_(n+1) estimated from the last force)");
    println!(
        "  {:>10} {:>12} {:>10} {:>12} {:>10} {:>12} {:>10} {:>12} {:>10} {:>14}",
        "dt_p (s)", "e=0.01", "err", "predicted", "err", "e=0.5", "err", "e=0.9", "err", "cost (s/s)"
    );
    let radius = 0.5 * scene.grains.diameter;
    let mass = scene.grains.density * std::f64::consts::PI / 6.0 * scene.grains.diameter.powi(3);
    for dt in [5e-8, 1e-7, 2e-7, 5e-7, 1e-6, 2e-6, 4e-6] {
        let mut cells = Vec::new();
        for (e, predict) in [(0.01, false), (0.01, true), (0.5, false), (0.9, false)] {
            let m = MaterialProperties {
                youngs_modulus: scene.material.youngs_modulus,
                poisson_ratio: scene.material.poisson_ratio,
                restitution: e,
                friction: scene.material.friction,
            };
            let c = PairConstants::between(&m, &m, scene.contact.clip_attractive_normal);
            let r = head_on_impact(&c, radius, mass, 0.1, dt, predict);
            cells.push(format!("{:>12.5} {:>9.2}%", r.restitution, 100.0 * (r.restitution - e) / e));
        }
        // The bed's cost scales with the number of steps per simulated second.
        let cost = per_step / dt;
        println!("  {dt:>10.1e} {} {:>14.1}", cells.join(" "), cost);
    }
    println!("\nThe LAMMPS peer on the same bed: bash ../shared/bench/lammps/run.sh {grains} {steps} 5e-7");
    ExitCode::SUCCESS
}

/// The FFT floor of a flow step: one forward and one inverse horizontal transform of an
/// nx × ny × nz field, for each thread count (`bedload bench --fft 128x256x128`).
pub fn fft_floor(size: &str, threads: &[usize]) -> ExitCode {
    let dims: Vec<usize> = size.split('x').filter_map(|v| v.parse().ok()).collect();
    let [nx, ny, nz] = dims[..] else {
        eprintln!("error: --fft {size}: expected NXxNYxNZ, e.g. 128x256x128");
        return ExitCode::from(2);
    };
    let transform = crate::flow::spectral::HorizontalTransform::new(nx, ny, nz, 1.0, 1.0);
    let physical: Vec<f64> = (0..nx * ny * nz).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
    let mut spectral = vec![rustfft::num_complex::Complex64::new(0.0, 0.0); transform.plane_len() * nz];
    let mut back = vec![0.0; physical.len()];
    println!("FFT floor: forward + inverse of one {nx} x {ny} x {nz} field ({} points)", nx * ny * nz);
    for &n in threads {
        let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build() else { return ExitCode::from(2) };
        let seconds = pool.install(|| {
            transform.forward(&physical, &mut spectral);
            transform.inverse(&mut spectral, &mut back);
            let started = Instant::now();
            let repeats = 10;
            for _ in 0..repeats {
                transform.forward(&physical, &mut spectral);
                transform.inverse(&mut spectral, &mut back);
            }
            started.elapsed().as_secs_f64() / repeats as f64
        });
        println!(
            "  {n} thread(s): {:.2} ms per forward + inverse, {:.2} ns per grid point",
            1e3 * seconds,
            1e9 * seconds / (nx * ny * nz) as f64
        );
    }
    ExitCode::SUCCESS
}
