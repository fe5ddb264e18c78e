//! Distributed evaluation: rank 0 runs the GA and farms each generation's episodes (tree ×
//! map) out to worker processes, in chunks balanced as they finish, and gathers the summaries
//! back into the order of the one-process run, so a run's results do not depend on how many
//! processes computed them. The protocol is independent of MPI: it runs over any
//! [`Transport`]; MPI's (`--features mpi`) is [`mpi`]. See docs/cluster.md.

pub mod master;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod wire;
pub mod worker;

pub use master::{FarmStats, Master};
pub use worker::serve;

use crate::gp::ga::Evaluator;
use std::path::Path;
use std::time::Duration;

/// How often a busy worker says it is alive.
pub const HEARTBEAT: Duration = Duration::from_secs(1);

/// How long rank 0 waits for a word from a worker that holds work, by default.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(60);

/// An evaluator whose episodes are simulated by other processes.
pub trait Farm: Evaluator + Send {
    /// Gets the farm ready for the run in `dir`: rank 0 and every worker build the evaluator
    /// of its effective experiment; trees go out as tree files (with `template`'s frozen parts
    /// marked). Fails if a worker cannot, or would simulate a different set-up.
    fn attach(&mut self, dir: &Path, template: Option<&str>) -> Result<(), FarmError>;

    /// What stopped the farm, if anything did. Once it is set, every result the farm gave
    /// since is void (placeholders), and the GA that received them must be dropped unsaved.
    fn failure(&self) -> Option<FarmError>;

    /// Counters of the work farmed out so far.
    fn stats(&self) -> FarmStats;
}

/// Why farmed-out evaluation stopped. Each names the rank concerned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FarmError {
    #[error(
        "rank {rank} stopped answering: nothing from it for {secs:.0} s while {during} (a \
         process that died, hangs or cannot be reached)"
    )]
    Silent {
        rank: usize,
        secs: f64,
        during: String,
    },
    #[error("rank {rank}: {message}")]
    Worker { rank: usize, message: String },
    #[error(
        "rank {rank} sent a message rank 0 cannot read ({message}); do all ranks run the same gpc?"
    )]
    Protocol { rank: usize, message: String },
    #[error("rank {rank} would simulate a different set-up than rank 0: {what}")]
    Mismatch { rank: usize, what: String },
    #[error("rank {rank}: {message}")]
    Transport { rank: usize, message: String },
}

impl FarmError {
    /// The rank concerned.
    pub fn rank(&self) -> usize {
        match self {
            FarmError::Silent { rank, .. }
            | FarmError::Worker { rank, .. }
            | FarmError::Protocol { rank, .. }
            | FarmError::Mismatch { rank, .. }
            | FarmError::Transport { rank, .. } => *rank,
        }
    }
}

/// How ranks exchange messages: byte strings, delivered in order between any two ranks.
/// Rank 0 is the master; the others are workers.
pub trait Transport: Send {
    fn rank(&self) -> usize;
    fn size(&self) -> usize;
    /// Sends `bytes` to rank `to` without waiting for it to receive them.
    fn send(&mut self, to: usize, bytes: Vec<u8>) -> Result<(), FarmError>;
    /// A message that has arrived, with its sender's rank, without waiting.
    fn try_recv(&mut self) -> Result<Option<(usize, Vec<u8>)>, FarmError>;
    /// Waits until every message sent has left this process.
    fn flush(&mut self) -> Result<(), FarmError>;
}

/// The number of processes of the MPI job this process was started in, from the launcher's
/// environment (Open MPI's `mpirun`, or a PMI launcher such as MPICH's or Slurm's), if any.
pub fn launched_size() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.trim().parse().ok())
}

/// Waiting between polls for messages: short at first (a reply is usually close), growing to
/// a millisecond so that an idle rank leaves its core to the ranks that compute.
struct Backoff(Duration);

impl Backoff {
    const MIN: Duration = Duration::from_micros(20);
    const MAX: Duration = Duration::from_millis(1);

    fn new() -> Backoff {
        Backoff(Self::MIN)
    }

    fn reset(&mut self) {
        self.0 = Self::MIN;
    }

    fn wait(&mut self) {
        std::thread::sleep(self.0);
        self.0 = (self.0 * 2).min(Self::MAX);
    }
}
