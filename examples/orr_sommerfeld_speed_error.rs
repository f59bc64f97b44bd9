//! Speed against error of the flow solver (issue 3, benchmarks): the Tollmien–Schlichting
//! growth rate of plane Poiseuille flow at Re = 7500, α = 1 (reference ω_i = 0.00223497,
//! `shared/reference/orr_sommerfeld/`) from the full nonlinear solver, against n_z and Δt,
//! with the wall time of each run. Prints a Markdown table.
//!
//! cargo run --release --example orr_sommerfeld_speed_error

use bedload::flow::grid::Top;
use bedload::flow::solver::{ChannelFlow, ChannelGeometry, Forcing, StepRule};
use std::f64::consts::TAU;
use std::time::Instant;

const EXACT: f64 = 0.002_234_97;

/// Growth rate of the fluctuation energy over 200 ≤ t ≤ 300, and the wall seconds of the run.
fn growth_rate(nz: usize, dt: f64) -> (f64, f64) {
    let nu = 1.0 / 7500.0;
    let geometry = ChannelGeometry { nx: 4, ny: 4, nz, lx: TAU, ly: 1.0, height: 2.0, stretching: 1.5, top: Top::NoSlip };
    let mut flow = ChannelFlow::new(geometry, nu, Forcing::PressureGradient(2.0 * nu));
    flow.set_laminar();
    let (mut u, v, mut w) = flow.velocity();
    let plane = 16;
    let grid = flow.grid().clone();
    for (k, &z) in grid.centres.iter().enumerate() {
        let y = z - 1.0;
        for i in 0..plane {
            u[k * plane + i] += 1e-6 * -4.0 * y * (1.0 - y * y) * (TAU * (i % 4) as f64 / 4.0).cos();
        }
    }
    for (k, &z) in grid.faces.iter().enumerate() {
        let y = z - 1.0;
        for i in 0..plane {
            w[k * plane + i] = 1e-6 * (1.0 - y * y).powi(2) * (TAU * (i % 4) as f64 / 4.0).sin();
        }
    }
    flow.set_velocity(&u, &v, &w);
    let started = Instant::now();
    let steps = |t: f64| (t / dt).round() as usize;
    for _ in 0..steps(200.0) {
        flow.step(StepRule::Fixed(dt)).expect("stable");
    }
    let start = flow.kinetic_energy_parts().1;
    for _ in 0..steps(100.0) {
        flow.step(StepRule::Fixed(dt)).expect("stable");
    }
    ((flow.kinetic_energy_parts().1 / start).ln() / 200.0, started.elapsed().as_secs_f64())
}

fn main() {
    println!("| n_z | Δt | steps | ω_i | error | wall s | µs per step |");
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    let mut runs: Vec<(usize, f64)> = [32, 48, 64, 96, 128].iter().map(|&n| (n, 0.04)).collect();
    runs.extend([0.08, 0.02, 0.01].iter().map(|&dt| (64, dt)));
    for (nz, dt) in runs {
        let (rate, wall) = growth_rate(nz, dt);
        let steps = (300.0 / dt).round();
        println!(
            "| {nz} | {dt} | {steps} | {rate:.6} | {:+.2} % | {wall:.1} | {:.0} |",
            100.0 * (rate - EXACT) / EXACT,
            1e6 * wall / steps
        );
    }
}
