//! The flow solver's z operators and time scheme on the laminar open channel (issue 3,
//! tests 1, 2 and 4): exact steady profile, start-up of the bulk velocity converging at
//! second order in Δz on a stretched grid and at the scheme's order in Δt, and a projection
//! that leaves a divergence below round-off.

use bedload::flow::grid::{Top, VerticalGrid};
use bedload::flow::projection::{divergence, project, Mode, ProjectionScratch};
use bedload::flow::startup::{startup_bulk_velocity, MeanFlow};
use bedload::rng::SplitMix64;
use rustfft::num_complex::Complex64;

/// u = (G/2ν) z (2h − z) and U_b = G h²/(3ν), to round-off on a uniform grid.
#[test]
fn steady_laminar_profile_is_exact_on_a_uniform_grid() {
    let (g, nu, h) = (2.0e-3, 1.0e-6, 0.04);
    let mut flow = MeanFlow::at_rest(VerticalGrid::stretched(24, h, 0.0, Top::FreeSlip), nu);
    flow.steady(g);
    let scale = g * h * h / (2.0 * nu);
    for (k, &z) in flow.grid.centres.iter().enumerate() {
        let exact = g / (2.0 * nu) * z * (2.0 * h - z);
        assert!((flow.u[k] - exact).abs() < 1e-13 * scale, "z = {z}: {} vs {exact}", flow.u[k]);
    }
    assert!((flow.bulk_velocity() / (g * h * h / (3.0 * nu)) - 1.0).abs() < 1e-13);
    // Time stepping reaches the same state: 60 diffusion times of the slowest mode.
    let mut stepped = MeanFlow::at_rest(flow.grid.clone(), nu);
    let slowest = 4.0 * h * h / (std::f64::consts::PI.powi(2) * nu);
    for _ in 0..3000 {
        stepped.step(g, 0.02 * slowest);
    }
    assert!((stepped.bulk_velocity() / flow.bulk_velocity() - 1.0).abs() < 1e-12);
}

fn startup_error(cells: usize, steps: usize, time: f64) -> f64 {
    let grid = VerticalGrid::stretched(cells, 1.0, 1.5, Top::FreeSlip);
    let mut flow = MeanFlow::at_rest(grid, 1.0);
    for _ in 0..steps {
        flow.step(1.0, time / steps as f64);
    }
    flow.bulk_velocity() - startup_bulk_velocity(1.0, 1.0, 1.0, time)
}

/// Start-up from rest (h = ν = G = 1, t = 0.1): the bulk-velocity error falls at second
/// order in Δz on a tanh-stretched grid (γ = 1.5).
#[test]
fn startup_converges_at_second_order_in_space() {
    let errors: Vec<f64> = [16, 32, 64].iter().map(|&n| startup_error(n, 4000, 0.1).abs()).collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((1.85..2.2).contains(&order), "order {order} from errors {errors:?}");
    }
}

/// ... and at second order in Δt (the Crank–Nicolson part sets the order), measured against
/// the same grid stepped 64 times finer.
#[test]
fn startup_converges_at_second_order_in_time() {
    let reference = startup_error(32, 2048, 0.1);
    let errors: Vec<f64> = [16, 32, 64].iter().map(|&steps| (startup_error(32, steps, 0.1) - reference).abs()).collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((1.8..2.3).contains(&order), "order {order} from errors {errors:?}");
    }
}

/// Random divergent modes, projected: the discrete divergence is at round-off, and projecting
/// again changes nothing.
#[test]
fn projection_leaves_no_divergence() {
    let grid = VerticalGrid::stretched(40, 0.04, 2.0, Top::FreeSlip);
    let mut rng = SplitMix64::new(3);
    let mut scratch = ProjectionScratch::new(grid.cells());
    let mut div = vec![Complex64::new(0.0, 0.0); grid.cells()];
    let mut random = |n: usize| (0..n).map(|_| Complex64::new(rng.normal(), rng.normal())).collect::<Vec<_>>();
    for (kx, ky) in [(0.0, 0.0), (52.36, 0.0), (0.0, 104.7), (261.8, -314.2)] {
        let mut w = random(grid.cells() + 1);
        w[0] = Complex64::new(0.0, 0.0);
        w[grid.cells()] = Complex64::new(0.0, 0.0);
        let mut mode = Mode { kx, ky, u: random(grid.cells()), v: random(grid.cells()), w };
        divergence(&grid, &mode, &mut div);
        let before = div.iter().map(|d| d.norm()).fold(0.0, f64::max);
        project(&grid, &mut mode, &mut scratch);
        divergence(&grid, &mode, &mut div);
        let after = div.iter().map(|d| d.norm()).fold(0.0, f64::max);
        assert!(after < 1e-12 * before, "mode ({kx}, {ky}): divergence {after:e} after, {before:e} before");
        let projected = mode.clone();
        project(&grid, &mut mode, &mut scratch);
        let change = mode.u.iter().zip(&projected.u).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
        assert!(change < 1e-11, "second projection changed u by {change:e}");
    }
}

/// ∂²/∂z² is exact for quadratics on a uniform grid. On a stretched grid its pointwise
/// truncation error is only first order (the flux form's centres are not midway between
/// faces' neighbours), but the solution of u″ = f converges at second order (the known
/// supraconvergence of cell-centred schemes), which is what the solver relies on.
#[test]
fn second_derivative_order() {
    let uniform = VerticalGrid::stretched(10, 1.0, 0.0, Top::FreeSlip);
    let (a, b, c) = uniform.second_derivative();
    let u: Vec<f64> = uniform.centres.iter().map(|&z| z * (2.0 - z)).collect();
    for k in 0..10 {
        let d = b[k] * u[k] + if k > 0 { a[k] * u[k - 1] } else { 0.0 } + if k < 9 { c[k] * u[k + 1] } else { 0.0 };
        assert!((d + 2.0).abs() < 1e-11, "row {k}: {d}");
    }
    // u = sin(πz/2): u(0) = 0, u'(1) = 0, u'' = −(π/2)² u. Solve D2 u = f and compare.
    let error = |n: usize| {
        let grid = VerticalGrid::stretched(n, 1.0, 1.5, Top::FreeSlip);
        let (a, b, c) = grid.second_derivative();
        let k = std::f64::consts::FRAC_PI_2;
        let mut u: Vec<f64> = grid.centres.iter().map(|&z| -k * k * (k * z).sin()).collect();
        bedload::flow::tridiagonal::solve(&a, &b, &c, &mut u, &mut vec![0.0; n]);
        grid.centres.iter().zip(&u).map(|(&z, &v)| (v - (k * z).sin()).abs()).fold(0.0, f64::max)
    };
    let (e32, e64, e128) = (error(32), error(64), error(128));
    for order in [(e32 / e64).log2(), (e64 / e128).log2()] {
        assert!((1.9..2.1).contains(&order), "order {order}");
    }
}
