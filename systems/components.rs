//! Per-entity data. Grains carry all of these but `Roughness`; fixed hemispheres carry
//! `Position`, `Radius` and `Roughness` only, so systems that move grains never see them.

use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::iter::Either;
use rayon::prelude::*;

/// Centre (m), wrapped into the periodic box in x and y.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Position(pub DVec3);

/// Translational velocity (m/s).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Velocity(pub DVec3);

/// Angular velocity (rad/s).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct AngularVelocity(pub DVec3);

/// Mass (kg) and moment of inertia about the centre (kg m²), I = (2/5) m R² for a sphere.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Mass {
    /// m (kg).
    pub mass: f64,
    /// I (kg m²).
    pub inertia: f64,
}

/// Radius (m).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Radius(pub f64);

/// Total force on a grain for the current step (N), summed by the force systems.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Force(pub DVec3);

/// Total torque on a grain (N m).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Torque(pub DVec3);

/// The grain's slot in the contiguous arrays that the kernels use; fixed for the run. Slots
/// follow the grains' places in space (see `setup::spatial_order`), for cache locality.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct GrainIndex(pub u32);

/// The grain's row in the scene's placement: its name in output files, in `Simulation::grains`
/// and in diagnostics.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct GrainId(pub u32);

/// Tag of a fixed roughness hemisphere of the bed, with its slot in the bed arrays.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Roughness(pub u32);

/// The fluid velocity at the grain centre (m/s), interpolated from the frozen flow before the
/// forces of each DEM step, and the position it was interpolated at; present on grains only
/// when the scene has a flow.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct FluidAtParticle {
    /// u_f at the grain centre (m/s).
    pub velocity: DVec3,
    /// Where it was interpolated (m).
    pub at: DVec3,
}

/// The impulse Σ F Δt_p of the hydrodynamic forces on the grain (drag, lift, added mass)
/// over the substeps of the current flow step (N s), kept for the feedback on the flow.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct HydrodynamicImpulse {
    /// Σ F Δt_p of the hydrodynamic forces in this flow step (N s).
    pub impulse: DVec3,
    /// Their F Δt_p in the grain's last evaluated substep (N s): what an idle sleeper, whose
    /// forces are not evaluated again, adds to `impulse` in each substep it is idle.
    pub last_step: DVec3,
}

/// The velocity gradient g[i][k] = ∂u_i/∂x_k and the fluid acceleration Du/Dt = ∂u/∂t + (u·∇)u
/// at the grain centre, where they were last computed (`at`). Only on grains of scenes whose
/// forces ask for them (lift, added mass).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct FluidDerivativesAtParticle {
    /// g[i][k] = ∂u_i/∂x_k (1/s).
    pub gradient: [[f64; 3]; 3],
    /// Du/Dt (m/s²).
    pub acceleration: DVec3,
    /// Where they were computed (m).
    pub at: DVec3,
}

/// Whether a grain is quiescent (scene `contact.quiescence`, README "Quiescent grains") and
/// how many steps in a row it has been still. Present on grains only when the scene asks for
/// quiescence.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Quiescent {
    /// Asleep: held still, its contacts with other sleeping grains not evaluated.
    pub asleep: bool,
    /// Consecutive steps with |v| and |ω| R below the rule's speed.
    pub still_steps: u64,
    /// Asleep through the last substep in which its forces were evaluated, so they were
    /// evaluated at rest (`hold_sleepers` sets it).
    pub settled: bool,
    /// Idle in this substep: settled, and nothing else that sets its forces has changed since
    /// they were last evaluated (no awake neighbour, the same frozen field, the same neighbour
    /// lists). Its forces and its sleep would come out as they are, bit for bit, so the
    /// per-grain systems pass it by (`gather_sleepers` sets it every substep). Neither flag is
    /// saved: a restored run evaluates every grain once, which sets them again.
    pub idle: bool,
}

/// Per row of a table, `flag` of its grain's `Quiescent` (`|q| q.idle`, `|q| q.asleep`);
/// false for every row of a scene without quiescence.
pub fn quiescent_rows(
    quiescent: Option<&[Quiescent]>,
    rows: usize,
    flag: fn(&Quiescent) -> bool,
) -> impl IndexedParallelIterator<Item = bool> + '_ {
    match quiescent {
        Some(q) => Either::Left(q.par_iter().map(flag)),
        None => Either::Right(rayon::iter::repeat_n(false, rows)),
    }
}
