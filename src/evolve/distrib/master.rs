//! Rank 0's side of the farm: an [`Evaluator`] that splits each batch of trees into episodes
//! (tree × map), deals them to the workers in shrinking chunks as they finish (guided
//! self-scheduling weighted by each worker's threads, two chunks in flight per worker), puts
//! every summary back in its place, and watches for workers that fall silent.

use super::wire::{Done, Msg, Work};
use super::{Backoff, Farm, FarmError, Transport, HEARTBEAT};
use crate::evolve::run::run_evaluator;
use crate::evolve::{RunDir, SimEvaluator};
use crate::files::tree_file::{self, TreeMeta};
use crate::fitness::EpisodeSummary;
use crate::gp::ga::Evaluator;
use crate::tree::Tree;
use std::collections::VecDeque;
use std::path::Path;
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

/// Chunks a worker holds at once: while it computes one, the next is already there.
const CREDITS: usize = 2;

/// A chunk is 1/GUIDE of the worker's share of what is left, so chunks shrink as the batch
/// drains and the last ones, small, even out the workers' finishing times.
const GUIDE: u64 = 2;

/// The farm's master end over a transport.
pub struct Master<T: Transport> {
    state: Mutex<State<T>>,
}

struct State<T> {
    t: T,
    timeout: Duration,
    /// Threads of each worker (rank `i + 1`), once attached.
    threads: Vec<usize>,
    run: Option<RunSetup>,
    batch: u64,
    failure: Option<FarmError>,
    stats: FarmStats,
}

struct RunSetup {
    /// Rank 0's own evaluator of the run: the grammar trees are written in, the maps of each
    /// generation.
    eval: SimEvaluator,
    template: Option<String>,
}

/// What the farm has done, for the summary a run prints and for the benchmark in
/// docs/cluster.md.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FarmStats {
    pub workers: usize,
    /// Threads of all workers together.
    pub threads: usize,
    pub batches: u64,
    pub episodes: u64,
    pub chunks: u64,
    /// Bytes of work sent and of results received.
    pub bytes_out: u64,
    pub bytes_in: u64,
    /// Seconds from each batch's first chunk out to its last result in, summed.
    pub batch_seconds: f64,
    /// Seconds the workers spent simulating, summed over chunks.
    pub busy_seconds: f64,
    /// Seconds rank 0 spent writing, sending, receiving and reading messages.
    pub message_seconds: f64,
}

impl std::fmt::Display for FarmStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let per = |x: f64| x / self.episodes.max(1) as f64;
        write!(
            f,
            "{} workers ({} threads): {} episodes in {} chunks, {:.0} B out and {:.0} B back \
             per episode, {:.1} µs of rank 0's time per episode on messages, workers busy {:.0}% \
             of the batches' time",
            self.workers,
            self.threads,
            self.episodes,
            self.chunks,
            per(self.bytes_out as f64),
            per(self.bytes_in as f64),
            per(self.message_seconds) * 1e6,
            100.0 * self.busy_seconds / (self.batch_seconds * self.threads.max(1) as f64).max(1e-9)
        )
    }
}

/// A chunk out at a worker.
#[derive(Clone, Copy)]
struct Chunk {
    start: u64,
    end: u64,
}

/// Where a batch stands.
struct Batch {
    id: u64,
    generation: u64,
    maps: u64,
    texts: Vec<String>,
    next: u64,
    total: u64,
    held: Vec<VecDeque<Chunk>>,
    heard: Vec<Instant>,
    out: Vec<Option<EpisodeSummary>>,
    filled: u64,
}

impl<T: Transport> Master<T> {
    /// The master over `t` (rank 0 of it); a worker holding work that says nothing for
    /// `timeout` is taken for lost.
    pub fn new(t: T, timeout: Duration) -> Master<T> {
        Master {
            state: Mutex::new(State {
                t,
                timeout: timeout.max(HEARTBEAT * 3),
                threads: Vec::new(),
                run: None,
                batch: 0,
                failure: None,
                stats: FarmStats::default(),
            }),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State<T>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl<T: Transport> Evaluator for Master<T> {
    fn evaluate(&self, tree: &Tree, generation: u64) -> Vec<EpisodeSummary> {
        self.evaluate_all(std::slice::from_ref(tree), generation)
            .pop()
            .unwrap_or_default()
    }

    fn varies_by_generation(&self) -> bool {
        let s = self.lock();
        s.run
            .as_ref()
            .is_some_and(|r| r.eval.varies_by_generation())
    }

    fn evaluate_all(&self, trees: &[Tree], generation: u64) -> Vec<Vec<EpisodeSummary>> {
        let mut s = self.lock();
        if s.failure.is_none() {
            match s.run_batch(trees, generation) {
                Ok(r) => return r,
                Err(e) => s.failure = Some(e),
            }
        }
        vec![Vec::new(); trees.len()]
    }
}

impl<T: Transport> Farm for Master<T> {
    fn attach(&mut self, dir: &Path, template: Option<&str>) -> Result<(), FarmError> {
        let s = self.state.get_mut().unwrap_or_else(PoisonError::into_inner);
        let r = s.attach(dir, template);
        if let Err(e) = &r {
            s.failure = Some(e.clone());
        }
        r
    }

    fn failure(&self) -> Option<FarmError> {
        self.lock().failure.clone()
    }

    fn stats(&self) -> FarmStats {
        self.lock().stats.clone()
    }
}

impl<T: Transport> Drop for Master<T> {
    /// Tells every worker to stop. After a failure the rank that failed is left out and
    /// nothing waits for delivery: it may never receive again.
    fn drop(&mut self) {
        let s = self.state.get_mut().unwrap_or_else(PoisonError::into_inner);
        let failed = s.failure.as_ref().map(FarmError::rank);
        for rank in (1..s.t.size()).filter(|&r| Some(r) != failed) {
            let _ = s.t.send(rank, Msg::Stop.encode());
        }
        if failed.is_none() {
            let _ = s.t.flush();
        }
    }
}

impl<T: Transport> State<T> {
    fn workers(&self) -> usize {
        self.t.size().saturating_sub(1)
    }

    fn attach(&mut self, dir: &Path, template: Option<&str>) -> Result<(), FarmError> {
        let local_err = |message: String| FarmError::Worker { rank: 0, message };
        let local = run_evaluator(&RunDir::new(dir)).map_err(|e| local_err(e.to_string()))?;
        let abs =
            std::path::absolute(dir).map_err(|e| local_err(format!("{}: {e}", dir.display())))?;
        let text = abs.to_str().ok_or_else(|| {
            local_err(format!(
                "{}: a distributed run needs a run directory whose path is UTF-8",
                abs.display()
            ))
        })?;
        for rank in 1..self.t.size() {
            self.send(rank, &Msg::Setup { dir: text.into() })?;
        }
        let mut threads: Vec<Option<usize>> = vec![None; self.workers()];
        let started = Instant::now();
        let mut backoff = Backoff::new();
        while let Some(missing) = threads.iter().position(Option::is_none) {
            let Some((rank, msg)) = self.recv()? else {
                if started.elapsed() > self.timeout {
                    return Err(FarmError::Silent {
                        rank: missing + 1,
                        secs: started.elapsed().as_secs_f64(),
                        during: "it was to read the run directory".into(),
                    });
                }
                backoff.wait();
                continue;
            };
            backoff.reset();
            match msg {
                Msg::Ready {
                    version,
                    threads: n,
                    maps,
                    digest,
                } => {
                    let mismatch = |what: String| FarmError::Mismatch { rank, what };
                    let ours = tree_file::gpc_version();
                    if version != ours {
                        return Err(mismatch(format!("it runs {version}, rank 0 runs {ours}")));
                    }
                    if maps as usize != local.maps().len() || digest != local.digest() {
                        return Err(mismatch(format!(
                            "it reads {maps} maps from {text} with digest {digest:016x}, rank 0 \
                             reads {} with digest {:016x} (is the directory on a filesystem \
                             every node shares, at the same path?)",
                            local.maps().len(),
                            local.digest()
                        )));
                    }
                    threads[rank - 1] = Some((n as usize).max(1));
                }
                Msg::Failed { message } => return Err(FarmError::Worker { rank, message }),
                other => return Err(unexpected(rank, &other)),
            }
        }
        self.threads = threads.into_iter().flatten().collect();
        self.stats.workers = self.threads.len();
        self.stats.threads = self.threads.iter().sum();
        self.run = Some(RunSetup {
            eval: local,
            template: template.map(str::to_string),
        });
        Ok(())
    }

    /// Sends a message, counting its bytes and time.
    fn send(&mut self, rank: usize, msg: &Msg) -> Result<(), FarmError> {
        let t0 = Instant::now();
        let bytes = msg.encode();
        self.stats.bytes_out += bytes.len() as u64;
        let r = self.t.send(rank, bytes);
        self.stats.message_seconds += t0.elapsed().as_secs_f64();
        r
    }

    /// A message from a worker, if one has arrived, read.
    fn recv(&mut self) -> Result<Option<(usize, Msg)>, FarmError> {
        let t0 = Instant::now();
        let Some((rank, bytes)) = self.t.try_recv()? else {
            return Ok(None);
        };
        self.stats.bytes_in += bytes.len() as u64;
        let msg = Msg::decode(&bytes).map_err(|e| FarmError::Protocol {
            rank,
            message: e.to_string(),
        });
        self.stats.message_seconds += t0.elapsed().as_secs_f64();
        if rank == 0 || rank >= self.t.size() {
            return Err(FarmError::Protocol {
                rank,
                message: "a message from a rank that is no worker".into(),
            });
        }
        Ok(Some((rank, msg?)))
    }

    fn run_batch(
        &mut self,
        trees: &[Tree],
        generation: u64,
    ) -> Result<Vec<Vec<EpisodeSummary>>, FarmError> {
        let run = self.run.as_ref().ok_or_else(|| FarmError::Worker {
            rank: 0,
            message: "the farm was asked for episodes before it was attached to a run".into(),
        })?;
        let maps = run.eval.training_maps(generation).len() as u64;
        let total = trees.len() as u64 * maps;
        if total == 0 || self.threads.is_empty() {
            return Ok(vec![Vec::new(); trees.len()]);
        }
        let t0 = Instant::now();
        let g = run.eval.grammar();
        let meta = TreeMeta {
            template: run.template.clone(),
            ..TreeMeta::new(g)
        };
        let texts = trees
            .iter()
            .map(|t| tree_file::to_string(g, t, &meta))
            .collect();
        self.stats.message_seconds += t0.elapsed().as_secs_f64();
        self.batch += 1;
        let mut b = Batch {
            id: self.batch,
            generation,
            maps,
            texts,
            next: 0,
            total,
            held: vec![VecDeque::new(); self.threads.len()],
            heard: vec![Instant::now(); self.threads.len()],
            out: vec![None; total as usize],
            filled: 0,
        };
        let mut backoff = Backoff::new();
        while b.filled < b.total {
            self.hand_out(&mut b)?;
            match self.recv()? {
                Some((rank, msg)) => {
                    backoff.reset();
                    self.take(rank, msg, &mut b)?;
                }
                None => {
                    self.check_silence(&b)?;
                    backoff.wait();
                }
            }
        }
        self.stats.batches += 1;
        self.stats.episodes += total;
        self.stats.batch_seconds += t0.elapsed().as_secs_f64();
        let mut it = b.out.into_iter().map(|s| s.expect("every episode is in"));
        Ok((0..trees.len())
            .map(|_| it.by_ref().take(maps as usize).collect())
            .collect())
    }

    /// Tops every worker up to [`CREDITS`] chunks while episodes are left.
    fn hand_out(&mut self, b: &mut Batch) -> Result<(), FarmError> {
        let all: usize = self.threads.iter().sum();
        for w in 0..self.threads.len() {
            while b.held[w].len() < CREDITS && b.next < b.total {
                let left = b.total - b.next;
                let mine = self.threads[w] as u64;
                let len = (left * mine)
                    .div_ceil(GUIDE * all as u64)
                    .max(mine)
                    .min(left);
                let chunk = Chunk {
                    start: b.next,
                    end: b.next + len,
                };
                let (first, last) = (chunk.start / b.maps, (chunk.end - 1) / b.maps);
                let msg = Msg::Work(Work {
                    batch: b.id,
                    generation: b.generation,
                    start: chunk.start,
                    end: chunk.end,
                    maps: b.maps as u32,
                    first_tree: first,
                    trees: b.texts[first as usize..=last as usize].to_vec(),
                });
                self.send(w + 1, &msg)?;
                if b.held[w].is_empty() {
                    // Silence is timed from when a worker has something to do.
                    b.heard[w] = Instant::now();
                }
                b.held[w].push_back(chunk);
                b.next = chunk.end;
                self.stats.chunks += 1;
            }
        }
        Ok(())
    }

    /// Files a worker's message.
    fn take(&mut self, rank: usize, msg: Msg, b: &mut Batch) -> Result<(), FarmError> {
        let w = rank - 1;
        let bad = |message: String| FarmError::Protocol { rank, message };
        match msg {
            Msg::Done(Done {
                batch,
                start,
                end,
                busy_ns,
                summaries,
            }) => {
                let at = b.held[w]
                    .iter()
                    .position(|c| c.start == start && c.end == end)
                    .filter(|_| batch == b.id)
                    .ok_or_else(|| {
                        bad(format!(
                            "results for episodes {start}..{end} of batch {batch}, which it was \
                             not given"
                        ))
                    })?;
                if summaries.len() as u64 != end - start {
                    return Err(bad(format!(
                        "{} results for {} episodes",
                        summaries.len(),
                        end - start
                    )));
                }
                b.held[w].remove(at);
                for (slot, s) in b.out[start as usize..end as usize]
                    .iter_mut()
                    .zip(summaries)
                {
                    *slot = Some(s);
                }
                b.filled += end - start;
                b.heard[w] = Instant::now();
                self.stats.busy_seconds += busy_ns as f64 * 1e-9;
                Ok(())
            }
            Msg::Alive { .. } => {
                b.heard[w] = Instant::now();
                Ok(())
            }
            Msg::Failed { message } => Err(FarmError::Worker { rank, message }),
            other => Err(unexpected(rank, &other)),
        }
    }

    fn check_silence(&self, b: &Batch) -> Result<(), FarmError> {
        for (w, held) in b.held.iter().enumerate() {
            let quiet = b.heard[w].elapsed();
            if !held.is_empty() && quiet > self.timeout {
                return Err(FarmError::Silent {
                    rank: w + 1,
                    secs: quiet.as_secs_f64(),
                    during: format!("it held work of generation {}", b.generation),
                });
            }
        }
        Ok(())
    }
}

fn unexpected(rank: usize, msg: &Msg) -> FarmError {
    FarmError::Protocol {
        rank,
        message: format!("an unexpected {} message", msg.kind()),
    }
}
