//! The farm's [`Transport`] over MPI (`--features mpi`): byte messages between the ranks of
//! `MPI_COMM_WORLD`. Sends never block, so two ranks sending to each other at once (rank 0
//! dealing work while a worker returns results) cannot deadlock on messages past the eager
//! limit.

use super::{FarmError, Transport};
use mpi::environment::Universe;
use mpi::point_to_point::{Destination, MatchedReceiveVec, Source};
use mpi::request::{Request, StaticScope};
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::Threading;

/// The MPI environment of this process. Dropping it finalises MPI, which every rank must do
/// once its messages are delivered; a rank that cannot go on calls [`Session::abort`]
/// instead, which ends every rank of the job.
pub struct Session {
    universe: Universe,
}

impl Session {
    /// Ends the whole job with `code` (MPI_Abort): what a run does after a rank failed, since
    /// finalising would wait for ranks that may never answer.
    pub fn abort(&self, code: i32) -> ! {
        self.universe.world().abort(code)
    }
}

/// Starts MPI (serialised threading: the transport is used from one thread at a time, not
/// always the same one) and returns the session and this rank's transport.
pub fn init() -> Result<(Session, MpiTransport), FarmError> {
    let fail = |message: String| FarmError::Transport { rank: 0, message };
    let (universe, threading) = mpi::initialize_with_threading(Threading::Serialized)
        .ok_or_else(|| fail("MPI was initialised already".into()))?;
    if !matches!(threading, Threading::Serialized | Threading::Multiple) {
        return Err(fail(format!(
            "the MPI library offers {threading:?} threading; gpc needs at least Serialized"
        )));
    }
    let world = universe.world();
    Ok((
        Session { universe },
        MpiTransport {
            world,
            pending: Vec::new(),
        },
    ))
}

/// One rank's end of `MPI_COMM_WORLD`.
pub struct MpiTransport {
    world: SimpleCommunicator,
    /// Sends not yet complete, with the buffers they read (freed once complete).
    pending: Vec<Pending>,
}

struct Pending {
    request: Request<'static, [u8], StaticScope>,
    buffer: *mut [u8],
}

// SAFETY: MPI runs with at least MPI_THREAD_SERIALIZED, and a transport is only ever used by
// one thread at a time (rank 0's behind the farm's mutex, a worker's on its main thread); the
// buffers of pending sends are owned by the transport alone.
unsafe impl Send for MpiTransport {}

impl MpiTransport {
    /// Frees the buffers of the sends that have completed.
    fn reap(&mut self) {
        let mut left = Vec::with_capacity(self.pending.len());
        for p in self.pending.drain(..) {
            match p.request.test() {
                // SAFETY: the buffer came from `Box::leak` in `send`, and MPI is done with it.
                Ok(_) => drop(unsafe { Box::from_raw(p.buffer) }),
                Err(request) => left.push(Pending {
                    request,
                    buffer: p.buffer,
                }),
            }
        }
        self.pending = left;
    }
}

impl Drop for MpiTransport {
    /// Sends still pending go unfinished: their ranks may be dead, and the process is about
    /// to end (or abort the job), which reclaims their buffers.
    fn drop(&mut self) {
        for p in self.pending.drain(..) {
            std::mem::forget(p.request);
        }
    }
}

impl Transport for MpiTransport {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn send(&mut self, to: usize, bytes: Vec<u8>) -> Result<(), FarmError> {
        if to >= self.size() {
            return Err(FarmError::Transport {
                rank: to,
                message: format!("no such rank (the job has {})", self.size()),
            });
        }
        self.reap();
        let buffer: &'static mut [u8] = Box::leak(bytes.into_boxed_slice());
        let raw: *mut [u8] = buffer;
        // SAFETY: `raw` stays valid until the send completes and `reap` or `flush` frees it.
        let shared: &'static [u8] = unsafe { &*raw };
        let request = self
            .world
            .process_at_rank(to as i32)
            .immediate_send(StaticScope, shared);
        self.pending.push(Pending {
            request,
            buffer: raw,
        });
        Ok(())
    }

    fn try_recv(&mut self) -> Result<Option<(usize, Vec<u8>)>, FarmError> {
        self.reap();
        Ok(self
            .world
            .any_process()
            .immediate_matched_probe()
            .map(|probed| {
                let (bytes, status) = probed.matched_receive_vec::<u8>();
                (status.source_rank() as usize, bytes)
            }))
    }

    fn flush(&mut self) -> Result<(), FarmError> {
        for p in self.pending.drain(..) {
            p.request.wait_without_status();
            // SAFETY: as in `reap`: the send has completed.
            drop(unsafe { Box::from_raw(p.buffer) });
        }
        Ok(())
    }
}
