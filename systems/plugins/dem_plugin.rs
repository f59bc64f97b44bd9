//! Grains and bed, contact, integration and the scene's forces: the DEM substep.

use super::{Assembly, Plugin};
use crate::neighbours::NeighbourLists;
use crate::setup::{initial_state, DemInitialState};
use crate::systems::components::*;
use crate::systems::forces::{definition, FluidNeeds, ForcePhase};
use crate::systems::resources::*;
use crate::systems::schedule::{ForceSlot, Phase, SolvedSlot};
use crate::systems::simulation::SetupError;
use crate::systems::{
    advance_clock::advance_clock, apply_contact_forces::apply_contact_forces, exchange_ghosts::exchange_ghosts,
    gather_grains::gather_grains, gather_sleepers::gather_sleepers, hold_sleepers::hold_sleepers,
    integrate_first_half::integrate_first_half, integrate_second_half::integrate_second_half, measure_series::measure_series,
    reset_forces::reset_forces, split_grains::split_grains, sync_split_grains::sync_split_grains, update_neighbours::update_neighbours,
};
use bevy_ecs::prelude::*;
use glam::DVec3;

/// Grains, bed, contact, integration and forces (scenes with grains).
pub struct DemPlugin;

impl Plugin for DemPlugin {
    fn build(&self, a: &mut Assembly) -> Result<(), SetupError> {
        let scene = a.scene;
        let DemInitialState { derived, bed, grains: initial, ids } = initial_state(scene, a.path, a.text)?;
        for force in &scene.forces {
            if definition(force).fluid != FluidNeeds::None && (scene.flow.is_none() || scene.fluid.is_none()) {
                return Err(a
                    .invalid("forces", format!("{force:?}"), "a fluid force needs a fluid and a flow (add `flow: Flow(...)`)".into())
                    .into());
            }
        }
        let n = initial.positions.len();
        let world = &mut a.world;
        for (i, ((&x, &v), &w)) in initial.positions.iter().zip(&initial.velocities).zip(&initial.angular_velocities).enumerate() {
            let mut grain = world.spawn((
                GrainIndex(i as u32),
                GrainId(ids[i]),
                Position(x),
                Velocity(v),
                AngularVelocity(w),
                Mass { mass: derived.mass, inertia: derived.inertia },
                Radius(derived.radius),
                Force::default(),
                Torque::default(),
            ));
            if scene.contact.quiescence.is_some() {
                grain.insert(Quiescent::default());
            }
        }
        for (k, (&c, &r)) in bed.centres.iter().zip(&bed.radii).enumerate() {
            world.spawn((Position(c), Radius(r), Roughness(k as u32)));
        }
        world.insert_resource(Clock { dem_step: derived.dem_step, time: 0.0, step: 0 });
        world.insert_resource(DemParameters {
            contact_kinds: derived.contact_kinds(bed.max_radius),
            periodic: derived.periodic,
            buoyant_gravity: derived.buoyant_gravity,
            max_overlap_fraction: scene.contact.max_overlap_fraction,
            predict_velocity: scene.contact.predict_velocity,
        });
        let lists = NeighbourLists::new(n, derived.radius, derived.radius, derived.skin(scene), &bed);
        world.insert_resource(ContactState {
            lists,
            terms: Default::default(),
            bed,
            positions: initial.positions.clone(),
            velocities: initial.velocities.clone(),
            angular_velocities: initial.angular_velocities.clone(),
            radii: vec![derived.radius; n],
            masses: vec![derived.mass; n],
            ids,
            forces: vec![DVec3::ZERO; n],
            torques: vec![DVec3::ZERO; n],
            stats: Default::default(),
            primed: false,
        });
        if let Some(q) = scene.contact.quiescence {
            world.insert_resource(QuiescenceState {
                rule: crate::quiescence::SleepRule {
                    speed: q.speed,
                    still_steps: (q.still_time / derived.dem_step).ceil().max(1.0) as u64,
                    force_band: q.force_band,
                },
                asleep: vec![false; n],
                disturbed: vec![false; n],
                may_sleep: vec![false; n],
                awake: Vec::new(),
                marking: Default::default(),
                marked: Vec::new(),
                fixed_forces: vec![DVec3::ZERO; n],
                fixed_torques: vec![DVec3::ZERO; n],
                evaluated_build: None,
                count: 0,
                full: true,
                kept_forces_current: false,
            });
            world.insert_resource(ActiveRows::default());
        }
        world.insert_resource(Health::default());
        world.insert_resource(StepDisplacement::default());
        let series_every =
            scene.output.series_interval.map(|t| (t / derived.dem_step).round() as u64).unwrap_or(derived.steps / 200).max(1);
        world.insert_resource(Series {
            every_steps: series_every,
            rows: Vec::new(),
            started: std::time::Instant::now(),
            energy: vec![0.0; n],
        });
        for force in &scene.forces {
            (definition(force).insert_resources)(force, world);
        }

        let s = &mut a.systems;
        s.add(Phase::IntegrateFirstHalf, |schedule| {
            schedule.add_systems(integrate_first_half.in_set(Phase::IntegrateFirstHalf));
        });
        s.add(Phase::Neighbours, |schedule| {
            schedule.add_systems((gather_grains, exchange_ghosts, update_neighbours, split_grains).chain().in_set(Phase::Neighbours));
        });
        let slotted: Vec<_> = scene.forces.iter().map(definition).filter(|d| d.phase == ForcePhase::Slot).collect();
        s.add(Phase::ParticleForces, move |schedule| {
            schedule.add_systems(reset_forces.in_set(Phase::ParticleForces).before(ForceSlot(0)));
            for (k, force) in slotted.iter().enumerate() {
                schedule.configure_sets(ForceSlot(k).in_set(Phase::ParticleForces));
                if k > 0 {
                    schedule.configure_sets(ForceSlot(k).after(ForceSlot(k - 1)));
                }
                schedule.add_systems((force.system)().in_set(ForceSlot(k)));
            }
        });
        s.add(Phase::Contact, |schedule| {
            schedule.add_systems(apply_contact_forces.in_set(Phase::Contact));
        });
        let solved: Vec<_> = scene.forces.iter().map(definition).filter(|d| d.phase == ForcePhase::Solved).collect();
        s.add(Phase::SolvedForces, move |schedule| {
            for (k, force) in solved.iter().enumerate() {
                schedule.configure_sets(SolvedSlot(k).in_set(Phase::SolvedForces));
                if k > 0 {
                    schedule.configure_sets(SolvedSlot(k).after(SolvedSlot(k - 1)));
                }
                schedule.add_systems((force.system)().in_set(SolvedSlot(k)));
            }
        });
        if scene.contact.quiescence.is_some() {
            s.add(Phase::Neighbours, |schedule| {
                schedule.add_systems(gather_sleepers.in_set(Phase::Neighbours).after(split_grains));
            });
            s.add(Phase::Quiescence, |schedule| {
                schedule.add_systems(hold_sleepers.in_set(Phase::Quiescence));
            });
        }
        s.add(Phase::IntegrateSecondHalf, |schedule| {
            schedule.add_systems((integrate_second_half, advance_clock).chain().in_set(Phase::IntegrateSecondHalf));
        });
        s.add(Phase::Record, |schedule| {
            schedule.add_systems((sync_split_grains, measure_series).chain().in_set(Phase::Record));
        });

        let saved = &mut a.saved;
        saved.resource::<Clock>("clock");
        saved.grain_component::<Position>();
        saved.grain_component::<Velocity>();
        saved.grain_component::<AngularVelocity>();
        saved.grain_component::<Force>();
        saved.grain_component::<Torque>();
        saved.resource::<ContactState>("contact");
        saved.resource::<StepDisplacement>("contact.step_displacement");
        saved.resource::<Series>("series");
        if scene.contact.quiescence.is_some() {
            save_sleepers(saved);
        }
        a.derived = Some(derived);
        Ok(())
    }
}

/// What a restart with sleeping grains needs to give the same bits: each grain's `Quiescent`,
/// the kept fixed-contact sums, and the kept pair terms (a sleeping pair's force is its term).
fn save_sleepers(saved: &mut crate::systems::saved_state::SavedState) {
    saved.custom(
        |world, c| {
            let n = world.resource::<ContactState>().positions.len();
            let (mut asleep, mut still) = (vec![0u64; n], vec![0u64; n]);
            for (slot, q) in world.query::<(&GrainIndex, &Quiescent)>().iter(world) {
                (asleep[slot.0 as usize], still[slot.0 as usize]) = (q.asleep as u64, q.still_steps);
            }
            c.put_integers("quiescence.asleep", asleep);
            c.put_integers("quiescence.still_steps", still);
            let q = world.resource::<QuiescenceState>();
            c.put_vectors("quiescence.fixed_forces", &q.fixed_forces);
            c.put_vectors("quiescence.fixed_torques", &q.fixed_torques);
            // A sleeper with no awake neighbour keeps last step's contact force and torque.
            let contact = world.resource::<ContactState>();
            c.put_vectors("quiescence.contact_forces", &contact.forces);
            c.put_vectors("quiescence.contact_torques", &contact.torques);
            c.put_integers("quiescence.evaluated_build", q.evaluated_build);
            let terms = &contact.terms.pairs;
            let (force, arm): (Vec<DVec3>, Vec<DVec3>) = terms.iter().map(|t| (t.force, t.arm)).unzip();
            c.put_vectors("quiescence.term_force", &force);
            c.put_vectors("quiescence.term_arm", &arm);
            c.put_floats("quiescence.term_half_overlap", terms.iter().map(|t| t.half_overlap));
        },
        |world, c| {
            let n = world.resource::<ContactState>().positions.len();
            let asleep = c.integers("quiescence.asleep")?.to_vec();
            let still = c.integers("quiescence.still_steps")?.to_vec();
            if asleep.len() != n || still.len() != n {
                return Err(crate::checkpoint::CheckpointError::Entry {
                    name: "quiescence".into(),
                    message: format!("{} grains, the scene has {n}", asleep.len()),
                });
            }
            for (slot, mut q) in world.query::<(&GrainIndex, &mut Quiescent)>().iter_mut(world) {
                (q.asleep, q.still_steps) = (asleep[slot.0 as usize] == 1, still[slot.0 as usize]);
            }
            let mut q = world.resource_mut::<QuiescenceState>();
            c.vectors_into("quiescence.fixed_forces", &mut q.fixed_forces)?;
            c.vectors_into("quiescence.fixed_torques", &mut q.fixed_torques)?;
            q.evaluated_build = c.integers("quiescence.evaluated_build")?.first().copied();
            let force = c.vectors("quiescence.term_force", None)?;
            let arm = c.vectors("quiescence.term_arm", Some(force.len()))?;
            let half = c.floats_of("quiescence.term_half_overlap", force.len())?.to_vec();
            let mut contact = world.resource_mut::<ContactState>();
            c.vectors_into("quiescence.contact_forces", &mut contact.forces)?;
            c.vectors_into("quiescence.contact_torques", &mut contact.torques)?;
            let terms = &mut contact.terms.pairs;
            *terms = force
                .iter()
                .zip(&arm)
                .zip(&half)
                .map(|((&force, &arm), &half_overlap)| crate::contact_forces::SlotTerm { force, arm, half_overlap })
                .collect();
            Ok(())
        },
    );
}
