//! Sum the contact forces on every grain: grain–grain, grain–bed hemisphere, grain–wall
//! (z = 0) and grain–lid (z = z_L). Pass 1 runs over blocks of rows in parallel: each grain
//! evaluates its own row of pairs (each pair once, in the row of its lower slot), its
//! hemispheres and the walls, sums them, and leaves in each pair's slot what the partner
//! needs. Pass 2 lets every grain add the reactions of the pairs where it is the second
//! grain, through the reverse index: their sum in slot order, added to the sum of its own
//! contacts. No grain writes another's force, so the sums have the same bits for any number
//! of threads. When every row is evaluated, pass 2 is fused into pass 1: in one block of rows
//! per thread, run in order, each pair's reaction is added into its partner's sum of reactions
//! as it is evaluated (all of a grain's partners come before it in a half list), after the
//! reactions from earlier blocks' rows were gathered: the same sums without writing the slots
//! or reading them back. One grain species per scene:
//! every pair of a kind shares its coefficients. The grain pairs of a group of rows, and their
//! grains' hemispheres, are evaluated together in SIMD lanes (`lanes_rows`, `contact_lanes`),
//! with the same bits. With quiescent grains (`Sleepers`) the contacts among sleepers keep
//! their last forces and a sleeper with no awake neighbour is skipped.

use crate::contact::{contact_point_velocity, hertz_mindlin, ContactGeometry, PairCoefficients};
use crate::contact_lanes::{PairLanes, CAPACITY};
use crate::neighbours::{BedGeometry, NeighbourLists, PeriodicBox, Rows};
use glam::DVec3;
use rayon::prelude::*;

/// Grain state gathered into contiguous arrays, indexed by grain.
pub struct GrainArrays<'a> {
    /// Centres (m).
    pub positions: &'a [DVec3],
    /// Velocities (m/s).
    pub velocities: &'a [DVec3],
    /// Angular velocities (rad/s).
    pub angular_velocities: &'a [DVec3],
    /// Radii (m).
    pub radii: &'a [f64],
}

/// Quiescent grains for the contact pass (README, "Quiescent grains"): a pair of sleeping
/// grains is not evaluated, and its force is the one left in its slot when it last was; a
/// sleeping grain's contacts with the bed, the wall and the lid are its `fixed_forces` and
/// `fixed_torques` as last evaluated. With `full`, every contact is evaluated (after a list
/// rebuild, whose slots hold no kept forces).
pub struct Sleepers<'a> {
    /// Asleep, by grain.
    pub asleep: &'a [bool],
    /// Asleep with an awake grain among its neighbours, by grain (`mark_disturbed`). A sleeper
    /// with none is skipped whole: nothing around it moved, so its force and torque are the
    /// ones `forces` and `torques` already hold.
    pub disturbed: &'a [bool],
    /// Asleep, or able to fall asleep before the next pass, by grain. A pass that hands each
    /// reaction straight to its partner (`Partners::Scatter`) writes the slot terms of these
    /// grains' pairs alone: only a pair of two of them can be a pair of sleepers next pass,
    /// whose kept term is read. (Any other term a later pass reads, it writes first.)
    pub may_sleep: &'a [bool],
    /// Fixed-contact force of each grain (N), written where evaluated, read where asleep.
    pub fixed_forces: &'a mut [DVec3],
    /// Fixed-contact torque of each grain (N m), likewise.
    pub fixed_torques: &'a mut [DVec3],
    /// Evaluate every contact this time.
    pub full: bool,
    /// When not `full`: the grains that are not skipped (awake, or asleep and disturbed),
    /// ascending, if they are few enough to be visited one by one rather than in a full pass.
    pub listed: Option<&'a [u32]>,
}

/// The grains of this rank when a run is split over ranks (`grain_split`): the pass evaluates
/// the rows of `evaluated` (the owned grains and their ghosts), a ghost's row only against owned
/// partners and without its bed, wall or lid, and sums forces for the owned grains alone; the
/// statistics count the owned rows' contacts.
pub struct OwnedRows<'a> {
    /// Owned and ghost slots, ascending.
    pub evaluated: &'a [u32],
    /// Owned here, by slot.
    pub owned: &'a [bool],
    /// Owned slots, ascending.
    pub owned_slots: &'a [u32],
}

/// The coefficients of the three kinds of contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinds {
    /// Between two grains.
    pub grain_grain: PairCoefficients,
    /// Between a grain and a bed hemisphere.
    pub grain_bed: PairCoefficients,
    /// Between a grain and the wall or the lid.
    pub grain_wall: PairCoefficients,
}

/// What pass 1 leaves in each grain–grain slot for the partner (resized with the lists; no
/// allocation per step): the force on the row's grain (the partner gets its negative), the arm
/// n × F_t and δ_n/2, from which each side's torque −(R − δ_n/2) n × F_t follows.
/// One slot's terms together, so that the partner reads one cache line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlotTerm {
    /// Force on the row's grain (N).
    pub force: DVec3,
    /// n × F_t.
    pub arm: DVec3,
    /// δ_n / 2 (m).
    pub half_overlap: f64,
}

#[derive(Clone, Debug, Default)]
/// Every grain–grain slot's terms of the current step.
pub struct SlotTerms {
    /// One per slot of the half grain list. A pass that adds each reaction as it is evaluated
    /// (`Partners::Scatter`) leaves them unwritten without quiescence, and with it writes only
    /// the terms a later pass may keep (`Sleepers::may_sleep`): pass 2, the passes that keep
    /// sleepers' terms and ranks read them.
    pub pairs: Vec<SlotTerm>,
    /// The sum of the reactions on each grain (force, torque) while a pass that evaluates every
    /// row adds them up (`Partners::Scatter`); all zero between passes.
    reactions: Vec<(DVec3, DVec3)>,
    /// The grains, ascending, with pairs in the rows of earlier blocks, each with its block's
    /// first slot (`reactions_from_before`), for the lists' generation, thread count and grain
    /// count of `earlier_key`: found once per change of the lists, since most grains have none,
    /// and looking at each every step cost more than their pairs.
    earlier: Vec<(u32, u32)>,
    earlier_key: Option<(u64, usize, usize)>,
    /// Far enough from the periodic sides that no pair of its rows needs an image until the
    /// lists change, by grain (`far_from_the_sides`), for the lists' generation in `interior_key`.
    interior: Vec<bool>,
    interior_key: Option<u64>,
}

/// What the contact pass saw, for the time series and the run checks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactStats {
    /// Touching pairs; a grain–grain pair counts once.
    pub contacts: u64,
    /// The largest δ_n over the smaller radius of the pair.
    pub max_overlap_ratio: f64,
    /// The grain in that contact (the lowest index on ties).
    pub worst_grain: usize,
}

impl ContactStats {
    /// Count a touching pair whose overlap is `overlap` and whose smaller radius is `r_min`.
    #[inline(always)]
    fn note(&mut self, overlap: f64, r_min: f64) {
        self.contacts += 1;
        self.max_overlap_ratio = self.max_overlap_ratio.max(overlap / r_min);
    }

    /// The statistics of two sets of contacts together (in any order: the result is the same).
    pub fn merge(a: ContactStats, b: ContactStats) -> ContactStats {
        let worst =
            if b.max_overlap_ratio > a.max_overlap_ratio || (b.max_overlap_ratio == a.max_overlap_ratio && b.worst_grain < a.worst_grain) {
                b
            } else {
                a
            };
        ContactStats { contacts: a.contacts + b.contacts, ..worst }
    }
}

/// Contact forces and torques on every grain (overwritten, not added). `history_dt` is the
/// time over which tangential histories advance: Δt_p in a step, 0 when only evaluating.
#[allow(clippy::too_many_arguments)]
pub fn contact_forces(
    grains: &GrainArrays,
    lists: &mut NeighbourLists,
    bed: &BedGeometry,
    periodic: &PeriodicBox,
    kinds: &ContactKinds,
    history_dt: f64,
    terms: &mut SlotTerms,
    forces: &mut [DVec3],
    torques: &mut [DVec3],
    sleepers: Option<Sleepers>,
    split: Option<OwnedRows>,
) -> ContactStats {
    let pairs = lists.grains.index.len();
    terms.pairs.resize(pairs, SlotTerm::default());
    #[allow(clippy::type_complexity)]
    let (asleep, disturbed, may_sleep, full, fixed_forces, fixed_torques, listed): (
        &[bool],
        &[bool],
        &[bool],
        bool,
        &mut [DVec3],
        &mut [DVec3],
        _,
    ) = match sleepers {
        Some(s) => (s.asleep, s.disturbed, s.may_sleep, s.full, s.fixed_forces, s.fixed_torques, s.listed.filter(|_| !s.full)),
        None => (&[], &[], &[], true, &mut [], &mut [], None),
    };
    let generation = lists.generation();
    if terms.interior_key != Some(generation) || terms.interior.len() != forces.len() {
        far_from_the_sides(grains, bed, periodic, lists.skin, &mut terms.interior);
        terms.interior_key = Some(generation);
    }
    let interior = &terms.interior;
    let setting = Setting { grains, bed, periodic, kinds, history_dt, asleep, disturbed, may_sleep, interior };
    let threads = rayon::current_num_threads();
    // Every row evaluated, or visited on one thread (not on ranks): each reaction goes straight
    // into its grain's running sum (`scattered_contacts`). On one thread with the disturbed
    // grains listed, pass 2's sums for a grain follow its own row at once, while the terms they
    // read are still in cache.
    let scatter = split.is_none() && (full || (threads == 1 && listed.is_none()));
    let fused = split.is_none() && (full || threads == 1);
    let rows = &mut lists.grains;
    if scatter {
        terms.reactions.resize(forces.len(), (DVec3::ZERO, DVec3::ZERO));
        if threads > 1 {
            let key = Some((generation, threads, forces.len()));
            if terms.earlier_key != key {
                terms.earlier.clear();
                find_earlier_pairs(rows, 0, forces.len(), threads, &mut terms.earlier);
                terms.earlier_key = key;
            }
            reactions_from_before(&setting, rows, 0, &terms.earlier, &mut terms.reactions);
        }
    }
    let partners = (fused && !scatter).then_some(Partners::Gather { start: &rows.reverse_start, slots: &rows.reverse_slots });
    let bed_rows = &mut lists.bed;
    let block = Block {
        first: 0,
        partners,
        pair_start: &rows.start,
        pair_index: &rows.index,
        pair_history: &mut rows.history,
        pair_terms: &mut terms.pairs,
        bed_start: &bed_rows.start,
        bed_index: &bed_rows.index,
        bed_history: &mut bed_rows.history,
        wall_history: &mut lists.wall_history,
        lid_history: &mut lists.lid_history,
        fixed_forces,
        fixed_torques,
        forces: &mut *forces,
        torques: &mut *torques,
    };
    let quiet = !setting.asleep.is_empty();
    let stats = match (quiet, full, listed) {
        _ if split.is_some() => split_contacts(&setting, block, split.as_ref().expect("checked"), full),
        (false, _, _) => scattered_contacts::<false, false>(&setting, block, threads, &mut terms.reactions),
        (true, true, _) => scattered_contacts::<true, false>(&setting, block, threads, &mut terms.reactions),
        (true, false, Some(grains)) => listed_contacts(&setting, block, grains),
        (true, false, None) if scatter => scattered_contacts::<true, true>(&setting, block, threads, &mut terms.reactions),
        (true, false, None) => own_contacts(&setting, block),
    };

    if fused {
        return stats;
    }
    // Pass 2: the reactions of the pairs where a grain is the second one, in slot order.
    let (terms, rows) = (&terms.pairs, &lists.grains);
    let reactions = |j: usize, force: &mut DVec3, torque: &mut DVec3| add_reactions(rows.reverse(j), terms, grains.radii[j], force, torque);
    // Without sleepers `full` holds, so the slices are never indexed.
    let skipped = |j: usize| !full && asleep[j] && !disturbed[j];
    if let Some(listed) = split.as_ref().map(|o| o.owned_slots).or(listed) {
        // (The listed grains of one rank are never skipped; a rank's own grains may be.)
        for &j in listed.iter().filter(|&&j| !skipped(j as usize)) {
            let j = j as usize;
            reactions(j, &mut forces[j], &mut torques[j]);
        }
        return stats;
    }
    forces.par_iter_mut().zip(torques.par_iter_mut()).enumerate().with_min_len(512).for_each(|(j, (force, torque))| {
        if !skipped(j) {
            reactions(j, force, torque);
        }
    });
    stats
}

/// Pass 2 for grain j: the reactions of the pairs where it is the second grain, from the slots
/// `reverse` (in slot order) of `terms`, summed and then added to its force and torque.
#[inline(always)]
fn add_reactions(reverse: &[u32], terms: &[SlotTerm], rj: f64, force: &mut DVec3, torque: &mut DVec3) {
    let mut sum = (DVec3::ZERO, DVec3::ZERO);
    for &s in reverse {
        add_reaction(&terms[s as usize], rj, &mut sum);
    }
    *force += sum.0;
    *torque += sum.1;
}

/// A pair's reaction on its second grain (radius `rj`) into that grain's sum of reactions: −F
/// at lever c_j along +n, so its torque is −c_j n × F_t too.
#[inline(always)]
fn add_reaction(term: &SlotTerm, rj: f64, (force, torque): &mut (DVec3, DVec3)) {
    *force -= term.force;
    *torque -= (rj - term.half_overlap) * term.arm;
}

/// How a block whose rows are evaluated in order (pass 2 fused into pass 1) gives each grain
/// the reactions of the pairs where it is the second grain.
enum Partners<'a> {
    /// One thread, the listed grains of one block from grain 0 (`listed_contacts`): through the
    /// reverse index of the grain rows (`Rows::reverse`), from the slots.
    Gather { start: &'a [u32], slots: &'a [u32] },
    /// Every row of the block visited in order (`scattered_contacts`): the reaction of a pair
    /// whose partner is in the block goes into the partner's running sum (`reactions`, by grain
    /// from `first`) as it is evaluated, or as its slot kept it for a pair of sleepers, and the
    /// sum is taken (and zeroed) at the partner's row, dropped if that row is skipped; a partner
    /// in a later block has gathered it already (`reactions_from_before`).
    Scatter { reactions: &'a mut [(DVec3, DVec3)], first: usize },
}

impl Partners<'_> {
    /// The running sum of partner j's reactions, if j is in the block (a `Scatter` block).
    #[inline(always)]
    fn sum_of(&mut self, j: usize) -> Option<&mut (DVec3, DVec3)> {
        match self {
            Partners::Scatter { reactions, first } => reactions.get_mut(j - *first),
            Partners::Gather { .. } => None,
        }
    }

    /// A kept term (a pair of sleepers, its slot untouched this pass) into partner j's running
    /// sum (a `Scatter` block; `Gather` reads it from the slot).
    #[inline(always)]
    fn add_kept(&mut self, term: &SlotTerm, j: usize, rj: f64) {
        if let Some(sum) = self.sum_of(j) {
            add_reaction(term, rj, sum);
        }
    }

    /// Skipped grain i (its force stands as it is): its running sum dropped, so that the sums
    /// are zero between passes (a `Scatter` block).
    #[inline(always)]
    fn drop_sum(&mut self, i: usize) {
        if let Partners::Scatter { reactions, first } = self {
            reactions[i - *first] = (DVec3::ZERO, DVec3::ZERO);
        }
    }

    /// Grain i's reactions (its radius `ri`) added to its force and torque; `terms` as written.
    #[inline(always)]
    fn add_to(&mut self, i: usize, ri: f64, terms: &[SlotTerm], (f, t): (&mut DVec3, &mut DVec3)) {
        match self {
            Partners::Gather { start, slots } => add_reactions(&slots[start[i] as usize..start[i + 1] as usize], terms, ri, f, t),
            Partners::Scatter { reactions, first } => {
                let (rf, rt) = std::mem::take(&mut reactions[i - *first]);
                *f += rf;
                *t += rt;
            }
        }
    }
}

/// What every contact evaluation reads.
struct Setting<'a> {
    grains: &'a GrainArrays<'a>,
    bed: &'a BedGeometry,
    periodic: &'a PeriodicBox,
    kinds: &'a ContactKinds,
    history_dt: f64,
    /// Asleep, by grain (empty without quiescence).
    asleep: &'a [bool],
    /// Asleep next to an awake grain, by grain (empty without quiescence).
    disturbed: &'a [bool],
    /// Asleep or able to fall asleep before the next pass, by grain (`Sleepers::may_sleep`).
    may_sleep: &'a [bool],
    /// By grain: its rows' pairs need no periodic image (`far_from_the_sides`).
    interior: &'a [bool],
}

/// Which grains lie so far inside the periodic sides that none of their listed pairs, grain or
/// hemisphere, needs a periodic image before the lists are rebuilt, so that the walk over their
/// rows can skip `minimum_image` (which would give back the plain difference, to the bit). A
/// pair is listed within the reach r_i + r_j + skin, and until the next build each grain moves by
/// less than half the skin (the drift bound), so a grain at least reach + 2 skin from every side
/// stays clear of them, as do its partners, whose stored positions are then never wrapped
/// across from it. Derived once per change of the lists (a build or a restore: the drift left
/// is at most half the skin either way); not checkpointed.
fn far_from_the_sides(grains: &GrainArrays, bed: &BedGeometry, periodic: &PeriodicBox, skin: f64, interior: &mut Vec<bool>) {
    let r_max = grains.radii.iter().cloned().fold(0.0, f64::max);
    let reach = (2.0 * r_max).max(r_max + bed.max_radius) + skin;
    let margin = reach + 2.0 * skin;
    let inside = |c: f64, length: f64| c >= margin && c <= length - margin;
    interior.clear();
    interior.extend(grains.positions.iter().map(|p| inside(p.x, periodic.lx) && inside(p.y, periodic.ly)));
}

/// The grains first..first + forces.len() with their pair slots and bed slots.
struct Block<'a> {
    first: usize,
    /// With pass 2 fused into pass 1 (one thread, one block from grain 0): how.
    partners: Option<Partners<'a>>,
    pair_start: &'a [u32],
    pair_index: &'a [u32],
    pair_history: &'a mut [DVec3],
    pair_terms: &'a mut [SlotTerm],
    bed_start: &'a [u32],
    bed_index: &'a [u32],
    bed_history: &'a mut [DVec3],
    wall_history: &'a mut [DVec3],
    lid_history: &'a mut [DVec3],
    /// Fixed-contact force and torque by grain (empty without quiescence).
    fixed_forces: &'a mut [DVec3],
    fixed_torques: &'a mut [DVec3],
    forces: &'a mut [DVec3],
    torques: &'a mut [DVec3],
}

/// Split `v` at `at`, or two empty slices if it is empty (an optional per-grain array).
fn split_optional(v: &mut [DVec3], at: usize) -> (&mut [DVec3], &mut [DVec3]) {
    if v.is_empty() {
        (&mut [], &mut [])
    } else {
        v.split_at_mut(at)
    }
}

impl<'a> Block<'a> {
    /// Split into the grains before and from `first + at`.
    fn split(self, at: usize) -> (Block<'a>, Block<'a>) {
        let mid = self.first + at;
        let pair_at = (self.pair_start[mid] - self.pair_start[self.first]) as usize;
        let bed_at = (self.bed_start[mid] - self.bed_start[self.first]) as usize;
        let (ph0, ph1) = self.pair_history.split_at_mut(pair_at);
        let (pt0, pt1) = self.pair_terms.split_at_mut(pair_at);
        let (bh0, bh1) = self.bed_history.split_at_mut(bed_at);
        let (w0, w1) = self.wall_history.split_at_mut(at);
        let (l0, l1) = self.lid_history.split_at_mut(at);
        let (ff0, ff1) = split_optional(self.fixed_forces, at);
        let (ft0, ft1) = split_optional(self.fixed_torques, at);
        let (f0, f1) = self.forces.split_at_mut(at);
        let (t0, t1) = self.torques.split_at_mut(at);
        debug_assert!(self.partners.is_none(), "a fused pass is one block");
        let shared = |first| (first, self.pair_start, self.pair_index, self.bed_start, self.bed_index);
        let make = |(first, pair_start, pair_index, bed_start, bed_index), ph, pt, bh, w, l, (ff, ft), f, t| Block {
            first,
            partners: None,
            pair_start,
            pair_index,
            pair_history: ph,
            pair_terms: pt,
            bed_start,
            bed_index,
            bed_history: bh,
            wall_history: w,
            lid_history: l,
            fixed_forces: ff,
            fixed_torques: ft,
            forces: f,
            torques: t,
        };
        (make(shared(self.first), ph0, pt0, bh0, w0, l0, (ff0, ft0), f0, t0), make(shared(mid), ph1, pt1, bh1, w1, l1, (ff1, ft1), f1, t1))
    }
}

/// Pass 1 over a block with sleepers skipped, on several threads (pass 2 follows): halve it
/// until it is small, then evaluate its grains in order.
fn own_contacts(setting: &Setting, block: Block) -> ContactStats {
    const LEAF: usize = 256;
    let n = block.forces.len();
    if n > LEAF {
        let (left, right) = block.split(n / 2);
        let (a, b) = rayon::join(|| own_contacts(setting, left), || own_contacts(setting, right));
        return ContactStats::merge(a, b);
    }
    lanes_rows::<true, true>(setting, block)
}

/// Every row evaluated, in one block per thread (balanced by pairs, `block_split`), each block's
/// rows in order: the reaction of a pair within a block goes into its partner's running sum as
/// it is evaluated (`Partners::Scatter`), and the sums start from the reactions of the pairs
/// from earlier blocks (`reactions_from_before`, already run). A grain's reactions are so
/// summed in slot order whatever the blocks: the bits of one thread (one block) on any number.
/// With `SKIP` (sleepers skipped, one thread only: the reactions from earlier blocks would miss
/// the kept terms), a pair of sleepers hands its partner the term its slot kept.
fn scattered_contacts<'a, const QUIET: bool, const SKIP: bool>(
    setting: &Setting,
    mut block: Block<'a>,
    threads: usize,
    reactions: &'a mut [(DVec3, DVec3)],
) -> ContactStats {
    if threads > 1 {
        assert!(!SKIP, "sleepers are skipped in one block");
        let n = block.forces.len();
        let mid = block_split(block.pair_start, block.first, block.first + n, threads) - block.first;
        let (left, right) = block.split(mid);
        let (left_sums, right_sums) = reactions.split_at_mut(mid);
        let (a, b) = rayon::join(
            || scattered_contacts::<QUIET, SKIP>(setting, left, threads / 2, left_sums),
            || scattered_contacts::<QUIET, SKIP>(setting, right, threads - threads / 2, right_sums),
        );
        return ContactStats::merge(a, b);
    }
    block.partners = Some(Partners::Scatter { reactions, first: block.first });
    lanes_rows::<QUIET, SKIP>(setting, block)
}

/// The grains first..end whose pairs include some in the rows of earlier blocks, when they are
/// cut into `threads` blocks (`block_split`), added to `grains` in ascending order, each with
/// the first slot of its block's rows.
fn find_earlier_pairs(rows: &Rows, first: usize, end: usize, threads: usize, grains: &mut Vec<(u32, u32)>) {
    if threads > 1 {
        let mid = block_split(&rows.start, first, end, threads);
        find_earlier_pairs(rows, first, mid, threads / 2, grains);
        find_earlier_pairs(rows, mid, end, threads - threads / 2, grains);
        return;
    }
    // The reverse slots ascend, and a slot below the block's first lies in an earlier block's row.
    let before = rows.start[first];
    grains.extend((first..end).filter(|&j| rows.reverse(j).first().is_some_and(|&s| s < before)).map(|j| (j as u32, before)));
}

/// Before `scattered_contacts`: the reactions on the grains `listed` (`find_earlier_pairs`, from
/// `first`, one sum per grain from there in `reactions`) of their pairs in the rows of earlier
/// blocks, summed from zero in slot order. Those pairs are evaluated here as their rows will
/// evaluate them (in lanes, the same bits), from copies of their histories, which only their
/// rows advance, later. The grains are halved among the threads, whatever their blocks: the
/// first block has no earlier pairs, and its thread would otherwise wait.
fn reactions_from_before(setting: &Setting, rows: &Rows, first: usize, listed: &[(u32, u32)], reactions: &mut [(DVec3, DVec3)]) {
    const LEAF: usize = 256;
    if listed.len() > LEAF {
        let (left_grains, right_grains) = listed.split_at(listed.len() / 2);
        let mid = right_grains[0].0 as usize;
        let (left, right) = reactions.split_at_mut(mid - first);
        rayon::join(
            || reactions_from_before(setting, rows, first, left_grains, left),
            || reactions_from_before(setting, rows, mid, right_grains, right),
        );
        return;
    }
    let Setting { grains, periodic, kinds, history_dt, .. } = *setting;
    let earlier = |&(j, before): &(u32, u32)| {
        let slots = rows.reverse(j as usize);
        (j as usize, &slots[..slots.partition_point(|&s| s < before)])
    };
    LANE_BUFFERS.with_borrow_mut(|(lanes, _)| {
        let mut next = 0;
        while next < listed.len() {
            // The touching pairs of as many grains as the buffer holds, grain by grain and each
            // grain's in slot order.
            lanes.clear();
            let (j, slots) = earlier(&listed[next]);
            if slots.len() > CAPACITY {
                // More such pairs than the buffer holds: this grain by the scalar law.
                for &s in slots {
                    let mut history = rows.history[s as usize];
                    if let Some((term, _)) = pair_term(setting, own_state(setting, rows.row_of[s as usize] as usize), j, &mut history) {
                        add_reaction(&term, grains.radii[j], &mut reactions[j - first]);
                    }
                }
                next += 1;
                continue;
            }
            while next < listed.len() {
                let (j, slots) = earlier(&listed[next]);
                if lanes.len() + slots.len() > CAPACITY {
                    break;
                }
                let rj = grains.radii[j];
                for &s in slots {
                    let (s, i) = (s as usize, rows.row_of[s as usize] as usize);
                    let d = periodic.minimum_image(grains.positions[i] - grains.positions[j]);
                    let touches = within_reach(d.length_squared(), grains.radii[i] + rj);
                    lanes.push_if(touches, s, i, d, rj, rows.history[s]);
                }
                next += 1;
            }
            set_pair_motions(grains, &rows.index, lanes);
            lanes.evaluate(&kinds.grain_grain, history_dt);
            for l in 0..lanes.len() {
                let (slot, force, arm, half_overlap, _) = lanes.result(l);
                let term = SlotTerm { force, arm, half_overlap };
                add_reaction(&term, lanes.radius_j(l), &mut reactions[rows.index[slot] as usize - first]);
            }
        }
    });
}

/// The motion of every pair in `lanes` (grain pairs: R_i, v_i − v_j and both spins).
#[inline(always)]
fn set_pair_motions(grains: &GrainArrays, pair_index: &[u32], lanes: &mut PairLanes) {
    // Slices of one length, so that one bounds check per grain covers the three arrays.
    let n = grains.radii.len();
    let (v, w, r) = (&grains.velocities[..n], &grains.angular_velocities[..n], grains.radii);
    for l in 0..lanes.len() {
        let (i, j) = (lanes.row(l), pair_index[lanes.slot(l)] as usize);
        lanes.set_motion(l, r[i], v[i] - v[j], (w[i], w[j]));
    }
}

thread_local! {
    /// The lane buffers of a thread, for grain pairs and for hemispheres, made at its first use.
    static LANE_BUFFERS: std::cell::RefCell<(Box<PairLanes>, Box<PairLanes>)> = std::cell::RefCell::new((PairLanes::new(), PairLanes::new()));
}

/// Where the grains first..end are cut for `threads` threads: the first `threads / 2` of them
/// get about that share of the rows' pairs.
fn block_split(pair_start: &[u32], first: usize, end: usize, threads: usize) -> usize {
    let (from, to) = (pair_start[first] as u64, pair_start[end] as u64);
    let target = from + (to - from) * (threads / 2) as u64 / threads as u64;
    first + pair_start[first..end].partition_point(|&p| (p as u64) < target)
}

/// Pass 1 over the listed grains alone, one by one (few grains awake or disturbed among
/// sleepers); the same evaluations as `own_contacts`.
fn listed_contacts(setting: &Setting, mut all: Block, listed: &[u32]) -> ContactStats {
    debug_assert_eq!(all.first, 0);
    let mut stats = ContactStats::default();
    for &i in listed {
        stats = ContactStats::merge(stats, evaluate::<true, true>(setting, &mut all, i as usize));
    }
    stats
}

/// Pass 1 on one rank of a split run (`OwnedRows`): the owned grains' rows whole, the ghosts'
/// rows against owned partners only (the pairs whose terms an owned grain reads). With sleepers
/// and not `full`, as `own_contacts` on one rank: an owned sleeper with no awake
/// neighbour is skipped, and a pair of sleepers keeps its term.
fn split_contacts(setting: &Setting, mut all: Block, rows: &OwnedRows, full: bool) -> ContactStats {
    debug_assert_eq!(all.first, 0);
    let asleep = setting.asleep;
    let (quiet, skip) = (!asleep.is_empty(), !asleep.is_empty() && !full);
    let mut stats = ContactStats::default();
    for &i in rows.evaluated {
        let i = i as usize;
        if rows.owned[i] {
            if skip && asleep[i] && !setting.disturbed[i] {
                continue;
            }
            let evaluated = match (quiet, skip) {
                (false, _) => evaluate::<false, false>(setting, &mut all, i),
                (true, false) => evaluate::<true, false>(setting, &mut all, i),
                (true, true) => evaluate::<true, true>(setting, &mut all, i),
            };
            stats = ContactStats::merge(stats, evaluated);
            continue;
        }
        let grain = own_state(setting, i);
        for k in all.pair_start[i] as usize..all.pair_start[i + 1] as usize {
            let j = all.pair_index[k] as usize;
            if rows.owned[j] && !(skip && asleep[i] && asleep[j]) {
                all.pair_terms[k] = pair_term(setting, grain, j, &mut all.pair_history[k]).map_or(SlotTerm::default(), |(term, _)| term);
            }
        }
    }
    stats
}

/// A grain's position, velocity, angular velocity and radius.
#[inline(always)]
fn own_state(setting: &Setting, i: usize) -> (DVec3, DVec3, DVec3, f64) {
    let g = setting.grains;
    // Slices of one length: one bounds check covers the four reads.
    let n = g.radii.len();
    (g.positions[..n][i], g.velocities[..n][i], g.angular_velocities[..n][i], g.radii[i])
}

/// The pair (i, j) of a row of i: its terms and overlap if the grains touch (the history then
/// advanced), else `None` with the history cleared.
#[inline(always)]
fn pair_term(setting: &Setting, (xi, vi, wi, ri): (DVec3, DVec3, DVec3, f64), j: usize, history: &mut DVec3) -> Option<(SlotTerm, f64)> {
    let Setting { grains, periodic, kinds, history_dt, .. } = *setting;
    let rj = grains.radii[j];
    let d = periodic.minimum_image(xi - grains.positions[j]);
    let Some((n, overlap)) = touching(d, ri + rj) else {
        *history = DVec3::ZERO;
        return None;
    };
    let ci = ri - 0.5 * overlap;
    let geometry = ContactGeometry {
        normal: n,
        overlap,
        relative_velocity: contact_point_velocity(n, vi, grains.velocities[j], ci, wi, rj - 0.5 * overlap, grains.angular_velocities[j]),
    };
    let c = hertz_mindlin(&geometry, &kinds.grain_grain, history, history_dt);
    let total = c.normal_force + c.tangential_force;
    Some((SlotTerm { force: total, arm: n.cross(c.tangential_force), half_overlap: 0.5 * overlap }, overlap))
}

/// Grain `block.first + k`: its contacts evaluated into the block's slots, its force and torque.
#[inline(always)]
fn evaluate<const QUIET: bool, const SKIP: bool>(setting: &Setting, block: &mut Block, k: usize) -> ContactStats {
    let i = block.first + k;
    let (pair_base, bed_base) = (block.pair_start[block.first] as usize, block.bed_start[block.first] as usize);
    let pairs = block.pair_start[i] as usize..block.pair_start[i + 1] as usize;
    let beds = block.bed_start[i] as usize..block.bed_start[i + 1] as usize;
    let fixed = if QUIET { Some((&mut block.fixed_forces[k], &mut block.fixed_torques[k])) } else { None };
    let grain = one_grain::<SKIP>(
        setting,
        i,
        &block.pair_index[pairs.clone()],
        &mut block.pair_history[pairs.start - pair_base..pairs.end - pair_base],
        &mut block.pair_terms[pairs.start - pair_base..pairs.end - pair_base],
        &block.bed_index[beds.clone()],
        &mut block.bed_history[beds.start - bed_base..beds.end - bed_base],
        &mut block.wall_history[k],
        &mut block.lid_history[k],
        fixed,
    );
    let (mut force, mut torque) = (grain.0, grain.1);
    if let Some(partners) = &mut block.partners {
        if matches!(partners, Partners::Scatter { .. }) {
            // (The one-by-one law wrote the slots: a slot that does not touch holds zeros.)
            for s in pairs.clone() {
                let j = block.pair_index[s] as usize;
                if let Some(sum) = partners.sum_of(j) {
                    add_reaction(&block.pair_terms[s - pair_base], setting.grains.radii[j], sum);
                }
            }
        }
        partners.add_to(i, setting.grains.radii[i], block.pair_terms, (&mut force, &mut torque));
    }
    block.forces[k] = force;
    block.torques[k] = torque;
    grain.2
}

/// Grain i against its own row of grains, its hemispheres, the wall and the lid. With `fixed`,
/// the sum of its fixed contacts is also kept there (evaluated) or taken from there (`SKIP` and
/// asleep).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn one_grain<const SKIP: bool>(
    setting: &Setting,
    i: usize,
    pair_index: &[u32],
    pair_history: &mut [DVec3],
    pair_terms: &mut [SlotTerm],
    bed_index: &[u32],
    bed_history: &mut [DVec3],
    wall_history: &mut DVec3,
    lid_history: &mut DVec3,
    fixed_sum: Option<(&mut DVec3, &mut DVec3)>,
) -> (DVec3, DVec3, ContactStats) {
    let Setting { grains, asleep, .. } = *setting;
    let sleeping = SKIP && asleep[i];
    let (xi, vi, wi, ri) = (grains.positions[i], grains.velocities[i], grains.angular_velocities[i], grains.radii[i]);
    let (mut f, mut t) = (DVec3::ZERO, DVec3::ZERO);
    let mut stats = ContactStats { worst_grain: i, ..Default::default() };
    for k in 0..pair_index.len() {
        let j = pair_index[k] as usize;
        let rj = grains.radii[j];
        if sleeping && asleep[j] {
            // Neither grain moves: the pair's force is the one its slot kept.
            add_kept_pair(&pair_terms[k], (ri, rj), (&mut f, &mut t), &mut stats);
            continue;
        }
        let Some((term, overlap)) = pair_term(setting, (xi, vi, wi, ri), j, &mut pair_history[k]) else {
            pair_terms[k] = SlotTerm::default();
            continue;
        };
        f += term.force;
        t -= (ri - term.half_overlap) * term.arm;
        pair_terms[k] = term;
        stats.note(overlap, ri.min(rj));
    }
    let fixed = (BedContacts::Scalar { index: bed_index, history: bed_history }, wall_history, lid_history);
    let (f, t) = with_fixed_contacts(setting, (xi, vi, wi, ri), sleeping, fixed, fixed_sum, (f, t), &mut stats);
    (f, t, stats)
}

/// The fixed bodies, hemispheres, wall and lid, as a grain whose pairs sum to `(f, t)` meets
/// them: as last evaluated if it is `sleeping`, else evaluated; with `fixed_sum` (quiescence)
/// their sum is kept there and added at the end, without it they add into f and t in turn, as
/// they always have.
#[allow(clippy::type_complexity)]
#[inline(always)]
fn with_fixed_contacts(
    setting: &Setting,
    state: (DVec3, DVec3, DVec3, f64),
    sleeping: bool,
    (bed, wall_history, lid_history): (BedContacts, &mut DVec3, &mut DVec3),
    fixed_sum: Option<(&mut DVec3, &mut DVec3)>,
    (mut f, mut t): (DVec3, DVec3),
    stats: &mut ContactStats,
) -> (DVec3, DVec3) {
    if sleeping {
        let (kept_force, kept_torque) = fixed_sum.expect("sleepers keep their fixed sums");
        return (f + *kept_force, t + *kept_torque);
    }
    let Some((kept_force, kept_torque)) = fixed_sum else {
        fixed_contacts(setting, state, bed, wall_history, lid_history, (&mut f, &mut t), stats);
        return (f, t);
    };
    let (mut fixed_force, mut fixed_torque) = (DVec3::ZERO, DVec3::ZERO);
    fixed_contacts(setting, state, bed, wall_history, lid_history, (&mut fixed_force, &mut fixed_torque), stats);
    (*kept_force, *kept_torque) = (fixed_force, fixed_torque);
    (f + fixed_force, t + fixed_torque)
}

/// Where a grain's hemisphere contacts come from.
enum BedContacts<'x> {
    /// Its bed slots (`index`, `history`), evaluated here one by one.
    Scalar { index: &'x [u32], history: &'x mut [DVec3] },
    /// Evaluated in `lanes`: those from lane `next` on whose bed slot is below `end`, their
    /// histories into `history` (the bed slots from `base`).
    Lanes { lanes: &'x PairLanes, next: &'x mut usize, end: usize, history: &'x mut [DVec3], base: usize },
}

/// Grain i (its state `(xi, vi, wi, ri)`) against its hemispheres, the wall (z = 0) and the lid
/// (z = z_L), added into `f` and `t` in that order, each contact counted in `stats`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fixed_contacts(
    setting: &Setting,
    (xi, vi, wi, ri): (DVec3, DVec3, DVec3, f64),
    bed: BedContacts,
    wall_history: &mut DVec3,
    lid_history: &mut DVec3,
    (f, t): (&mut DVec3, &mut DVec3),
    stats: &mut ContactStats,
) {
    let Setting { bed: hemispheres, periodic, kinds, history_dt, .. } = *setting;
    // Fixed bodies: infinite mass (m* = m_i), at rest.
    // (Its force and its lever times n × F_t, the torque's decrement.)
    let fixed = |n: DVec3, overlap: f64, lever: f64, pair: &PairCoefficients, history: &mut DVec3| {
        let geometry = ContactGeometry {
            normal: n,
            overlap,
            relative_velocity: contact_point_velocity(n, vi, DVec3::ZERO, lever, wi, 0.0, DVec3::ZERO),
        };
        let c = hertz_mindlin(&geometry, pair, history, history_dt);
        (c.normal_force + c.tangential_force, lever * n.cross(c.tangential_force))
    };
    let add = |(force, turn): (DVec3, DVec3), f: &mut DVec3, t: &mut DVec3| {
        *f += force;
        *t -= turn;
    };
    match bed {
        BedContacts::Scalar { index, history } => {
            for k in 0..index.len() {
                let b = index[k] as usize;
                let rb = hemispheres.radii[b];
                let d = periodic.minimum_image(xi - hemispheres.centres[b]);
                let Some((n, overlap)) = touching(d, ri + rb) else {
                    history[k] = DVec3::ZERO;
                    continue;
                };
                add(fixed(n, overlap, ri - 0.5 * overlap, &kinds.grain_bed, &mut history[k]), f, t);
                stats.note(overlap, ri.min(rb));
            }
        }
        BedContacts::Lanes { lanes, next, end, history, base } => {
            // The same law's bits (`contact_lanes`), in the same order.
            while *next < lanes.len() && lanes.slot(*next) < end {
                let (slot, _, advanced) = add_lane(lanes, *next, ri, (f, t), stats);
                history[slot - base] = advanced;
                *next += 1;
            }
        }
    }
    // The wall and the lid are planes: R* = R_i, lever = distance to the plane.
    let wall_overlap = ri - xi.z;
    if wall_overlap > 0.0 {
        add(fixed(DVec3::Z, wall_overlap, xi.z, &kinds.grain_wall, wall_history), f, t);
        stats.note(wall_overlap, ri);
    } else {
        *wall_history = DVec3::ZERO;
    }
    let lid_overlap = xi.z + ri - periodic.lz;
    if lid_overlap > 0.0 {
        add(fixed(DVec3::NEG_Z, lid_overlap, periodic.lz - xi.z, &kinds.grain_wall, lid_history), f, t);
        stats.note(lid_overlap, ri);
    } else {
        *lid_history = DVec3::ZERO;
    }
}

/// Pass 1 over a block, `evaluate::<QUIET, SKIP>` grain by grain, with the grain pairs of a
/// group of rows, and the hemispheres of its evaluated grains, evaluated together in SIMD lanes
/// (`contact_lanes`; two buffers). For each group: the rows are walked and their touching pairs
/// and hemispheres gathered (with `SKIP`, a skipped grain's row, a sleeper's hemispheres and a
/// pair of sleepers are left as they are); the laws run over the gathered pairs; then each
/// grain, in order, sums its pairs in row order, adds its fixed contacts (the hemispheres from
/// their lanes) and its reactions. The same operations in the same order as `evaluate`, so the
/// same bits; the buffers are one pair per thread, made at their first use. The slots' terms
/// are written where the scene has quiescence (`QUIET`: later passes keep them, and pass 2
/// gathers from them), in a pass that adds each reaction as evaluated (`Partners::Scatter`)
/// only those a later pass may keep (`Sleepers::may_sleep`); without quiescence every pass
/// evaluates every row and so adds each reaction, and nothing reads them.
fn lanes_rows<const QUIET: bool, const SKIP: bool>(setting: &Setting, mut block: Block) -> ContactStats {
    LANE_BUFFERS.with_borrow_mut(|(lanes, bed_lanes)| {
        let Setting { grains, bed, periodic, kinds, history_dt, asleep, disturbed, may_sleep, interior } = *setting;
        // Slices of one length, so that one bounds check per grain covers them all.
        let all = grains.radii.len();
        let (positions, radii, interior) = (&grains.positions[..all], grains.radii, &interior[..all]);
        let sleeping = |i: usize| SKIP && asleep[i];
        // Nothing around it moved: its force and torque stand as they are.
        let skipped = |i: usize| sleeping(i) && !disturbed[i];
        // Whether the slot of the pair (i, j) gets this pass's term (`Sleepers::may_sleep`).
        let scattered = matches!(block.partners, Some(Partners::Scatter { .. }));
        let kept = |i: usize, j: usize| QUIET && (!scattered || (may_sleep[i] && may_sleep[j]));
        let n = block.forces.len();
        let (pair_base, bed_base) = (block.pair_start[block.first] as usize, block.bed_start[block.first] as usize);
        let mut stats = ContactStats { worst_grain: block.first, ..Default::default() };
        let mut a = 0;
        while a < n {
            // Gather the touching pairs of the rows a..b, and their grains' touching hemispheres.
            lanes.clear();
            bed_lanes.clear();
            let mut b = a;
            while b < n {
                let i = block.first + b;
                if skipped(i) {
                    b += 1;
                    continue;
                }
                let row = block.pair_start[i] as usize..block.pair_start[i + 1] as usize;
                let bed_row = block.bed_start[i] as usize..block.bed_start[i + 1] as usize;
                if lanes.len() + row.len() > CAPACITY || bed_lanes.len() + bed_row.len() > CAPACITY {
                    break;
                }
                let (xi, ri) = (positions[i], radii[i]);
                let resting = sleeping(i);
                let image = |d: DVec3| if interior[i] { d } else { periodic.minimum_image(d) };
                for k in row {
                    let j = block.pair_index[k] as usize;
                    if resting && asleep[j] {
                        // Neither grain moves: the slot keeps its term and history.
                        continue;
                    }
                    let rj = radii[j];
                    let d = image(xi - positions[j]);
                    let (distance_sq, reach) = (d.length_squared(), ri + rj);
                    // Touching or not, without a branch (`PairLanes::push_if`): the slot is
                    // cleared here (if kept), and a touching pair's is written again from the lanes.
                    let touches = within_reach(distance_sq, reach);
                    let history = std::mem::take(&mut block.pair_history[k - pair_base]);
                    if kept(i, j) {
                        block.pair_terms[k - pair_base] = SlotTerm::default();
                    }
                    lanes.push_if(touches, k, i, d, rj, history);
                }
                if !resting {
                    // Fixed bodies at rest: the law of `fixed_contacts` with v_j = ω_j = 0.
                    for k in bed_row {
                        let h = block.bed_index[k] as usize;
                        let rb = bed.radii[h];
                        let d = image(xi - bed.centres[h]);
                        let (distance_sq, reach) = (d.length_squared(), ri + rb);
                        let touches = within_reach(distance_sq, reach);
                        let history = std::mem::take(&mut block.bed_history[k - bed_base]);
                        bed_lanes.push_if(touches, k, i, d, rb, history);
                    }
                }
                b += 1;
            }
            if b == a {
                // A row longer than the buffer: this grain alone, by the scalar law.
                stats = ContactStats::merge(stats, evaluate::<QUIET, SKIP>(setting, &mut block, a));
                a += 1;
                continue;
            }
            // The touching pairs' motion (the hemispheres' is none: v_j = ω_j = 0).
            set_pair_motions(grains, block.pair_index, lanes);
            for l in 0..bed_lanes.len() {
                let i = bed_lanes.row(l);
                bed_lanes.set_motion(l, grains.radii[i], grains.velocities[i] - DVec3::ZERO, (grains.angular_velocities[i], DVec3::ZERO));
            }
            lanes.evaluate(&kinds.grain_grain, history_dt);
            bed_lanes.evaluate(&kinds.grain_bed, history_dt);
            // Each grain of the group in order: its pairs, its fixed contacts, its reactions.
            let (mut l, mut next_bed) = (0, 0);
            for k in a..b {
                let i = block.first + k;
                if skipped(i) {
                    // Its partners are sleepers too; the evaluated ones among them (disturbed
                    // by another) still take these pairs' kept terms.
                    if let Some(partners) = &mut block.partners {
                        for s in block.pair_start[i] as usize..block.pair_start[i + 1] as usize {
                            let j = block.pair_index[s] as usize;
                            partners.add_kept(&block.pair_terms[s - pair_base], j, radii[j]);
                        }
                        partners.drop_sum(i);
                    }
                    continue;
                }
                let state = own_state(setting, i);
                let ri = state.3;
                let row = block.pair_start[i] as usize..block.pair_start[i + 1] as usize;
                let (mut f, mut t) = (DVec3::ZERO, DVec3::ZERO);
                let mut own = ContactStats { worst_grain: i, ..Default::default() };
                if sleeping(i) {
                    // In row order: a pair with a sleeper adds the term its slot kept; the
                    // others are in the lanes (or do not touch).
                    for s in row {
                        let j = block.pair_index[s] as usize;
                        if asleep[j] {
                            let (term, rj) = (&block.pair_terms[s - pair_base], grains.radii[j]);
                            add_kept_pair(term, (ri, rj), (&mut f, &mut t), &mut own);
                            if let Some(partners) = &mut block.partners {
                                partners.add_kept(term, j, rj);
                            }
                        } else if l < lanes.len() && lanes.slot(l) == s {
                            take_lane(lanes, l, ri, pair_base, &mut block, |j| kept(i, j), (&mut f, &mut t), &mut own);
                            l += 1;
                        }
                    }
                } else {
                    while l < lanes.len() && lanes.slot(l) < row.end {
                        take_lane(lanes, l, ri, pair_base, &mut block, |j| kept(i, j), (&mut f, &mut t), &mut own);
                        l += 1;
                    }
                }
                let (wall, lid) = (&mut block.wall_history[k], &mut block.lid_history[k]);
                let fixed_sum = if QUIET { Some((&mut block.fixed_forces[k], &mut block.fixed_torques[k])) } else { None };
                let end = block.bed_start[i + 1] as usize;
                let bed = BedContacts::Lanes { lanes: bed_lanes, next: &mut next_bed, end, history: block.bed_history, base: bed_base };
                (f, t) = with_fixed_contacts(setting, state, sleeping(i), (bed, wall, lid), fixed_sum, (f, t), &mut own);
                if let Some(partners) = &mut block.partners {
                    partners.add_to(i, ri, block.pair_terms, (&mut f, &mut t));
                }
                block.forces[k] = f;
                block.torques[k] = t;
                stats = ContactStats::merge(stats, own);
            }
            a = b;
        }
        stats
    })
}

/// A pair of sleepers, its force the one its slot kept, into the sums of its row's grain (radii
/// `ri`, `rj`), counted if it touched when last evaluated.
#[inline(always)]
fn add_kept_pair(term: &SlotTerm, (ri, rj): (f64, f64), (f, t): (&mut DVec3, &mut DVec3), stats: &mut ContactStats) {
    *f += term.force;
    *t -= (ri - term.half_overlap) * term.arm;
    if term.half_overlap > 0.0 {
        stats.note(2.0 * term.half_overlap, ri.min(rj));
    }
}

/// Lane l's pair into the sums of its row's grain (radius `ri`), and into its slot if `kept`
/// of its partner.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn take_lane(
    lanes: &PairLanes,
    l: usize,
    ri: f64,
    pair_base: usize,
    block: &mut Block,
    kept: impl Fn(usize) -> bool,
    (f, t): (&mut DVec3, &mut DVec3),
    own: &mut ContactStats,
) {
    let (slot, term, history) = add_lane(lanes, l, ri, (f, t), own);
    block.pair_history[slot - pair_base] = history;
    let j = block.pair_index[slot] as usize;
    if let Some(sum) = block.partners.as_mut().and_then(|p| p.sum_of(j)) {
        add_reaction(&term, lanes.radius_j(l), sum);
    }
    if kept(j) {
        block.pair_terms[slot - pair_base] = term;
    }
}

/// Lane l's contact into the sums of its row's grain (radius `ri`) and its statistics; its
/// slot, terms and advanced history.
#[inline(always)]
fn add_lane(lanes: &PairLanes, l: usize, ri: f64, (f, t): (&mut DVec3, &mut DVec3), stats: &mut ContactStats) -> (usize, SlotTerm, DVec3) {
    let (slot, force, arm, half_overlap, history) = lanes.result(l);
    *f += force;
    *t -= (ri - half_overlap) * arm;
    stats.note(2.0 * half_overlap, ri.min(lanes.radius_j(l)));
    (slot, SlotTerm { force, arm, half_overlap }, history)
}

/// Whether two spheres touch whose centres are √`distance_sq` apart and whose radii add to
/// `reach`, as `touching` decides it (NaN touches).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn within_reach(distance_sq: f64, reach: f64) -> bool {
    !(distance_sq >= reach * reach)
}

/// The unit normal and the overlap of two spheres whose centres are `d` apart and whose radii
/// add to `reach`, if they touch. One division: for −d the normal is the exact negation.
#[inline(always)]
fn touching(d: DVec3, reach: f64) -> Option<(DVec3, f64)> {
    let distance_sq = d.length_squared();
    if distance_sq >= reach * reach {
        return None;
    }
    let distance = distance_sq.sqrt();
    Some((d * (1.0 / distance), reach - distance))
}

/// Mark every sleeping grain that has an awake grain among its neighbours (either side of the
/// half list) as disturbed; the others are skipped by the contact pass. The `awake` grains
/// (ascending) are marked too, and every marked grain is listed in `marked`, ascending: the
/// grains the contact pass evaluates. With few grains awake it visits only their rows and the
/// sleepers' reverse slots that point at them, after clearing the marks of the last call
/// (listed in `marked`), then sorts the list (or reads the marks in order, when they are many);
/// with one grain in `DENSE_MARKING` awake or more, one pass over every row is cheaper, and
/// lists the marked grains in order; with at most one grain in `FEW_SLEEPERS` asleep, only the
/// sleepers' rows and reverse slots are looked at. And where a call follows one on the same
/// lists with as many grains awake, and few of them changed (`Marking`), only the grains beside
/// those that changed are marked again. Every way marks the same grains.
pub fn mark_disturbed(lists: &NeighbourLists, awake: &[u32], marking: &mut Marking, disturbed: &mut [bool], marked: &mut Vec<u32>) {
    let n = disturbed.len();
    let dense = awake.len() * DENSE_MARKING >= n;
    let key = Some((lists.generation(), n));
    if dense && marking.key == key && marking.few_changed(awake, n) {
        mark_the_changed(lists, marking, disturbed, marked);
    } else if (n - awake.len()) * FEW_SLEEPERS <= n {
        mark_around_sleepers(lists, awake, &mut marking.awake_flags, disturbed, marked);
    } else if dense {
        mark_every_row(lists, awake, &mut marking.awake_flags, disturbed, marked);
    } else {
        mark_from_awake(lists, awake, disturbed, marked);
    }
    // (Marking from the awake grains leaves the flags as they were: the next call marks anew.)
    marking.key = key.filter(|_| dense);
    marking.last_awake.clear();
    marking.last_awake.extend_from_slice(awake);
}

/// What `mark_disturbed` keeps from one call to the next, kept allocated.
#[derive(Clone, Debug, Default)]
pub struct Marking {
    /// By grain, awake in the last call's list (when `key` is set).
    awake_flags: Vec<bool>,
    /// The last call's awake grains, ascending.
    last_awake: Vec<u32>,
    /// The lists' generation and the grain count of the last call, if its flags are current.
    key: Option<(u64, usize)>,
    /// The grains awake in one of the two calls and not in the other.
    changed: Vec<u32>,
}

impl Marking {
    /// The grains whose flag `awake` changes from the last call into `changed`; whether they
    /// are few enough (at most one grain in `FOLLOW_ON`) to mark again around them alone.
    fn few_changed(&mut self, awake: &[u32], n: usize) -> bool {
        let (a, b) = (&self.last_awake, awake);
        self.changed.clear();
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            if a[i] == b[j] {
                (i, j) = (i + 1, j + 1);
            } else if a[i] < b[j] {
                self.changed.push(a[i]);
                i += 1;
            } else {
                self.changed.push(b[j]);
                j += 1;
            }
            if self.changed.len() * FOLLOW_ON > n {
                return false;
            }
        }
        self.changed.extend_from_slice(&a[i..]);
        self.changed.extend_from_slice(&b[j..]);
        self.changed.len() * FOLLOW_ON <= n
    }
}

/// `mark_disturbed` after a call on the same lists: the flags of `marking.changed` turned, and
/// the marks of those grains and their neighbours, the only ones that can change, set again.
fn mark_the_changed(lists: &NeighbourLists, marking: &mut Marking, disturbed: &mut [bool], marked: &mut Vec<u32>) {
    let rows = &lists.grains;
    let Marking { awake_flags, changed, .. } = marking;
    for &c in changed.iter() {
        awake_flags[c as usize] ^= true;
    }
    for &c in changed.iter() {
        let c = c as usize;
        disturbed[c] = beside_awake(rows, awake_flags, c);
        for &j in &rows.index[rows.range(c)] {
            disturbed[j as usize] = beside_awake(rows, awake_flags, j as usize);
        }
        for &s in rows.reverse(c) {
            let i = rows.row_of[s as usize] as usize;
            disturbed[i] = beside_awake(rows, awake_flags, i);
        }
    }
    list_marked(disturbed, marked);
}

/// Whether grain i is awake or has an awake neighbour (in its row or through its reverse slots).
#[inline(always)]
fn beside_awake(rows: &Rows, awake_flags: &[bool], i: usize) -> bool {
    awake_flags[i]
        || rows.index[rows.range(i)].iter().any(|&j| awake_flags[j as usize])
        || rows.reverse(i).iter().any(|&s| awake_flags[rows.row_of[s as usize] as usize])
}

/// `mark_disturbed` by one pass over every row.
fn mark_every_row(lists: &NeighbourLists, awake: &[u32], awake_flags: &mut Vec<bool>, disturbed: &mut [bool], marked: &mut Vec<u32>) {
    let (rows, n) = (&lists.grains, disturbed.len());
    flag_awake(awake, awake_flags, disturbed);
    // Without branches on the flags: with some grains in three awake, a branch on them is
    // mispredicted often (this pass was 8 % of a step of reduced case 2).
    for i in 0..n {
        let (row, awake_i) = (&rows.index[rows.start[i] as usize..rows.start[i + 1] as usize], awake_flags[i]);
        let mut beside_awake = false;
        for &j in row {
            disturbed[j as usize] |= awake_i;
            beside_awake |= awake_flags[j as usize];
        }
        disturbed[i] |= beside_awake;
    }
    list_marked(disturbed, marked);
}

/// `mark_disturbed` from the few sleepers' rows and reverse slots: every awake grain is marked,
/// and a sleeper is if one of its neighbours is awake.
fn mark_around_sleepers(lists: &NeighbourLists, awake: &[u32], awake_flags: &mut Vec<bool>, disturbed: &mut [bool], marked: &mut Vec<u32>) {
    let (rows, n) = (&lists.grains, disturbed.len());
    flag_awake(awake, awake_flags, disturbed);
    for i in (0..n).filter(|&i| !awake_flags[i]) {
        disturbed[i] = beside_awake(rows, awake_flags, i);
    }
    list_marked(disturbed, marked);
}

/// `awake_flags` by grain from the awake list, and every awake grain marked in `disturbed`
/// (the others cleared).
fn flag_awake(awake: &[u32], awake_flags: &mut Vec<bool>, disturbed: &mut [bool]) {
    awake_flags.clear();
    awake_flags.resize(disturbed.len(), false);
    for &a in awake {
        awake_flags[a as usize] = true;
    }
    disturbed.copy_from_slice(awake_flags);
}

/// The marked grains into `marked`, ascending, without a branch on the marks.
fn list_marked(disturbed: &[bool], marked: &mut Vec<u32>) {
    marked.clear();
    marked.resize(disturbed.len(), 0);
    let mut count = 0;
    for (i, &d) in disturbed.iter().enumerate() {
        marked[count] = i as u32;
        count += d as usize;
    }
    marked.truncate(count);
}

/// `mark_disturbed` from the awake grains' rows and reverse slots.
fn mark_from_awake(lists: &NeighbourLists, awake: &[u32], disturbed: &mut [bool], marked: &mut Vec<u32>) {
    for &j in marked.iter() {
        disturbed[j as usize] = false;
    }
    marked.clear();
    let mut mark = |j: usize| {
        if !disturbed[j] {
            disturbed[j] = true;
            marked.push(j as u32);
        }
    };
    let rows = &lists.grains;
    for &a in awake {
        let a = a as usize;
        mark(a);
        for &j in &rows.index[rows.start[a] as usize..rows.start[a + 1] as usize] {
            mark(j as usize);
        }
        for &s in rows.reverse(a) {
            mark(rows.row_of[s as usize] as usize);
        }
    }
    if disturbed.len() <= 16 * marked.len() {
        // Reading the marks in order costs less than sorting the list.
        marked.clear();
        marked.extend((0..disturbed.len() as u32).filter(|&i| disturbed[i as usize]));
    } else {
        marked.sort_unstable();
    }
}

/// `mark_disturbed` passes over every row when at least one grain in this many is awake.
pub const DENSE_MARKING: usize = 4;

/// `mark_disturbed` looks only around the sleepers when at most one grain in this many sleeps.
const FEW_SLEEPERS: usize = 8;

/// `mark_disturbed` marks again only around the grains that woke or fell asleep since its last
/// call when they are at most one in this many grains.
const FOLLOW_ON: usize = 32;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Overlapping grains in a periodic slab, moving and spinning at random, some asleep: what
    /// the pass tests evaluate.
    struct Slab {
        positions: Vec<DVec3>,
        velocities: Vec<DVec3>,
        spins: Vec<DVec3>,
        radii: Vec<f64>,
        periodic: PeriodicBox,
        bed: BedGeometry,
        lists: NeighbourLists,
        kinds: ContactKinds,
        asleep: Vec<bool>,
        disturbed: Vec<bool>,
        /// The grains a listed pass evaluates (`mark_disturbed`).
        marked: Vec<u32>,
    }

    /// What one contact pass leaves: its statistics, forces, torques, pair, bed, wall and lid
    /// histories, the slot terms of its pairs of sleepers and kept fixed-contact forces.
    type Sums = (ContactStats, Vec<DVec3>, Vec<DVec3>, [Vec<DVec3>; 4], Vec<SlotTerm>, Vec<DVec3>);

    const RADIUS: f64 = 0.5e-3;

    impl Slab {
        /// n grains of radius `RADIUS` at random in x and y and at `height(i)`, in a box of
        /// height lz over the hemispheres at `bed`, those with `asleep(i)` asleep.
        fn new(n: usize, seed: u64, lz: f64, height: impl Fn(usize) -> f64, bed: Vec<DVec3>, asleep: impl Fn(usize) -> bool) -> Slab {
            let mass = 1.3e-6;
            let periodic = PeriodicBox { lx: 0.02, ly: 0.01, lz };
            let mut rng = SplitMix64::new(seed);
            let positions: Vec<DVec3> =
                (0..n).map(|i| DVec3::new(rng.uniform() * periodic.lx, rng.uniform() * periodic.ly, height(i))).collect();
            let mut vector = |scale: f64| DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * scale;
            let velocities: Vec<DVec3> = (0..n).map(|_| vector(0.1)).collect();
            let spins: Vec<DVec3> = (0..n).map(|_| vector(100.0)).collect();
            let radii = vec![RADIUS; n];
            let bed = BedGeometry { radii: vec![RADIUS; bed.len()], centres: bed, max_radius: RADIUS };
            let mut lists = NeighbourLists::new(n, RADIUS, RADIUS, 0.4 * RADIUS, &bed);
            lists.rebuild(&positions, &radii, &periodic, &bed).expect("lists");
            assert!(lists.grains.index.len() > n, "a dense enough packing: {} pairs", lists.grains.index.len());
            let material =
                crate::contact::MaterialProperties { youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6 };
            let constants = crate::contact::PairConstants::between(&material, &material, false);
            let kinds = ContactKinds {
                grain_grain: PairCoefficients::spheres(&constants, RADIUS, mass, RADIUS, mass),
                grain_bed: PairCoefficients::against_fixed(&constants, RADIUS, mass, RADIUS),
                grain_wall: PairCoefficients::against_fixed(&constants, RADIUS, mass, f64::INFINITY),
            };
            let asleep: Vec<bool> = (0..n).map(asleep).collect();
            let awake: Vec<u32> = (0..n as u32).filter(|&i| !asleep[i as usize]).collect();
            let (mut marking, mut disturbed, mut marked) = (Marking::default(), vec![false; n], Vec::new());
            mark_disturbed(&lists, &awake, &mut marking, &mut disturbed, &mut marked);
            assert!(marked.len() < n && marked.len() > awake.len(), "{} marked", marked.len());
            Slab { positions, velocities, spins, radii, periodic, bed, lists, kinds, asleep, disturbed, marked }
        }

        /// `steps` contact passes on `threads` threads from the same lists: the first with
        /// every grain awake, the second with sleepers and every contact evaluated, the others
        /// with sleepers' contacts kept (the marked grains alone if `listed`). `scalar`: through
        /// the split pass with every grain owned here, which evaluates grain by grain
        /// (`evaluate`), not in lanes.
        fn passes(&self, threads: usize, steps: usize, listed: bool, scalar: bool) -> Vec<Sums> {
            let n = self.radii.len();
            let grains = GrainArrays {
                positions: &self.positions,
                velocities: &self.velocities,
                angular_velocities: &self.spins,
                radii: &self.radii,
            };
            let everyone: Vec<u32> = (0..n as u32).collect();
            let owned = vec![true; n];
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            pool.install(|| {
                let mut lists = self.lists.clone();
                let mut terms = SlotTerms::default();
                let (mut forces, mut torques) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]);
                let (mut fixed_forces, mut fixed_torques) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]);
                let mut sums = Vec::new();
                for step in 0..steps {
                    let sleepers = (step > 0).then(|| Sleepers {
                        asleep: &self.asleep,
                        disturbed: &self.disturbed,
                        may_sleep: &self.asleep,
                        fixed_forces: &mut fixed_forces,
                        fixed_torques: &mut fixed_torques,
                        full: step == 1,
                        listed: listed.then_some(&self.marked[..]),
                    });
                    let split = scalar.then(|| OwnedRows { evaluated: &everyone, owned: &owned, owned_slots: &everyone });
                    let (bed, periodic, kinds) = (&self.bed, &self.periodic, &self.kinds);
                    let stats = contact_forces(
                        &grains,
                        &mut lists,
                        bed,
                        periodic,
                        kinds,
                        5e-7,
                        &mut terms,
                        &mut forces,
                        &mut torques,
                        sleepers,
                        split,
                    );
                    let histories =
                        [lists.grains.history.clone(), lists.bed.history.clone(), lists.wall_history.clone(), lists.lid_history.clone()];
                    // The terms a later pass may keep: those of the pairs of sleepers.
                    let rows = &lists.grains;
                    let sleeping_pair = |s: usize| self.asleep[rows.row_of[s] as usize] && self.asleep[rows.index[s] as usize];
                    let kept = terms.pairs.iter().enumerate().map(|(s, &t)| if sleeping_pair(s) { t } else { SlotTerm::default() });
                    sums.push((stats, forces.clone(), torques.clone(), histories, kept.collect(), fixed_forces.clone()));
                }
                sums
            })
        }
    }

    /// The first grain (or slot) whose vector differs in a bit, if any.
    fn first_difference(a: &[DVec3], b: &[DVec3]) -> Option<usize> {
        (a.len() != b.len())
            .then_some(usize::MAX)
            .or_else(|| a.iter().zip(b).position(|(x, y)| x.to_array().map(f64::to_bits) != y.to_array().map(f64::to_bits)))
    }

    /// Every sum of `a` has the bits of `b`'s, pass by pass; the slot terms of the pairs of
    /// sleepers from the first pass on, where there are sleepers (without, the one-thread pass
    /// leaves them unwritten; with, it writes those alone, `Sleepers::may_sleep`).
    fn assert_same_bits(a: &[Sums], b: &[Sums], what: &str) {
        assert_eq!(a.len(), b.len());
        for (step, (a, b)) in a.iter().zip(b).enumerate() {
            let at = format!("step {step}, {what}");
            assert_eq!(a.0, b.0, "statistics, {at}");
            assert_eq!(first_difference(&a.1, &b.1), None, "forces, {at}");
            assert_eq!(first_difference(&a.2, &b.2), None, "torques, {at}");
            for (name, x, y) in ["pair", "bed", "wall", "lid"].iter().zip(&a.3).zip(&b.3).map(|((n, x), y)| (n, x, y)) {
                assert_eq!(first_difference(x, y), None, "{name} histories, {at}");
            }
            assert!(step == 0 || a.4 == b.4, "slot terms, {at}");
            assert_eq!(first_difference(&a.5, &b.5), None, "fixed sums, {at}");
        }
    }

    /// The fused passes give the two passes' forces, torques, histories and slot terms bit for
    /// bit. Every contact evaluated (all awake, then with sleepers): one block of rows on one
    /// thread, or one block per thread on two and three, against the split pass with every grain
    /// owned, which writes every slot and gathers through the reverse index; the blocks share
    /// pairs, so the reactions gathered from earlier blocks count. Sleepers' contacts kept: one
    /// thread against two (pass 2), listed or not.
    #[test]
    fn the_fused_passes_sum_what_the_two_passes_do() {
        // Heights rising through six radii; two grains in three asleep.
        let slab = Slab::new(600, 11, 0.01, |i| RADIUS * (1.0 + 0.01 * i as f64), Vec::new(), |i| i % 3 != 0);
        let rows = &slab.lists.grains;
        let across = |cut: usize| (0..cut).flat_map(|i| rows.range(i)).filter(|&s| rows.index[s] as usize >= cut).count();
        let (half, third) = (block_split(&rows.start, 0, 600, 2), block_split(&rows.start, 0, 600, 3));
        assert!(across(half) > 20 && across(third) > 20, "{} and {} pairs across the blocks", across(half), across(third));
        let two_passes = slab.passes(1, 2, false, true);
        let written = |sums: &Sums| sums.4.iter().any(|t| *t != SlotTerm::default());
        assert!(written(&two_passes[0]), "the split pass writes the slots");
        for threads in [1, 2, 3] {
            let fused = slab.passes(threads, 2, false, false);
            assert!(fused[0].1.iter().any(|f| f.length() > 0.0), "some contact force");
            assert!(!written(&fused[0]), "{threads} thread(s): all awake, each reaction went straight to its grain");
            assert_same_bits(&fused, &two_passes, &format!("every contact evaluated, {threads} thread(s)"));
        }
        for listed in [false, true] {
            assert_same_bits(&slab.passes(1, 3, listed, false), &slab.passes(2, 3, listed, false), &format!("listed {listed}"));
        }
    }

    /// The lanes give the scalar pass's bits: every contact kind (grain pairs, hemispheres, the
    /// wall and the lid), all awake and with sleepers (every contact evaluated, then sleeping
    /// contacts kept, twice), on one and two threads, against the scalar pass
    /// (`Slab::passes` with `scalar`).
    #[test]
    fn the_lanes_give_the_scalar_pass_bits() {
        // From below the wall's reach to above the lid's, over a row of hemispheres; three
        // grains in five asleep.
        let (n, lz) = (800, 0.0045);
        let bed = (0..40).map(|b| DVec3::new(0.0005 * b as f64, 0.005, 0.0)).collect();
        let slab = Slab::new(n, 23, lz, |i| RADIUS * (0.9 + 0.0095 * i as f64), bed, |i| i % 5 > 1);
        let reference = slab.passes(1, 4, false, true);
        let touching = |h: &[DVec3]| h.iter().filter(|x| x.length() > 0.0).count();
        let [pairs, bed, wall, lid] = reference[0].3.each_ref().map(|h| touching(h));
        assert!(bed > 0 && wall > 0 && lid > 0, "{bed} bed, {wall} wall, {lid} lid contacts");
        assert!(reference[0].0.contacts > n as u64, "{} contacts", reference[0].0.contacts);
        // Listed pairs both touching and not, so that the lanes keep some and drop others.
        let listed = slab.lists.grains.index.len();
        assert!(pairs > n / 2 && pairs < listed * 9 / 10, "{pairs} of {listed} listed pairs touch");
        for threads in [1, 2] {
            assert_same_bits(&slab.passes(threads, 4, false, false), &reference, &format!("{threads} thread(s)"));
        }
    }

    /// A grain that `far_from_the_sides` lets skip the periodic image has no listed pair, grain
    /// or hemisphere, that needs one while every grain drifts by up to half the skin and wraps
    /// across the sides; the other rows' pairs do need it, some of them.
    #[test]
    fn grains_far_from_the_sides_need_no_image_until_the_lists_are_rebuilt() {
        let (n, skin) = (600, 0.4 * RADIUS);
        let periodic = PeriodicBox { lx: 0.02, ly: 0.01, lz: 0.01 };
        let mut rng = SplitMix64::new(5);
        let mut positions: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(rng.uniform() * periodic.lx, rng.uniform() * periodic.ly, RADIUS * (1.0 + 2.0 * rng.uniform())))
            .collect();
        let radii = vec![RADIUS; n];
        // A 20 × 10 grid of hemispheres 1 mm apart, covering the box.
        let centres: Vec<DVec3> = (0..200).map(|h| DVec3::new(1e-3 * (h % 20) as f64, 1e-3 * (h / 20) as f64, 0.0)).collect();
        let bed = BedGeometry { radii: vec![RADIUS; centres.len()], centres, max_radius: RADIUS };
        let mut lists = NeighbourLists::new(n, RADIUS, RADIUS, skin, &bed);
        lists.rebuild(&positions, &radii, &periodic, &bed).expect("lists");
        let grains = GrainArrays { positions: &positions, velocities: &[], angular_velocities: &[], radii: &radii };
        let mut interior = Vec::new();
        far_from_the_sides(&grains, &bed, &periodic, skin, &mut interior);
        let inside = interior.iter().filter(|&&f| f).count();
        assert!(inside > n / 2 && inside < n, "{inside} of {n} grains far from the sides");
        // Each grain drifts in the plane by just under half the skin in all, over ten steps.
        let steps = 10;
        let drift: Vec<DVec3> = (0..n)
            .map(|_| {
                let a = std::f64::consts::TAU * rng.uniform();
                DVec3::new(a.cos(), a.sin(), 0.0) * (0.4999 * skin / steps as f64)
            })
            .collect();
        let (mut checked, mut imaged) = (0, 0);
        for _ in 0..steps {
            for (p, d) in positions.iter_mut().zip(&drift) {
                *p = periodic.wrap(*p + *d);
            }
            for i in 0..n {
                let pairs = lists.grains.row(i).0.iter().map(|&j| positions[i] - positions[j as usize]);
                let hemispheres = lists.bed.row(i).0.iter().map(|&h| positions[i] - bed.centres[h as usize]);
                for d in pairs.chain(hemispheres) {
                    let needs_image = periodic.minimum_image(d) != d;
                    if interior[i] {
                        assert!(!needs_image, "grain {i}, far from the sides, has a pair {d:?} across one");
                        checked += 1;
                    } else {
                        imaged += needs_image as usize;
                    }
                }
            }
        }
        assert!(checked > 10 * n && imaged > 100, "{checked} pairs checked, {imaged} imaged");
    }

    /// Both ways of marking mark the same grains, and list them in the same order, for any
    /// share of grains awake and whichever way the last call took.
    #[test]
    fn every_way_of_marking_marks_the_same_grains() {
        let (n, radius) = (600, 0.5e-3);
        let periodic = PeriodicBox { lx: 0.02, ly: 0.01, lz: 0.01 };
        let mut rng = SplitMix64::new(7);
        let positions: Vec<DVec3> =
            (0..n).map(|_| DVec3::new(rng.uniform() * periodic.lx, rng.uniform() * periodic.ly, 12.0 * radius * rng.uniform())).collect();
        let radii = vec![radius; n];
        let bed = BedGeometry::default();
        let mut lists = NeighbourLists::new(n, radius, radius, 0.4 * radius, &bed);
        lists.rebuild(&positions, &radii, &periodic, &bed).expect("lists");
        assert!(lists.grains.index.len() > n, "a dense enough packing: {} pairs", lists.grains.index.len());
        let (mut flags, mut dense, mut sparse, mut around) = (Vec::new(), vec![false; n], vec![false; n], vec![false; n]);
        let (mut dense_marked, mut sparse_marked, mut around_marked) = (Vec::new(), Vec::new(), Vec::new());
        // (Under 600 / 16 marks, marking from the awake grains sorts its list; above, it reads
        // the marks in order: 0.005 takes the first way, the others the second.)
        for share in [0.0, 0.005, 0.02, 0.1, 0.3, 0.02, 0.6, 0.95, 1.0, 0.99, 0.005, 0.05] {
            let awake: Vec<u32> = (0..n as u32).filter(|_| rng.uniform() < share).collect();
            mark_every_row(&lists, &awake, &mut flags, &mut dense, &mut dense_marked);
            mark_from_awake(&lists, &awake, &mut sparse, &mut sparse_marked);
            mark_around_sleepers(&lists, &awake, &mut flags, &mut around, &mut around_marked);
            assert_eq!(dense, sparse, "share {share}");
            assert_eq!(dense_marked, sparse_marked, "share {share}");
            assert_eq!(around, sparse, "share {share}");
            assert_eq!(around_marked, sparse_marked, "share {share}");
            let sleepers = n - awake.len();
            assert!(share < 0.9 || (sleepers > 0 || share == 1.0) && sleepers * FEW_SLEEPERS <= n, "share {share}: {sleepers} asleep");
            assert!(share != 0.005 || (0 < sparse_marked.len() && 16 * sparse_marked.len() < n), "{} marked", sparse_marked.len());
            let expected = (0..n).filter(|&i| dense[i]).count();
            assert!(
                expected >= awake.len() && (share == 0.0 || share == 1.0 || expected > awake.len()),
                "share {share}: {expected} marked"
            );
            // The next call starts from the other one's marks.
            std::mem::swap(&mut dense, &mut sparse);
            std::mem::swap(&mut dense_marked, &mut sparse_marked);
        }
    }

    /// `mark_disturbed` call after call, as grains wake and fall asleep a few at a time, many
    /// at once, while few are awake, and across a rebuild of the lists: each call marks what a
    /// pass over every row marks, and most of the calls with few changes follow on.
    #[test]
    fn marking_call_after_call_marks_what_marking_anew_does() {
        let (n, radius) = (600, 0.5e-3);
        let periodic = PeriodicBox { lx: 0.02, ly: 0.01, lz: 0.01 };
        let mut rng = SplitMix64::new(13);
        let mut positions: Vec<DVec3> =
            (0..n).map(|_| DVec3::new(rng.uniform() * periodic.lx, rng.uniform() * periodic.ly, 12.0 * radius * rng.uniform())).collect();
        let radii = vec![radius; n];
        let bed = BedGeometry::default();
        let mut lists = NeighbourLists::new(n, radius, radius, 0.4 * radius, &bed);
        lists.rebuild(&positions, &radii, &periodic, &bed).expect("lists");
        let mut awake_flags: Vec<bool> = (0..n).map(|_| rng.uniform() < 0.6).collect();
        let (mut marking, mut disturbed, mut marked) = (Marking::default(), vec![false; n], Vec::new());
        let (mut flags, mut expected, mut expected_marked) = (Vec::new(), vec![false; n], Vec::new());
        let mut followed = 0;
        for call in 0..120 {
            // Turn a few grains (a hundred at call 40; call 60 to 70 with few awake).
            let turned = if call == 40 { 100 } else { 1 + (rng.uniform() * 8.0) as usize };
            for _ in 0..turned {
                let g = (rng.uniform() * n as f64) as usize % n;
                awake_flags[g] = !awake_flags[g];
            }
            let share = if (60..70).contains(&call) { 0.1 } else { 1.0 };
            let awake: Vec<u32> = (0..n as u32).filter(|&i| awake_flags[i as usize] && (share == 1.0 || i % 10 == 0)).collect();
            if call == 90 {
                for x in positions.iter_mut() {
                    x.x = (x.x + 0.3 * radius).rem_euclid(periodic.lx);
                }
                lists.rebuild(&positions, &radii, &periodic, &bed).expect("lists");
            }
            let follows = marking.key == Some((lists.generation(), n)) && awake.len() * DENSE_MARKING >= n;
            mark_disturbed(&lists, &awake, &mut marking, &mut disturbed, &mut marked);
            followed += (follows && marking.changed.len() * FOLLOW_ON <= n) as usize;
            mark_every_row(&lists, &awake, &mut flags, &mut expected, &mut expected_marked);
            assert_eq!(disturbed, expected, "call {call}");
            assert_eq!(marked, expected_marked, "call {call}");
        }
        assert!(followed > 80, "{followed} of 120 calls followed on");
    }
}
