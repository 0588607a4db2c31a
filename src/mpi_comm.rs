//! MPI ranks (the `mpi` cargo feature, rsmpi on the system's MPI, e.g. OpenMPI): the
//! solver's [`Comm`] as `MPI_Alltoallv` on `MPI_COMM_WORLD`.
//!
//! `runup run` and `runup resume` start MPI only when launched by an MPI launcher (`mpirun`,
//! `srun`: the environment names a world size), so the same binary runs alone as well. MPI's
//! default error handler stays in force: an MPI error, or a rank that dies, aborts the job
//! (mpirun names the rank and the signal); the last checkpoint, written by rank 0 through a
//! temporary file and a rename, is never half-written.

use anyhow::{bail, Result};
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;
use runup_solver::Comm;

/// MPI stays initialised while this lives (dropping it finalises MPI).
pub struct Mpi {
    _universe: mpi::environment::Universe,
}

/// `MPI_COMM_WORLD` as the solver's [`Comm`].
pub struct MpiComm {
    world: SimpleCommunicator,
    rank: usize,
    size: usize,
}

// SAFETY: MPI is initialised with MPI_THREAD_SERIALIZED (checked in `init`): any thread may
// call MPI as long as no two do so at once. A communicator is moved to the one thread that
// steps the solver and used only there.
unsafe impl Send for MpiComm {}

/// Whether an MPI launcher started this process (Open MPI, MPICH/Hydra, Slurm's PMI/PMIx).
pub fn launched() -> bool {
    [
        "OMPI_COMM_WORLD_SIZE",
        "PMI_SIZE",
        "PMIX_RANK",
        "MPI_LOCALNRANKS",
    ]
    .iter()
    .any(|v| std::env::var_os(v).is_some())
}

/// Starts MPI when launched by an MPI launcher with more than one rank: the guard and this
/// rank's communicator. None when not launched so, or launched on one rank.
pub fn init() -> Result<Option<(Mpi, MpiComm)>> {
    if !launched() {
        return Ok(None);
    }
    let Some((universe, threading)) = mpi::initialize_with_threading(mpi::Threading::Serialized)
    else {
        bail!("MPI could not be initialised (MPI_Init_thread failed or ran twice)");
    };
    if threading < mpi::Threading::Serialized {
        bail!(
            "this MPI library provides thread level {threading:?}; runup needs at least \
             MPI_THREAD_SERIALIZED (its solver thread makes the MPI calls)"
        );
    }
    let world = universe.world();
    let (rank, size) = (world.rank() as usize, world.size() as usize);
    if size == 1 {
        return Ok(None);
    }
    Ok(Some((
        Mpi {
            _universe: universe,
        },
        MpiComm { world, rank, size },
    )))
}

fn count(n: usize) -> Count {
    Count::try_from(n).unwrap_or_else(|_| {
        panic!("an exchange of {n} bytes exceeds MPI's 2^31 count: use more ranks")
    })
}

fn displacements(counts: &[Count]) -> Vec<Count> {
    let mut at = 0;
    counts
        .iter()
        .map(|&c| {
            let d = at;
            at += c;
            d
        })
        .collect()
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn all_to_all(&mut self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(out.len(), self.size, "all_to_all: one buffer per rank");
        let send_counts: Vec<Count> = out.iter().map(|b| count(b.len())).collect();
        let mut recv_counts = vec![0 as Count; self.size];
        self.world
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let (send_displs, recv_displs) = (displacements(&send_counts), displacements(&recv_counts));
        // One spare byte each: an empty Vec's dangling pointer is 0x1, which Open MPI reads
        // as MPI_IN_PLACE.
        let mut flat = out.concat();
        flat.push(0);
        let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0u8; total + 1];
        {
            let send = Partition::new(&flat[..], &send_counts[..], &send_displs[..]);
            let mut recv = PartitionMut::new(&mut buf[..], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&send, &mut recv);
        }
        recv_counts
            .iter()
            .zip(&recv_displs)
            .map(|(&c, &d)| buf[d as usize..(d + c) as usize].to_vec())
            .collect()
    }
}
