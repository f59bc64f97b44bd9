//! The flow of a scene in its initial state: the solver on the scene's grid, laminar (and
//! perturbed) or from an earlier run's last field, and its step rule.

use crate::flow::grid::Top;
use crate::flow::output::{read_field_box, read_last_field};
use crate::flow::solver::{ChannelFlow, ChannelGeometry, Forcing, StepRule, CFL_LIMIT};
use crate::scene::{FlowForcing, FlowInitial, FlowSpec, FlowStep, FlowTop, Scene, SceneError};
use std::path::Path;

/// The solver of a scene's flow in its initial state, and its step rule; a fixed step above
/// the RK3 limit for the initial field is refused with the step that would work.
pub fn initial_flow(
    scene: &Scene,
    spec: &FlowSpec,
    viscosity: f64,
    path: &Path,
    text: &str,
    pool: &rayon::ThreadPool,
) -> Result<(ChannelFlow, StepRule), SceneError> {
    let invalid = |field: &str, value: String, allowed: String| SceneError::invalid(path, text, field, value, allowed);
    let mut solver = pool.install(|| -> Result<ChannelFlow, SceneError> {
        let mut solver = ChannelFlow::new(geometry(scene, spec), viscosity, forcing(spec));
        match &spec.initial {
            FlowInitial::Laminar { perturbation } => {
                solver.set_laminar();
                if *perturbation > 0.0 {
                    solver.perturb(*perturbation, scene.seed);
                }
            }
            FlowInitial::File { path: file, tiles } => {
                let resolved = Scene::resolve(path, file);
                let unreadable = |e: String| invalid("flow.initial", format!("File(path: {file:?})"), e);
                let (nx, ny, nz, u, v, w) = read_last_field(&resolved).map_err(unreadable)?;
                let (lx, ly, height) = read_field_box(&resolved).map_err(unreadable)?;
                let (g, d, (a, b)) = (spec.grid, &scene.domain, *tiles);
                if a == 0 || b == 0 {
                    return Err(invalid("flow.initial.tiles", format!("({a}, {b})"), "at least one copy each way, e.g. (1, 1)".into()));
                }
                if (nx * a, ny * b, nz) != (g.nx, g.ny, g.nz) {
                    return Err(invalid(
                        "flow.initial",
                        format!("a {nx} x {ny} x {nz} field in {}, tiles ({a}, {b})", resolved.display()),
                        format!(
                            "the tiled field must be on the scene's grid {} x {} x {}: grid {} x {} x {nz}",
                            g.nx,
                            g.ny,
                            g.nz,
                            nx * a,
                            ny * b
                        ),
                    ));
                }
                let same = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs();
                if !(same(lx * a as f64, d.lx) && same(ly * b as f64, d.ly) && same(height, d.lz)) {
                    return Err(invalid(
                        "flow.initial",
                        format!("a field of a {lx} x {ly} x {height} m box in {}, tiles ({a}, {b})", resolved.display()),
                        format!(
                            "the tiled box must be the scene's domain {} x {} x {} m: domain(lx: {}, ly: {}, lz: {height})",
                            d.lx,
                            d.ly,
                            d.lz,
                            lx * a as f64,
                            ly * b as f64
                        ),
                    ));
                }
                let tile = |field: &[f64]| tiled(field, (nx, ny), (a, b));
                solver.set_velocity(&tile(&u), &tile(&v), &tile(&w));
            }
        }
        Ok(solver)
    })?;
    let rate = pool.install(|| solver.advection_rate_now());
    let rule = match spec.step {
        FlowStep::Fixed(dt) => {
            if rate * dt > CFL_LIMIT {
                return Err(invalid(
                    "flow.step",
                    format!("Fixed({dt:e})"),
                    format!(
                        "the initial field's advection rate {rate:.4e} 1/s makes the CFL {:.3}, above the RK3 limit √3: use Fixed(dt) with dt ≤ {:.4e} s (CFL 1 at {:.4e} s) or Cfl(cfl: 1.0, max: ...)",
                        rate * dt,
                        CFL_LIMIT / rate,
                        1.0 / rate
                    ),
                ));
            }
            StepRule::Fixed(dt)
        }
        FlowStep::Cfl { cfl, max } => StepRule::Cfl { target: cfl, max },
    };
    Ok((solver, rule))
}

/// A field stored [plane][y][x] on nx × ny planes, repeated a times along x and b along y.
pub fn tiled(field: &[f64], (nx, ny): (usize, usize), (a, b): (usize, usize)) -> Vec<f64> {
    if (a, b) == (1, 1) {
        return field.to_vec();
    }
    let mut out = Vec::with_capacity(field.len() * a * b);
    for plane in field.chunks_exact(nx * ny) {
        for _ in 0..b {
            for row in plane.chunks_exact(nx) {
                for _ in 0..a {
                    out.extend_from_slice(row);
                }
            }
        }
    }
    out
}

fn geometry(scene: &Scene, spec: &FlowSpec) -> ChannelGeometry {
    ChannelGeometry {
        nx: spec.grid.nx,
        ny: spec.grid.ny,
        nz: spec.grid.nz,
        lx: scene.domain.lx,
        ly: scene.domain.ly,
        height: scene.domain.lz,
        stretching: spec.stretching,
        top: match spec.top {
            FlowTop::FreeSlip => Top::FreeSlip,
            FlowTop::NoSlip => Top::NoSlip,
        },
    }
}

fn forcing(spec: &FlowSpec) -> Forcing {
    match spec.forcing {
        FlowForcing::BulkVelocity(u) => Forcing::BulkVelocity(u),
        FlowForcing::PressureGradient(g) => Forcing::PressureGradient(g),
    }
}
