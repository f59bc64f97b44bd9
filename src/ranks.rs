//! The processes of a run (issue 13): one, or several started by `mpirun -np N bedload ...`
//! in a build with the `mpi` feature. Every collective here moves plain f64 values in rank
//! order, so what a rank receives does not depend on timing, and a run gives the same bits on
//! any number of ranks. Without the feature, or outside `mpirun`, there is one rank and every
//! collective is a copy.
//!
//! MPI is initialised by `bedload`'s `main` with `MPI_THREAD_SERIALIZED`: the calls are made
//! by one thread at a time, but not always the main one (a run's systems execute inside its
//! rayon pool).

/// This process's place among the ranks of the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ranks {
    /// This rank, 0 ≤ rank < size.
    pub rank: usize,
    /// How many ranks the run has.
    pub size: usize,
}

impl Ranks {
    /// One process alone.
    pub const SINGLE: Ranks = Ranks { rank: 0, size: 1 };

    /// The ranks of MPI's world when MPI has been initialised, else a single process.
    pub fn world() -> Ranks {
        #[cfg(feature = "mpi")]
        if mpi::environment::is_initialized() {
            use mpi::traits::Communicator;
            let world = mpi::topology::SimpleCommunicator::world();
            return Ranks { rank: world.rank() as usize, size: world.size() as usize };
        }
        Ranks::SINGLE
    }

    /// Rank 0, the one that writes files and talks to the terminal.
    pub fn is_root(&self) -> bool {
        self.rank == 0
    }

    /// The contiguous share of `items` things that rank `r` takes: the first `items % size`
    /// ranks take one more than the others.
    pub fn share(&self, items: usize, r: usize) -> std::ops::Range<usize> {
        let (base, extra) = (items / self.size, items % self.size);
        let start = r * base + r.min(extra);
        start..start + base + usize::from(r < extra)
    }

    /// MPI_Alltoallv: `send` holds, one after another, `to.of(r)` values for each rank r;
    /// `recv` gets `from.of(r)` values from each rank r, in rank order.
    pub fn all_to_all(&self, send: &[f64], to: &Counts, recv: &mut [f64], from: &Counts) {
        if self.size == 1 {
            recv[..to.total].copy_from_slice(&send[..to.total]);
        } else {
            backend::all_to_all(&send[..to.total], to, &mut recv[..from.total], from);
        }
    }

    /// MPI_Allgatherv: every rank's `local` (`counts.of(r)` values from rank r) into `all`, in
    /// rank order.
    pub fn all_gather(&self, local: &[f64], all: &mut [f64], counts: &Counts) {
        if self.size == 1 {
            all[..local.len()].copy_from_slice(local);
        } else {
            backend::all_gather(local, &mut all[..counts.total], counts);
        }
    }

    /// MPI_Bcast of `values` from rank `root`.
    pub fn broadcast(&self, root: usize, values: &mut [f64]) {
        if self.size > 1 {
            backend::broadcast(root, values);
        }
    }

    /// Broadcast of a text from rank `root` (a failure's message).
    pub fn broadcast_text(&self, root: usize, text: &mut String) {
        if self.size == 1 {
            return;
        }
        let mut length = [text.len() as f64];
        self.broadcast(root, &mut length);
        let mut bytes: Vec<f64> = text.bytes().map(f64::from).collect();
        bytes.resize(length[0] as usize, 0.0);
        self.broadcast(root, &mut bytes);
        *text = String::from_utf8_lossy(&bytes.iter().map(|&b| b as u8).collect::<Vec<_>>()).into_owned();
    }

    /// The largest of every rank's `value`: how the ranks agree on whether to stop.
    pub fn max(&self, value: u64) -> u64 {
        if self.size == 1 {
            value
        } else {
            backend::max(value)
        }
    }
}

#[cfg(feature = "mpi")]
mod backend {
    use super::Counts;
    use mpi::collective::SystemOperation;
    use mpi::datatype::{Partition, PartitionMut};
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::{Communicator, CommunicatorCollectives, Root};

    pub fn all_to_all(send: &[f64], to: &Counts, recv: &mut [f64], from: &Counts) {
        SimpleCommunicator::world().all_to_all_varcount_into(
            &Partition::new(send, &to.counts[..], &to.starts[..]),
            &mut PartitionMut::new(recv, &from.counts[..], &from.starts[..]),
        );
    }

    pub fn all_gather(local: &[f64], all: &mut [f64], counts: &Counts) {
        SimpleCommunicator::world().all_gather_varcount_into(local, &mut PartitionMut::new(all, &counts.counts[..], &counts.starts[..]));
    }

    pub fn broadcast(root: usize, values: &mut [f64]) {
        SimpleCommunicator::world().process_at_rank(root as i32).broadcast_into(values);
    }

    pub fn max(value: u64) -> u64 {
        let mut largest = 0u64;
        SimpleCommunicator::world().all_reduce_into(&value, &mut largest, SystemOperation::max());
        largest
    }
}

/// Without the `mpi` feature there is one rank, and these are never reached.
#[cfg(not(feature = "mpi"))]
mod backend {
    use super::Counts;
    const ONE_RANK: &str = "several ranks need a build with the mpi feature";

    pub fn all_to_all(_: &[f64], _: &Counts, _: &mut [f64], _: &Counts) {
        unreachable!("{ONE_RANK}")
    }

    pub fn all_gather(_: &[f64], _: &mut [f64], _: &Counts) {
        unreachable!("{ONE_RANK}")
    }

    pub fn broadcast(_: usize, _: &mut [f64]) {
        unreachable!("{ONE_RANK}")
    }

    pub fn max(_: u64) -> u64 {
        unreachable!("{ONE_RANK}")
    }
}

/// How many values a collective moves to or from each rank, and where each rank's start in
/// the buffer (MPI's counts and displacements), computed once for a layout that repeats.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    counts: Vec<i32>,
    starts: Vec<i32>,
    /// All the values.
    pub total: usize,
}

impl Counts {
    /// The layout of `counts[r]` values per rank r, one rank after another.
    pub fn new(counts: impl IntoIterator<Item = usize>) -> Counts {
        let counts: Vec<i32> = counts.into_iter().map(|n| i32::try_from(n).expect("an MPI message of fewer than 2³¹ values")).collect();
        let starts = counts.iter().scan(0i32, |at, &n| Some(std::mem::replace(at, *at + n))).collect();
        let total = counts.iter().map(|&n| n as usize).sum();
        Counts { counts, starts, total }
    }

    /// The values of rank r.
    pub fn of(&self, r: usize) -> std::ops::Range<usize> {
        self.starts[r] as usize..(self.starts[r] + self.counts[r]) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_items_in_order() {
        for size in 1..6 {
            for items in 0..20 {
                let ranks = Ranks { rank: 0, size };
                let mut next = 0;
                for r in 0..size {
                    let s = ranks.share(items, r);
                    assert_eq!(s.start, next);
                    assert!(s.len() == items / size || s.len() == items / size + 1);
                    next = s.end;
                }
                assert_eq!(next, items);
            }
        }
    }
}
