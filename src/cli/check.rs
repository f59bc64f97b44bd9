//! `bedload check`: validate a scene and print the numbers that follow from it.

use bedload::dimensionless::{froude, particle_reynolds, reynolds, shields, stokes};
use bedload::scene::Scene;
use bedload::setup::checks::{available_memory, missing_inputs, needs_lines, without_missing_inputs, MemoryEstimate};
use bedload::setup::slab_solid_fraction;
use bedload::systems::simulation::Simulation;
use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

/// Everything about the scene that can be checked now. An input run file that does not exist
/// yet (a poured bed, a developed flow) is not an error here: the scene is checked with a
/// stand-in (no grains, a laminar flow) and a `needs:` line names the file and the scene that
/// writes it; `run` refuses the scene until it exists.
pub fn check(scene_path: &Path) -> ExitCode {
    let (scene, text) = match Scene::from_file(scene_path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let missing = missing_inputs(&scene, scene_path);
    let mut sim = match Simulation::new(without_missing_inputs(&scene, &missing), text, scene_path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let needs = needs_lines(&missing, scene_path);
    let Some(d) = sim.derived.clone() else {
        return check_flow(&mut sim, scene_path, &needs);
    };
    let forcing = scene.flow.as_ref().map(|f| f.forcing);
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
    let grains_missing = missing.iter().any(|(field, _)| *field == "grains.placement");
    let count = if grains_missing { "none yet (see needs:)".to_string() } else { n.to_string() };
    let _ = writeln!(
        out,
        "grains           {count} (d = {:.3e} m, ρ_s = {} kg/m³, m = {:.4e} kg)",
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
    let heights: Vec<f64> = grains.positions.iter().map(|p| p.z).collect();
    let bed_surface = bedload::analysis::bed::bed_surface(&heights, d.radius, area);
    if let Some(surface) = bed_surface {
        // The bulk of the bed: from the hemispheres' top to a diameter below the surface.
        let bulk = (surface - 2.0 * d.radius > bed_top)
            .then(|| slab_solid_fraction(&grains.positions, d.radius, bed_top, surface - 2.0 * d.radius, area));
        let _ = writeln!(
            out,
            "bed surface      z_b = {surface:.4e} m = {:.2} d (half the largest one-diameter solid fraction; analysis::bed){}",
            surface / (2.0 * d.radius),
            bulk.map(|f| format!("; solid fraction {f:.3} from the hemispheres' top to z_b − d")).unwrap_or_default()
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
    if let Some(u) = scene.time.until_stationary {
        let _ = writeln!(
            out,
            "ends             once stationary over {} s (the rule of `analyze online`, judged every {} s), at the latest at {} s",
            u.span, u.every, scene.time.duration
        );
    }
    if let Some(w) = d.accuracy_warning() {
        let _ = writeln!(out, "{w}");
    }
    let flow_missing = missing.iter().any(|(field, _)| *field == "flow.initial");
    if let (Some(flow), Some(fluid)) = (sim.world.get_resource::<bedload::systems::resources::FlowField>(), scene.fluid) {
        // PAPER.md Table 1 and Eqs. 6–7, with u* from the wall stress of the initial field.
        let solver = &flow.solver;
        let (u, h, nu, d_p) = (solver.bulk_velocity(), solver.geometry.height, fluid.kinematic_viscosity, scene.grains_spec().diameter);
        let g = (scene.gravity.0.powi(2) + scene.gravity.1.powi(2) + scene.gravity.2.powi(2)).sqrt();
        let (u_star, _) = solver.friction();
        let rho_s = scene.grains_spec().density;
        let theta = |u_star: f64| shields(u_star, fluid.density, rho_s, g, d_p);
        let g_ = solver.geometry;
        let _ = writeln!(
            out,
            "flow             {} × {} × {} grid, {:?} top, {:?}, coupling {:?}",
            g_.nx,
            g_.ny,
            g_.nz,
            g_.top,
            forcing.expect("a flow"),
            scene.flow.as_ref().map(|f| f.coupling).unwrap_or_default()
        );
        if flow_missing {
            let _ = writeln!(out, "Re, Fr, St, u*   unknown until the initial field exists (see needs:)");
        } else {
            let _ = writeln!(out, "Re = U z_L/ν     {:.1} (U = {u:.4e} m/s, the bulk velocity of the initial field)", reynolds(u, h, nu));
            let _ = writeln!(out, "Fr = U/√(g z_L)  {:.3}", froude(u, g, h));
            let _ = writeln!(out, "St (Eq. 7)       {:.3}", stokes(rho_s, d_p, u, fluid.density, nu, h));
            let _ = writeln!(
                out,
                "u*, θ, Re_p*     {u_star:.4e} m/s, θ = {:.4}, Re_p* = {:.2} (from the wall stress of the initial field)",
                theta(u_star),
                particle_reynolds(u_star, d_p, nu)
            );
        }
        // A fixed gradient sets the mean stress at every height: τ(z)/ρ_f = G (h − z) once U
        // stops drifting (the column's momentum), so the bed's u* follows from G alone.
        if let Some(bedload::scene::FlowForcing::PressureGradient(gradient)) = forcing {
            let (z_b, at) = match bed_surface {
                Some(z) => (z, format!("G (h − z_b) at the bed surface z_b = {z:.4e} m")),
                None => (0.0, "G h at the wall, with no grains yet".to_string()),
            };
            let u_star = (gradient * (h - z_b)).sqrt();
            let _ = writeln!(
                out,
                "θ of the drive   {:.4} (u* = {u_star:.4e} m/s, Re_p* = {:.2}: u*² = {at}, once U stops drifting; Eq. 6)",
                theta(u_star),
                particle_reynolds(u_star, d_p, nu)
            );
        }
        // Eq. 6 with the u* that PAPER.md reports over its grain bed (Table 1).
        let _ = writeln!(
            out,
            "θ at laden u*    {:.3}–{:.3} for u* = 0.0081–0.0089 m/s (PAPER.md's range over the grain bed; Eq. 6)",
            theta(0.0081),
            theta(0.0089)
        );
    }
    let work = n as f64 * d.steps as f64;
    let flow = flow_cost(&mut sim);
    if grains_missing {
        let _ = writeln!(out, "run time         unknown until the grains' input exists (see needs:)");
    } else {
        let rate = if flow.is_some() { COUPLED_THROUGHPUT } else { NOMINAL_THROUGHPUT };
        let grains = work / rate;
        let (flow_seconds, flow_text) = flow.map(|(s, t)| (s, format!(" + flow {t}"))).unwrap_or_default();
        let _ = writeln!(
            out,
            "run time         {} on one core: grains {:.3e} grain-steps at {:.1e}/s{flow_text} (rates from `bedload bench`; 2 threads take about 0.55 of it)",
            duration_text(grains + flow_seconds),
            work,
            rate,
        );
    }
    let _ = writeln!(out, "{}", memory_line(&scene));
    out += &needs;
    // A closed pipe (`bedload check scene | head`) is not an error worth a panic.
    let _ = std::io::Write::write_all(&mut std::io::stdout(), out.as_bytes());
    ExitCode::SUCCESS
}

/// Grain-steps per second on one core, a round figure from `bedload bench` on the settled
/// beds and pours (6.6e6 on the paper's bed, 6.2e6 pouring pile_settle), for estimates only.
const NOMINAL_THROUGHPUT: f64 = 6.5e6;

/// The same in a coupled run, where each substep also interpolates the field and computes the
/// drag (reduced case 1 at the fast step: 2.9e8 grain-steps and 75 flow steps in 67.8 s).
const COUPLED_THROUGHPUT: f64 = 4.3e6;

/// Seconds per grid point and flow step on one core (`bedload bench --flow 128x256x128`:
/// 785 ms per RK3 step), for estimates only.
const FLOW_POINT_STEP_SECONDS: f64 = 1.9e-7;

/// The flow's share of a run: (seconds, how it was reckoned), at the step the initial field
/// allows; a flow that develops changes its rate (a laminar start, with its faster lid, needs
/// smaller steps than the turbulence it becomes: paper_reduced_flow took 9,017 steps, not 14,766).
fn flow_cost(sim: &mut Simulation) -> Option<(f64, String)> {
    let spec = sim.scene.flow.clone()?;
    let duration = sim.scene.time.duration;
    let rate = sim.world.get_resource_mut::<bedload::systems::resources::FlowField>()?.solver.advection_rate_now();
    let dt = match spec.step {
        bedload::scene::FlowStep::Fixed(dt) => dt,
        bedload::scene::FlowStep::Cfl { cfl, max } => {
            if rate > 0.0 {
                (cfl / rate).min(max)
            } else {
                max
            }
        }
    };
    let steps = (duration / dt).ceil();
    let points = (spec.grid.nx * spec.grid.ny * spec.grid.nz) as f64;
    let seconds = steps * points * FLOW_POINT_STEP_SECONDS;
    Some((seconds, format!("{steps:.0} steps of {dt:.3e} s on {points:.0} points at {FLOW_POINT_STEP_SECONDS:.1e} s per point-step")))
}

/// Seconds as a person reads them: about 40 s, 12 min, 3.5 h, 27 days.
pub fn duration_text(seconds: f64) -> String {
    match seconds {
        s if s < 1.0 => "under 1 s".into(),
        s if s < 90.0 => format!("about {s:.0} s"),
        s if s < 5400.0 => format!("about {:.0} min", s / 60.0),
        s if s < 172_800.0 => format!("about {:.1} h", s / 3600.0),
        s => format!("about {:.0} days", s / 86_400.0),
    }
}

fn check_flow(sim: &mut Simulation, scene_path: &Path, needs: &str) -> ExitCode {
    let flow = flow_cost(sim);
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
    if let Some((seconds, how)) = flow {
        let _ = writeln!(
            out,
            "run time         {} on one core: {how} (`bedload bench --flow`; 2 threads take about 0.55 of it)",
            duration_text(seconds)
        );
    }
    let _ = writeln!(out, "{}", memory_line(&sim.scene));
    out += needs;
    let _ = std::io::Write::write_all(&mut std::io::stdout(), out.as_bytes());
    ExitCode::SUCCESS
}

/// The run's estimated memory against what the machine has available.
fn memory_line(scene: &Scene) -> String {
    let needed = MemoryEstimate::of(scene).bytes() / 1e6;
    match available_memory() {
        Some(available) => format!("memory           about {needed:.0} MB estimated ({:.1} GB available)", available / 1e9),
        None => format!("memory           about {needed:.0} MB estimated"),
    }
}
