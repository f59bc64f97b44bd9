//! The flow of a scene in its initial state: the solver on the scene's grid, laminar (and
//! perturbed) or from an earlier run's last field, and its step rule.

use crate::flow::grid::Top;
use crate::flow::output::read_last_field;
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
            FlowInitial::File { path: file } => {
                let resolved = Scene::resolve(path, file);
                let (nx, ny, nz, u, v, w) =
                    read_last_field(&resolved).map_err(|e| invalid("flow.initial", format!("File(path: {file:?})"), e))?;
                let g = spec.grid;
                if (nx, ny, nz) != (g.nx, g.ny, g.nz) {
                    return Err(invalid(
                        "flow.initial",
                        format!("a {nx} x {ny} x {nz} field in {}", resolved.display()),
                        format!("the field must be on the scene's grid {} x {} x {}", g.nx, g.ny, g.nz),
                    ));
                }
                solver.set_velocity(&u, &v, &w);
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
