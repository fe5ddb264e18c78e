//! A worker's side of the farm: it builds the run's evaluator from the run directory rank 0
//! names, then simulates the chunks of episodes it is dealt on its own threads and sends the
//! summaries back. It keeps nothing between batches but that evaluator, so a resumed run may
//! have any number of workers.

use super::wire::{Done, Msg, Work};
use super::{Backoff, FarmError, Transport, HEARTBEAT};
use crate::evolve::{run::run_evaluator, RunDir, SimEvaluator};
use crate::files::tree_file;
use crate::fitness::EpisodeSummary;
use rayon::prelude::*;
use std::path::Path;
use std::sync::mpsc::{channel, Sender};
use std::sync::Arc;
use std::time::Instant;

/// Serves rank 0 over `t` until it says stop. A request that cannot be met is answered with a
/// `Failed` message (rank 0 ends the run with it); only a broken transport ends this early.
pub fn serve(t: &mut dyn Transport) -> Result<(), FarmError> {
    let (done_tx, done_rx) = channel::<Msg>();
    let mut eval: Option<Arc<SimEvaluator>> = None;
    let mut in_flight = 0usize;
    let mut batch = 0;
    let mut last_word = Instant::now();
    let mut backoff = Backoff::new();
    loop {
        let mut progressed = false;
        while let Some((from, bytes)) = t.try_recv()? {
            progressed = true;
            let reply = match Msg::decode(&bytes) {
                _ if from != 0 => Some(failed(format!("a message from rank {from}, not rank 0"))),
                Ok(Msg::Stop) => return t.flush(),
                Ok(Msg::Setup { dir }) => Some(setup(&dir, &mut eval)),
                Ok(Msg::Work(work)) => match &eval {
                    None => Some(failed("work before the run was set up".into())),
                    Some(e) => {
                        batch = work.batch;
                        spawn(e.clone(), work, done_tx.clone());
                        in_flight += 1;
                        None
                    }
                },
                Ok(other) => Some(failed(format!("an unexpected {} message", other.kind()))),
                Err(e) => Some(failed(format!("an unreadable message: {e}"))),
            };
            if let Some(m) = reply {
                t.send(0, m.encode())?;
                last_word = Instant::now();
            }
        }
        while let Ok(m) = done_rx.try_recv() {
            progressed = true;
            in_flight -= 1;
            t.send(0, m.encode())?;
            last_word = Instant::now();
        }
        if in_flight > 0 && last_word.elapsed() >= HEARTBEAT {
            t.send(0, Msg::Alive { batch }.encode())?;
            last_word = Instant::now();
        }
        if progressed {
            backoff.reset();
        } else {
            backoff.wait();
        }
    }
}

fn failed(message: String) -> Msg {
    Msg::Failed { message }
}

/// Builds the evaluator of the run in `dir` and says so, or why not.
fn setup(dir: &str, eval: &mut Option<Arc<SimEvaluator>>) -> Msg {
    match run_evaluator(&RunDir::new(dir)) {
        Ok(e) => {
            let ready = Msg::Ready {
                version: tree_file::gpc_version(),
                threads: rayon::current_num_threads() as u32,
                maps: e.maps().len() as u32,
                digest: e.digest(),
            };
            *eval = Some(Arc::new(e));
            ready
        }
        Err(e) => {
            *eval = None;
            failed(format!("cannot set up the run in {dir}: {e}"))
        }
    }
}

/// Simulates a chunk on the thread pool, leaving this thread to talk to rank 0.
fn spawn(eval: Arc<SimEvaluator>, order: Work, done: Sender<Msg>) {
    rayon::spawn(move || {
        let t0 = Instant::now();
        let msg = match episodes(&eval, &order) {
            Ok(summaries) => Msg::Done(Done {
                batch: order.batch,
                start: order.start,
                end: order.end,
                busy_ns: t0.elapsed().as_nanos() as u64,
                summaries,
            }),
            Err(message) => failed(message),
        };
        // The receiver lives as long as `serve`, which waits for every chunk it spawned.
        let _ = done.send(msg);
    });
}

/// The summaries of a chunk's episodes, in order.
fn episodes(eval: &SimEvaluator, o: &Work) -> Result<Vec<EpisodeSummary>, String> {
    let maps = eval.training_maps(o.generation).len() as u64;
    if u64::from(o.maps) != maps {
        return Err(format!(
            "work for {} maps per tree; generation {} of this run has {maps}",
            o.maps, o.generation
        ));
    }
    if o.start >= o.end || maps == 0 {
        return Err(format!("an empty chunk ({}..{})", o.start, o.end));
    }
    let (first, last) = (o.start / maps, (o.end - 1) / maps);
    if o.first_tree != first || last - first + 1 != o.trees.len() as u64 {
        return Err(format!(
            "episodes {}..{} with {} trees from tree {}",
            o.start,
            o.end,
            o.trees.len(),
            o.first_tree
        ));
    }
    let programs = o
        .trees
        .iter()
        .map(|text| {
            let tf = tree_file::parse(text, Path::new("(a tree from rank 0)"), eval.grammar())
                .map_err(|e| e.to_string())?;
            Ok(eval.program(&tf.tree))
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok((o.start..o.end)
        .into_par_iter()
        .map(|u| {
            let program = &programs[(u / maps - first) as usize];
            eval.summary_on(program, o.generation, (u % maps) as usize)
        })
        .collect())
}
