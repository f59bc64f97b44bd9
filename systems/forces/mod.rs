//! The force registry: what each scene force is, and which system applies it.
//!
//! A force declares its phase (a slot in `ParticleForces`, or `SolvedForces` after the
//! contacts), what it needs from the fluid, whether its reaction goes back to the flow, and how
//! it builds its system and resources. Every force adds into `Force`; to keep the sum
//! independent of scheduling, the slotted forces run one after another in scene order.
//!
//! To add a force: write `systems/forces/<name>.rs` with its system and a `DEFINITION`, add a
//! variant to `ForceSpec` in `src/scene.rs`, add its line to `REGISTRY` below, and add a test
//! with an analytic answer; `tests/forces.rs` runs the registry-wide checks (momentum,
//! determinism across threads, checkpoint round trip) on every line of `REGISTRY`.

pub mod apply_added_mass;
pub mod apply_body_acceleration;
pub mod apply_drag;
pub mod apply_gravity;
pub mod apply_lift;

use super::components::{quiescent_rows, Force, HydrodynamicImpulse, Mass, Quiescent};
use super::resources::ActiveRows;
use crate::scene::ForceSpec;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleConfigs;
use bevy_ecs::system::ScheduleSystem;
use glam::DVec3;
use rayon::prelude::*;

/// Where a force runs in the DEM substep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForcePhase {
    /// Its own slot in `ParticleForces`, in scene order.
    Slot,
    /// In `SolvedForces`, after the contacts: it needs every other force on the grain.
    Solved,
}

/// What the fluid must provide at the grain for a force.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FluidNeeds {
    /// Nothing: the force does not involve the fluid.
    None,
    /// The fluid velocity (`FluidAtParticle`).
    Velocity,
    /// The velocity and its derivatives: gradient (hence vorticity) and Du/Dt
    /// (`FluidDerivativesAtParticle`).
    Derivatives,
}

/// One entry of the registry.
#[derive(Clone, Copy)]
pub struct ForceDefinition {
    /// Where it runs in the substep.
    pub phase: ForcePhase,
    /// What it needs from the fluid.
    pub fluid: FluidNeeds,
    /// Its reaction goes back to the flow (two-way coupling, PAPER.md Eq. 3).
    pub reacts_on_flow: bool,
    /// The system that applies it.
    pub system: fn() -> ScheduleConfigs<ScheduleSystem>,
    /// The resources it reads, from its scene entry.
    pub insert_resources: fn(&ForceSpec, &mut World),
}

/// For forces that read no resource of their own.
pub fn no_resources(_: &ForceSpec, _: &mut World) {}

/// The registry: one line per force, with an example of its scene entry (the registry-wide
/// tests in `tests/forces.rs` run over these).
pub const REGISTRY: [(ForceSpec, ForceDefinition); 5] = [
    (ForceSpec::Gravity, apply_gravity::DEFINITION),
    (ForceSpec::BodyAcceleration((0.5, -0.25, 0.0)), apply_body_acceleration::DEFINITION),
    (ForceSpec::Drag, apply_drag::DEFINITION),
    (ForceSpec::Lift, apply_lift::DEFINITION),
    (ForceSpec::AddedMass, apply_added_mass::DEFINITION),
];

/// The registry's entry for a scene force.
pub fn definition(force: &ForceSpec) -> ForceDefinition {
    let kind = std::mem::discriminant(force);
    REGISTRY
        .iter()
        .find(|(f, _)| std::mem::discriminant(f) == kind)
        .map(|(_, d)| *d)
        .expect("every ForceSpec variant has a line in REGISTRY")
}

/// The loop of the forces proportional to the mass (gravity, a body acceleration): m a added to
/// every grain that is not idle, only to the active rows when there are few (`ActiveRows`).
pub fn add_mass_times(forces: &mut [Force], masses: &[Mass], quiescent: Option<&[Quiescent]>, active: &Option<Res<ActiveRows>>, a: DVec3) {
    if let Some(rows) = ActiveRows::of(active, masses.len()) {
        rows.iter().for_each(|&p| forces[p as usize].0 += masses[p as usize].mass * a);
        return;
    }
    let idle = quiescent_rows(quiescent, masses.len(), |q| q.idle);
    forces.par_iter_mut().zip(masses.par_iter().zip(idle)).with_min_len(1024).for_each(|(f, (m, idle))| {
        if !idle {
            f.0 += m.mass * a;
        }
    });
}

/// The loop every hydrodynamic force shares: for each grain (row k of its table), the force
/// `of(k, its kept state, the force on it so far)` is added to its `Force`, and its impulse
/// over the DEM step to its `HydrodynamicImpulse`, which `Deposit` hands to the flow. `kept` is
/// what the force keeps per grain between substeps (drag's memo), one per row, or `()`s. Only
/// the active rows are visited when there are few (`ActiveRows`); an idle sleeper is passed by
/// (`hold_sleepers` adds its impulse).
pub fn add_hydrodynamic<S: Send>(
    forces: &mut [Force],
    impulses: &mut [HydrodynamicImpulse],
    kept: &mut [S],
    active: &Option<Res<ActiveRows>>,
    quiescent: Option<&[Quiescent]>,
    dt: f64,
    of: impl Fn(usize, &mut S, DVec3) -> DVec3 + Sync + Send,
) {
    // Only an idle grain reads its last substep's impulse.
    let keep_last_step = quiescent.is_some();
    let add = |k: usize, force: &mut Force, hydro: &mut HydrodynamicImpulse, kept: &mut S| {
        let f = of(k, kept, force.0);
        let impulse = f * dt;
        hydro.impulse += impulse;
        if keep_last_step {
            hydro.last_step += impulse;
        }
        force.0 += f;
    };
    if let Some(rows) = ActiveRows::of(active, forces.len()) {
        for &k in rows {
            let k = k as usize;
            add(k, &mut forces[k], &mut impulses[k], &mut kept[k]);
        }
        return;
    }
    let idle = quiescent_rows(quiescent, forces.len(), |q| q.idle);
    forces.par_iter_mut().zip(impulses.par_iter_mut()).zip(kept.par_iter_mut().zip(idle)).enumerate().with_min_len(512).for_each(
        |(k, ((force, hydro), (kept, idle)))| {
            if !idle {
                add(k, force, hydro, kept);
            }
        },
    );
}
