//! `gpc evolve --mpi`: the part this process plays in an MPI job (rank 0 runs the GA, the
//! others simulate), and how a distributed run ends: MPI finalised after success, the whole
//! job aborted with status 2 after a lost rank or an error on a worker, since the other ranks
//! would otherwise wait for it forever.

use anyhow::{bail, Result};
use gpc::evolve::distrib::{self, Farm};
use std::process::ExitCode;

/// Where this process stands.
pub enum Job {
    /// No MPI: the run evaluates on this process's threads.
    Alone,
    /// A worker rank that served its run: nothing more to do.
    #[cfg(feature = "mpi")]
    Served,
    /// Rank 0 of an MPI job, with a farm of the other ranks (none in a job of one, which is
    /// then the plain run).
    #[cfg(feature = "mpi")]
    Master {
        farm: Option<Box<dyn Farm>>,
        session: distrib::mpi::Session,
    },
}

/// Joins the MPI job this process was started in, if `--mpi` says so or the launcher
/// started several processes; a worker rank serves rank 0 before this returns.
pub fn join(mpi: bool, timeout: f64) -> Result<Job> {
    if !(timeout.is_finite() && timeout > 0.0) {
        bail!("--mpi-timeout must be a positive number of seconds");
    }
    let launched = distrib::launched_size().filter(|&n| n > 1);
    if !mpi && launched.is_none() {
        return Ok(Job::Alone);
    }
    start(launched, std::time::Duration::from_secs_f64(timeout))
}

/// Runs `body` (the run, given the farm if there is one) as this process's part of `job`.
pub fn run_in(
    job: Job,
    body: impl FnOnce(Option<Box<dyn Farm>>) -> Result<ExitCode>,
) -> Result<ExitCode> {
    match job {
        Job::Alone => body(None),
        #[cfg(feature = "mpi")]
        Job::Served => Ok(ExitCode::SUCCESS),
        #[cfg(feature = "mpi")]
        Job::Master { farm, session } => match body(farm) {
            // The farm was dropped with the run, which told the workers to stop.
            Ok(code) => {
                drop(session);
                Ok(code)
            }
            // A rank that failed may never take part in finalising again, and a Stop sent
            // to the others need not leave this process before it exits (MPI progresses
            // sends only inside MPI calls), so a worker could wait for rank 0 forever: rank 0
            // reports the failure, then ends the whole job.
            Err(e) if lost_rank(&e) => {
                gpc::note!("error: {e:#}");
                session.abort(2)
            }
            Err(e) => {
                drop(session);
                Err(e)
            }
        },
    }
}

#[cfg(not(feature = "mpi"))]
fn start(launched: Option<usize>, _timeout: std::time::Duration) -> Result<Job> {
    let why = match launched {
        Some(n) => format!("it was started as one of {n} MPI processes"),
        None => "--mpi was given".to_string(),
    };
    bail!(
        "{why}, but this gpc was built without MPI: build it with `cargo build --release \
         --features mpi` (needs an MPI library, mpicc and libclang)"
    )
}

#[cfg(feature = "mpi")]
fn start(_launched: Option<usize>, timeout: std::time::Duration) -> Result<Job> {
    use distrib::Transport as _;
    let (session, mut t) = distrib::mpi::init()?;
    let rank = t.rank();
    if rank == 0 {
        let farm: Option<Box<dyn Farm>> = if t.size() > 1 {
            Some(Box::new(distrib::Master::new(t, timeout)))
        } else {
            None
        };
        return Ok(Job::Master { farm, session });
    }
    match distrib::serve(&mut t) {
        Ok(()) => {
            drop(t);
            drop(session);
            Ok(Job::Served)
        }
        Err(e) => {
            gpc::note!("error: rank {rank}: {e}");
            session.abort(2)
        }
    }
}

/// Whether `e` is a farm failure, after which some rank may be gone.
#[cfg(feature = "mpi")]
fn lost_rank(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        matches!(
            c.downcast_ref::<gpc::evolve::EvolveError>(),
            Some(gpc::evolve::EvolveError::Farm { .. })
        )
    })
}
