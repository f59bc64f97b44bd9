//! Orr–Sommerfeld (issue 3, test 5): a small perturbation of plane Poiseuille flow at
//! Re = 7500, α = 1, advanced by the linearised mode solver (same grid, RK3–CN and
//! projection as the full solver), grows at ω_i = α c_i of
//! `shared/reference/orr_sommerfeld/plane_poiseuille_least_stable.csv`, with the error
//! falling at second order as n_z grows.

use bedload::flow::grid::{Top, VerticalGrid};
use bedload::flow::linear::LinearMode;
use bedload::flow::projection::Mode;
use rustfft::num_complex::Complex64;

fn reference_growth_rate(re: f64) -> f64 {
    let text =
        std::fs::read_to_string("../shared/reference/orr_sommerfeld/plane_poiseuille_least_stable.csv").expect("shared reference data");
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>())
        .find(|row| row[0] == re && row[1] == 1.0)
        .map(|row| row[4])
        .expect("a row for this Re")
}

/// Channel y ∈ [−1, 1] as z ∈ [0, 2], U = 1 − y², ν = 1/Re; the perturbation starts from the
/// stream function (1 − y²)² and, after the stable modes have decayed (t = 200), its energy
/// grows at 2 ω_i; measured over 200 ≤ t ≤ 300.
fn growth_rate(cells: usize, re: f64, dt: f64) -> f64 {
    let grid = VerticalGrid::stretched(cells, 2.0, 1.5, Top::NoSlip);
    let y = |z: f64| z - 1.0;
    let u = grid.centres.iter().map(|&z| Complex64::new(-4.0 * y(z) * (1.0 - y(z).powi(2)), 0.0)).collect();
    let w = grid.faces.iter().map(|&z| Complex64::new(0.0, -(1.0 - y(z).powi(2)).powi(2))).collect();
    let mode = Mode { kx: 1.0, ky: 0.0, u, v: vec![Complex64::new(0.0, 0.0); cells], w };
    let mut flow = LinearMode::new(grid, 1.0, 1.0 / re, |z| (1.0 - (z - 1.0f64).powi(2), -2.0 * (z - 1.0)), mode);
    for _ in 0..(200.0 / dt).round() as usize {
        flow.step(dt);
    }
    let start = flow.energy();
    for _ in 0..(100.0 / dt).round() as usize {
        flow.step(dt);
    }
    (flow.energy() / start).ln() / (2.0 * 100.0)
}

#[test]
fn tollmien_schlichting_wave_grows_at_the_orszag_rate() {
    let exact = reference_growth_rate(7500.0);
    let rates: Vec<f64> = [32, 64, 128].iter().map(|&n| growth_rate(n, 7500.0, 0.01)).collect();
    let errors: Vec<f64> = rates.iter().map(|r| (r - exact).abs()).collect();
    // Measured: errors 3.07e-3, 8.73e-4, 2.32e-4 (orders 1.81, 1.91: nearly asymptotic).
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((1.75..2.1).contains(&order), "order {order}; rates {rates:?}, exact {exact}");
    }
    assert!(errors[2] < 0.12 * exact, "n_z = 128: {} vs {exact}", rates[2]);
    // Richardson extrapolation of the two finest grids, assuming order 2: 0.8 % off.
    let extrapolated = (4.0 * rates[2] - rates[1]) / 3.0;
    assert!((extrapolated / exact - 1.0).abs() < 1.2e-2, "extrapolated {extrapolated} vs {exact}");
}

/// With the incremental pressure the pressure-coupled mode is second order in Δt: differences
/// of the growth rate between Δt = 0.04, 0.02, 0.01 fall by 3.7 (measured; 2 would mean the
/// first-order splitting of a plain projection).
#[test]
fn growth_rate_is_second_order_in_time() {
    let rates: Vec<f64> = [0.04, 0.02, 0.01].iter().map(|&dt| growth_rate(64, 7500.0, dt)).collect();
    let order = ((rates[0] - rates[1]) / (rates[1] - rates[2])).abs().log2();
    assert!((1.7..2.3).contains(&order), "order {order}: {rates:?}");
}

/// The open channel (no-slip bed, free-slip lid), U = 2ζ − ζ², Re = 10⁴, αh = 1: the least-damped
/// mode decays at α c_i = −0.03516728 (shared/reference/README.md, §3: the odd plane-Poiseuille
/// mode 0.96463092 − 0.03516728i). A neighbouring mode beats with it at the 1e-5 level, so the
/// rate over 200 ≤ t ≤ 300 is compared to 0.2 % (0.07 % measured at n_z = 64).
#[test]
fn open_channel_least_damped_mode_decays_at_its_rate() {
    let exact = -0.035_167_28;
    let grid = VerticalGrid::stretched(64, 1.0, 1.5, Top::FreeSlip);
    let psi = |z: f64| z * z * (1.0 - z) * (2.0 - z);
    let dpsi = |z: f64| 2.0 * z * (1.0 - z) * (2.0 - z) - z * z * (2.0 - z) - z * z * (1.0 - z);
    let u = grid.centres.iter().map(|&z| Complex64::new(dpsi(z), 0.0)).collect();
    let w = grid.faces.iter().map(|&z| Complex64::new(0.0, -psi(z))).collect();
    let mode = Mode { kx: 1.0, ky: 0.0, u, v: vec![Complex64::new(0.0, 0.0); 64], w };
    let mut flow = LinearMode::new(grid, 1.0, 1e-4, |z| (2.0 * z - z * z, 2.0 - 2.0 * z), mode);
    for _ in 0..20_000 {
        flow.step(0.01);
    }
    let start = flow.energy();
    for _ in 0..10_000 {
        flow.step(0.01);
    }
    let rate = (flow.energy() / start).ln() / 200.0;
    assert!((rate / exact - 1.0).abs() < 2e-3, "decay rate {rate} vs {exact}");
}
