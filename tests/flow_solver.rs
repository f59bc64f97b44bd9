//! The full channel-flow solver (issue 3, verification 1, 3, 4, 5, 6, 7, 8): exact laminar
//! states, modes with known decay rates, Orr–Sommerfeld growth, bulk forcing, thread
//! independence and the hard cases.

use bedload::flow::grid::Top;
use bedload::flow::solver::{ChannelFlow, ChannelGeometry, Forcing, StepRule};
use bedload::flow::tridiagonal;
use std::f64::consts::{PI, TAU};

#[allow(clippy::too_many_arguments)]
fn geometry(nx: usize, ny: usize, nz: usize, lx: f64, ly: f64, height: f64, stretching: f64, top: Top) -> ChannelGeometry {
    ChannelGeometry { nx, ny, nz, lx, ly, height, stretching, top }
}

/// Physical fields from closures of (x, y, z): u, v at the centres, w on the faces.
fn fields(flow: &ChannelFlow, u: impl Fn(f64, f64, f64) -> f64, w: impl Fn(f64, f64, f64) -> f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let g = flow.geometry;
    let grid = flow.grid();
    let sample = |zs: &[f64], f: &dyn Fn(f64, f64, f64) -> f64| {
        let mut out = Vec::with_capacity(zs.len() * g.nx * g.ny);
        for &z in zs {
            for j in 0..g.ny {
                for i in 0..g.nx {
                    out.push(f(i as f64 * g.lx / g.nx as f64, j as f64 * g.ly / g.ny as f64, z));
                }
            }
        }
        out
    };
    let uf = sample(&grid.centres, &u);
    let vf = vec![0.0; uf.len()];
    let wf = sample(&grid.faces, &w);
    (uf, vf, wf)
}

/// Test 1: under a constant G on a uniform grid the laminar profile u = (G/2ν) z (2h − z) is
/// exact at the centres and stays so, with bulk G h²/(3ν).
#[test]
fn laminar_open_channel_is_exact_and_steady() {
    let (g, nu, h) = (2e-3, 1e-6, 0.04);
    let mut flow = ChannelFlow::new(geometry(8, 8, 16, 0.12, 0.06, h, 0.0, Top::FreeSlip), nu, Forcing::PressureGradient(g));
    flow.set_laminar();
    let exact: Vec<f64> = flow.grid().centres.iter().map(|&z| g / (2.0 * nu) * z * (2.0 * h - z)).collect();
    let scale = g * h * h / (2.0 * nu);
    for _ in 0..20 {
        flow.step(StepRule::Fixed(2e-3)).unwrap();
    }
    for (a, b) in flow.mean_profile().iter().zip(&exact) {
        assert!((a - b).abs() < 1e-13 * scale, "{a} vs {b}");
    }
    let bulk = g * h * h / (3.0 * nu);
    assert!((flow.bulk_velocity() / bulk - 1.0).abs() < 1e-13, "{} vs {bulk}", flow.bulk_velocity());
    assert!(flow.kinetic_energy_parts().1 < 1e-30 * scale * scale);
    // The drive is reported as it is, also for a state set from fields (a file) rather than
    // `set_laminar`: θ and u* are taken from it.
    assert_eq!(flow.pressure_gradient, g);
    let mut from_fields = ChannelFlow::new(geometry(8, 8, 16, 0.12, 0.06, h, 0.0, Top::FreeSlip), nu, Forcing::PressureGradient(g));
    let (u, v, w) = flow.velocity();
    from_fields.set_velocity(&u, &v, &w);
    assert_eq!(from_fields.pressure_gradient, g);
    from_fields.step(StepRule::Fixed(2e-3)).unwrap();
    assert_eq!(from_fields.pressure_gradient, g);
}

/// The eigenvalue of the discrete ∂²/∂z² nearest `guess` and its eigenvector, by inverse iteration.
fn discrete_mode(flow: &ChannelFlow, guess: f64) -> (f64, Vec<f64>) {
    let (a, b, c) = flow.grid().second_derivative();
    let n = b.len();
    let shifted: Vec<f64> = b.iter().map(|b| b - guess).collect();
    let mut x = vec![1.0; n];
    let mut scratch = vec![0.0; n];
    for _ in 0..60 {
        tridiagonal::solve(&a, &shifted, &c, &mut x, &mut scratch);
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= norm);
    }
    let k = (0..n).max_by(|&i, &j| x[i].abs().total_cmp(&x[j].abs())).unwrap();
    let applied = b[k] * x[k] + if k > 0 { a[k] * x[k - 1] } else { 0.0 } + if k + 1 < n { c[k] * x[k + 1] } else { 0.0 };
    (applied / x[k], x)
}

/// Test 3a: the pressure-free shear mode u = f(z) cos(k_y y), f the discrete eigenvector near
/// sin(λz), decays by exactly the RK3–CN amplification of its discrete eigenvalue; its
/// eigenvalue tends to −λ² at second order.
#[test]
fn shear_mode_decays_at_the_discrete_rate() {
    let (nu, h, dt) = (0.1, 1.0, 0.01);
    let mut errors = Vec::new();
    for nz in [16, 32, 64] {
        let mut flow = ChannelFlow::new(geometry(4, 8, nz, TAU, TAU, h, 1.2, Top::FreeSlip), nu, Forcing::PressureGradient(0.0));
        let lambda = PI / (2.0 * h);
        let (mu, shape) = discrete_mode(&flow, -lambda * lambda);
        errors.push((mu + lambda * lambda).abs());
        let centres = flow.grid().centres.clone();
        let (u, v, w) = fields(&flow, |_, y, z| shape[centres.iter().position(|&c| c == z).unwrap()] * y.cos(), |_, _, _| 0.0);
        flow.set_velocity(&u, &v, &w);
        let start = flow.kinetic_energy();
        let steps = 50;
        for _ in 0..steps {
            flow.step(StepRule::Fixed(dt)).unwrap();
        }
        let eigenvalue = nu * (mu - 1.0);
        let per_step: f64 = bedload::flow::rk3::ALPHA.iter().map(|a| (1.0 + a * dt * eigenvalue) / (1.0 - a * dt * eigenvalue)).product();
        let expected = start * per_step.powi(2 * steps);
        assert!((flow.kinetic_energy() / expected - 1.0).abs() < 1e-11, "n_z {nz}: {} vs {expected}", flow.kinetic_energy());
    }
    for e in errors.windows(2) {
        let order = (e[0] / e[1]).log2();
        assert!((1.9..2.1).contains(&order), "eigenvalue order {order}: {errors:?}");
    }
}

/// The Stokes mode of the open channel in x–z, w = φ(z) cos(αx) with
/// φ = cosh αz − coth(αh) sinh αz − cos βz + (α/β) coth(αh) sin βz: no slip at z = 0, w = 0 and
/// φ″ = 0 at the lid when tan βh = (β/α) tanh αh; it decays at −ν(α² + β²).
fn stokes_mode(alpha: f64, h: f64) -> (f64, impl Fn(f64) -> f64, impl Fn(f64) -> f64) {
    let f = |b: f64| (b * h).tan() - b / alpha * (alpha * h).tanh();
    let (mut lo, mut hi) = (PI / h + 1e-9, 1.5 * PI / h - 1e-9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(lo) * f(mid) <= 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    let beta = 0.5 * (lo + hi);
    let coth = 1.0 / (alpha * h).tanh();
    let phi = move |z: f64| (alpha * z).cosh() - coth * (alpha * z).sinh() - (beta * z).cos() + alpha / beta * coth * (beta * z).sin();
    let dphi = move |z: f64| {
        alpha * (alpha * z).sinh() - alpha * coth * (alpha * z).cosh() + beta * (beta * z).sin() + alpha * coth * (beta * z).cos()
    };
    (beta, phi, dphi)
}

/// Test 3b: the pressure-coupled Stokes mode decays at its exact rate; the error falls at
/// second order in n_z on a stretched grid.
#[test]
fn pressure_coupled_mode_decays_at_its_exact_rate() {
    let (nu, h, alpha, dt) = (0.05, 1.0, 1.0, 2e-3);
    let (beta, phi, dphi) = stokes_mode(alpha, h);
    let exact = -nu * (alpha * alpha + beta * beta);
    let mut errors = Vec::new();
    for nz in [16, 32, 64] {
        let mut flow = ChannelFlow::new(geometry(4, 1, nz, TAU / alpha, 1.0, h, 1.2, Top::FreeSlip), nu, Forcing::PressureGradient(0.0));
        let amplitude = 1e-6;
        let (u, v, w) =
            fields(&flow, |x, _, z| -amplitude * dphi(z) * (alpha * x).sin() / alpha, |x, _, z| amplitude * phi(z) * (alpha * x).cos());
        flow.set_velocity(&u, &v, &w);
        for _ in 0..250 {
            flow.step(StepRule::Fixed(dt)).unwrap();
        }
        let start = flow.kinetic_energy();
        for _ in 0..250 {
            flow.step(StepRule::Fixed(dt)).unwrap();
        }
        let rate = (flow.kinetic_energy() / start).ln() / (2.0 * 250.0 * dt);
        errors.push((rate - exact).abs() / exact.abs());
    }
    // Measured: 8.8e-3, 2.2e-3, 5.5e-4 (order 2.0 twice).
    assert!(errors[2] < 2e-3, "relative errors {errors:?} (exact rate {exact})");
    for e in errors.windows(2) {
        let order = (e[0] / e[1]).log2();
        assert!((1.8..2.3).contains(&order), "order {order}: {errors:?}");
    }
}

/// Start-up from rest through the production solver (the `flow_kernels::startup_*` tests check
/// the mean-flow kernel `MeanFlow`): h = ν = G = 1 on a 4 × 4 × n_z open channel stretched at
/// γ = 1.5, U_b(0.1) against the series solution, error falling at second order in Δz.
#[test]
fn production_solver_starts_up_at_second_order() {
    let errors: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&nz| {
            let mut flow = ChannelFlow::new(geometry(4, 4, nz, 1.0, 1.0, 1.0, 1.5, Top::FreeSlip), 1.0, Forcing::PressureGradient(1.0));
            for _ in 0..4000 {
                flow.step(StepRule::Fixed(0.1 / 4000.0)).unwrap();
            }
            (flow.bulk_velocity() - bedload::flow::startup::startup_bulk_velocity(1.0, 1.0, 1.0, 0.1)).abs()
        })
        .collect();
    eprintln!("start-up errors {errors:?}");
    for e in errors.windows(2) {
        let order = (e[0] / e[1]).log2();
        assert!((1.8..2.2).contains(&order), "order {order}: {errors:?}");
    }
}

/// The Orr–Sommerfeld reference ω_i at Re = 7500, α = 1.
fn orszag_growth_rate() -> f64 {
    let text =
        std::fs::read_to_string("../shared/reference/orr_sommerfeld/plane_poiseuille_least_stable.csv").expect("shared reference data");
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>())
        .find(|row| row[0] == 7500.0 && row[1] == 1.0)
        .map(|row| row[4])
        .expect("a row for Re 7500")
}

/// The full nonlinear solver on plane Poiseuille flow (z ∈ [0, 2], U = 1 − (z − 1)², ν = 1/Re,
/// G = 2ν) with a TS-like wave of amplitude 1e-6: the fluctuation energy grows at 2 ω_i.
fn full_solver_growth_rate(nz: usize) -> f64 {
    let nu = 1.0 / 7500.0;
    let mut flow = ChannelFlow::new(geometry(4, 1, nz, TAU, 1.0, 2.0, 1.5, Top::NoSlip), nu, Forcing::PressureGradient(2.0 * nu));
    flow.set_laminar();
    let (mut u, v, mut w) = fields(
        &flow,
        |x, _, z| -4.0 * (z - 1.0) * (1.0 - (z - 1.0f64).powi(2)) * x.cos(),
        |x, _, z| (1.0 - (z - 1.0f64).powi(2)).powi(2) * x.sin(),
    );
    let base = flow.velocity();
    u.iter_mut().zip(&base.0).for_each(|(u, b)| *u = b + 1e-6 * *u);
    w.iter_mut().for_each(|w| *w *= 1e-6);
    flow.set_velocity(&u, &v, &w);
    let dt = 0.04;
    for _ in 0..5_000 {
        flow.step(StepRule::Fixed(dt)).unwrap();
    }
    let start = flow.kinetic_energy_parts().1;
    for _ in 0..2_500 {
        flow.step(StepRule::Fixed(dt)).unwrap();
    }
    (flow.kinetic_energy_parts().1 / start).ln() / (2.0 * 100.0)
}

/// Test 5 on the full solver: second-order convergence to the Orr–Sommerfeld rate, an error
/// bound on the finest grid and the Richardson extrapolation of the two finest at the rate.
/// Measured (Δt = 0.04; 0.02 and 0.01 change the rate on 128 cells by 2e-5 of it): 1.113e-3,
/// 1.941e-3, 2.160e-3 against 2.235e-3 on 64, 128, 256 cells (−50 %, −13.2 %, −3.4 %; orders
/// 1.93, 1.97); extrapolated 2.2327e-3 (−0.10 %). On 32 cells the wave still decays.
#[test]
fn full_solver_grows_the_tollmien_schlichting_wave() {
    let exact = orszag_growth_rate();
    let rates: Vec<f64> = [64, 128, 256].iter().map(|&n| full_solver_growth_rate(n)).collect();
    let errors: Vec<f64> = rates.iter().map(|r| (r - exact).abs()).collect();
    eprintln!("rates {rates:?} exact {exact} errors {errors:?}");
    for e in errors.windows(2) {
        let order = (e[0] / e[1]).log2();
        assert!((1.8..2.2).contains(&order), "order {order}; rates {rates:?}, exact {exact}");
    }
    assert!(errors[2] < 0.04 * exact, "256 cells: {} against {exact}", rates[2]);
    let extrapolated = (4.0 * rates[2] - rates[1]) / 3.0;
    assert!((extrapolated / exact - 1.0).abs() < 3e-3, "extrapolated {extrapolated} against {exact}");
}

/// A small perturbed closed channel at bulk Reynolds number U (2h)/ν = 3000, driven at U.
fn perturbed_channel() -> ChannelFlow {
    let (u_bulk, h) = (1.0, 2.0);
    let mut flow =
        ChannelFlow::new(geometry(16, 12, 24, 2.0 * PI, PI, h, 1.6, Top::NoSlip), u_bulk * h / 3000.0, Forcing::BulkVelocity(u_bulk));
    flow.set_laminar();
    flow.perturb(0.2, 7);
    flow
}

/// Test 6: the bulk-velocity forcing holds U to round-off while the perturbations evolve.
#[test]
fn bulk_velocity_forcing_holds_the_bulk_to_round_off() {
    let mut flow = perturbed_channel();
    let energy = flow.kinetic_energy_parts().1;
    for _ in 0..40 {
        flow.step(StepRule::Cfl { target: 1.0, max: 0.1 }).unwrap();
        assert!((flow.bulk_velocity() - 1.0).abs() < 1e-14, "bulk {}", flow.bulk_velocity());
    }
    assert!(flow.kinetic_energy_parts().1 != energy && flow.pressure_gradient > 0.0);
}

/// Test 7: identical bits for 1 and 2 threads.
#[test]
fn one_and_two_threads_give_identical_bits() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut flow = perturbed_channel();
            for _ in 0..10 {
                flow.step(StepRule::Cfl { target: 1.0, max: 0.1 }).unwrap();
            }
            flow.state_bits()
        })
    };
    assert!(run(1) == run(2));
}

/// Test 4 on the full solver: random divergent input, then a step: ∇·u at round-off.
#[test]
fn random_input_is_made_divergence_free() {
    let mut flow = ChannelFlow::new(geometry(12, 10, 16, 1.0, 0.7, 0.5, 1.3, Top::FreeSlip), 1e-3, Forcing::BulkVelocity(0.1));
    let mut rng = bedload::rng::SplitMix64::new(3);
    let (mut u, mut v, mut w) = flow.velocity();
    for x in u.iter_mut().chain(v.iter_mut()) {
        *x = 0.1 * rng.normal();
    }
    let plane = 12 * 10;
    let faces = w.len();
    for x in &mut w[plane..faces - plane] {
        *x = 0.1 * rng.normal();
    }
    flow.set_velocity(&u, &v, &w);
    flow.step(StepRule::Fixed(1e-3)).unwrap();
    // The largest wavenumber times the velocity scale: ∇·u of an unprojected field.
    let scale = 0.1 * TAU * 4.0 / 0.7;
    assert!(flow.max_divergence() < 1e-13 * scale, "max divergence {}", flow.max_divergence());
}

/// Test 8: a Δt above the stability limit is refused with the value that would work; the
/// adaptive rule keeps the CFL at its target and the run bounded; non-finite values stop
/// the run with the cell named.
#[test]
fn hard_cases_are_refused_or_stopped_with_a_diagnostic() {
    let mut flow = perturbed_channel();
    let e = flow.step(StepRule::Fixed(1.0)).unwrap_err().to_string();
    assert!(e.contains("flow step 0") && e.contains("exceeds the RK3 stability limit") && e.contains("would be stable"), "{e}");
    let suggested: f64 = e.split("a Δt below ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    flow.step(StepRule::Fixed(0.95 * suggested)).unwrap();

    let energy = flow.kinetic_energy();
    for _ in 0..60 {
        let dt = flow.step(StepRule::Cfl { target: 1.5, max: 1.0 }).unwrap();
        assert!(flow.advection_rate * dt <= 1.5 + 1e-12);
    }
    assert!(flow.kinetic_energy() < 1.5 * energy, "energy {} from {energy}", flow.kinetic_energy());

    let (mut u, v, w) = flow.velocity();
    let plane = 16 * 12;
    u[5 * plane + 3] = f64::NAN;
    flow.set_velocity(&u, &v, &w);
    let e = flow.step(StepRule::Fixed(1e-3)).unwrap_err().to_string();
    assert!(e.contains("non-finite velocity"), "{e}");
}
