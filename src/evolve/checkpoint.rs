//! The checkpoint file: a GA snapshot (population, best, generator state, counters) with the
//! statistics so far, as JSON. Trees are stored as tree-file text and scores as their bits,
//! so a resumed run continues exactly.

use crate::files::tree_file::{self, TreeMeta};
use crate::gp::ga::{GaSnapshot, Individual, RngState};
use crate::gp::novelty::{Behaviour, BEHAVIOUR_LEN};
use crate::gp::stats::GenStats;
use crate::grammar::Grammar;
use crate::syntax::Diagnostic;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a checkpoint holds: island 0's GA at the top level (all of a one-island run, in the
/// format of checkpoints before islands), the others in `islands`.
#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    #[serde(flatten)]
    first: SavedGa,
    /// Islands 1, 2, … of a run with several.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    islands: Vec<SavedGa>,
    pub stats: Vec<GenStats>,
    /// Wall seconds the run had taken when this was written.
    pub elapsed: f64,
}

/// One GA's snapshot.
#[derive(Serialize, Deserialize)]
struct SavedGa {
    generation: u64,
    rng_seed: String,
    rng_stream: u64,
    rng_word_pos: String,
    population: Vec<SavedIndividual>,
    best: SavedIndividual,
    evaluations: u64,
    cache_hits: u64,
    /// Control steps simulated so far (absent in checkpoints older than the counter).
    #[serde(default)]
    steps: u64,
    /// The episode cache by name: per cached tree its fingerprint and the generation it was
    /// last asked for, 16 hex digits each (absent in older checkpoints: the counters of such
    /// a resumed run then count the trees simulated again).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    cached: String,
    /// Novelty selection's archive: its behaviours' bits, 16 hex digits a number (absent for
    /// other methods).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    archive_bits: String,
    /// Each age layer's size, the population ordered by layer (absent without age layers).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    layers: Vec<usize>,
}

#[derive(Serialize, Deserialize)]
struct SavedIndividual {
    tree: String,
    /// The score's bits, so NaN and every digit survive.
    fitness_bits: String,
    scored_at: u64,
    /// The per-episode scores' bits, 16 hex digits each (kept only for lexicase selection).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    case_bits: String,
    /// The behaviour's bits, 16 hex digits a number (kept only for novelty selection).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    behaviour_bits: String,
    /// Its age under age layers (absent when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    age: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error(transparent)]
    Source(#[from] crate::syntax::SourceError),
    #[error("{0}")]
    Invalid(Box<Diagnostic>),
    #[error("{path}: {message}")]
    Content { path: String, message: String },
    #[error(transparent)]
    Tree(#[from] tree_file::TreeError),
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Option<[u8; 32]> {
    let mut out = [0u8; 32];
    if s.len() != 64 || !s.is_ascii() {
        return None;
    }
    for (i, o) in out.iter_mut().enumerate() {
        *o = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(out)
}

impl Checkpoint {
    /// A checkpoint of `snapshots` (one per island) with the run's statistics; trees are
    /// written against `g` (with `template`'s frozen parts marked).
    pub fn new(
        snapshots: &[GaSnapshot],
        stats: &[GenStats],
        elapsed: f64,
        g: &Grammar,
        template: Option<&str>,
    ) -> Checkpoint {
        let meta = TreeMeta {
            template: template.map(str::to_string),
            ..TreeMeta::new(g)
        };
        let save = |i: &Individual| SavedIndividual {
            tree: tree_file::to_string(g, &i.tree, &meta),
            fitness_bits: format!("{:016x}", i.fitness.to_bits()),
            scored_at: i.scored_at,
            case_bits: hex_words(i.cases.iter().map(|c| c.to_bits())),
            behaviour_bits: hex_words(i.behaviour.iter().flatten().map(|c| c.to_bits())),
            age: i.age,
        };
        let mut saved = snapshots.iter().map(|s| SavedGa {
            generation: s.generation,
            rng_seed: hex(&s.rng.seed),
            rng_stream: s.rng.stream,
            rng_word_pos: s.rng.word_pos.to_string(),
            population: s.population.iter().map(save).collect(),
            best: save(&s.best),
            evaluations: s.evaluations,
            cache_hits: s.cache_hits,
            steps: s.steps,
            cached: hex_words(s.cached.iter().flat_map(|&(f, used)| [f, used])),
            archive_bits: hex_words(s.archive.iter().flatten().map(|c| c.to_bits())),
            layers: s.layers.clone(),
        });
        Checkpoint {
            first: saved.next().expect("a run has at least one island"),
            islands: saved.collect(),
            stats: stats.to_vec(),
            elapsed,
        }
    }

    /// The generation it holds.
    pub fn generation(&self) -> u64 {
        self.first.generation
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a checkpoint is plain JSON data")
    }

    /// Reads a checkpoint file; a JSON error is located in it.
    pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let text = crate::syntax::read_text(path)?;
        serde_json::from_str(&text).map_err(|e| {
            CheckpointError::Invalid(Box::new(Diagnostic::of_json(&text, path, 0, &text, &e)))
        })
    }

    /// The GA snapshots, one per island, their trees read against `g`; `path` names the file
    /// in errors.
    pub fn snapshots(&self, g: &Grammar, path: &Path) -> Result<Vec<GaSnapshot>, CheckpointError> {
        std::iter::once(&self.first)
            .chain(&self.islands)
            .map(|s| self.snapshot(s, g, path))
            .collect()
    }

    fn snapshot(
        &self,
        saved: &SavedGa,
        g: &Grammar,
        path: &Path,
    ) -> Result<GaSnapshot, CheckpointError> {
        // Content errors point at their key when the file's text is at hand.
        let text = crate::syntax::read_text(path).ok();
        let bad = |message: &str| {
            let key = match message {
                m if m.contains("fitness") => "fitness_bits",
                m if m.contains("seed") => "rng_seed",
                m if m.contains("position") => "rng_word_pos",
                m if m.contains("statistics") => "stats",
                m if m.contains("cached") => "cached",
                _ => "population",
            };
            match text
                .as_deref()
                .and_then(|t| crate::syntax::keys::json_key(t, key).map(|s| (t, s)))
            {
                Some((t, span)) => {
                    CheckpointError::Invalid(Box::new(Diagnostic::new(t, path, span, message)))
                }
                None => CheckpointError::Content {
                    path: path.display().to_string(),
                    message: message.to_string(),
                },
            }
        };
        let read = |s: &SavedIndividual| -> Result<Individual, CheckpointError> {
            let tf = tree_file::parse(&s.tree, path, g)?;
            let bits =
                u64::from_str_radix(&s.fitness_bits, 16).map_err(|_| bad("bad fitness bits"))?;
            let cases = read_case_bits(&s.case_bits).ok_or_else(|| bad("bad case bits"))?;
            let behaviour = read_behaviours(&s.behaviour_bits)
                .filter(|b| b.len() <= 1)
                .ok_or_else(|| bad("bad behaviour bits"))?;
            Ok(Individual {
                tree: tf.tree,
                fitness: f64::from_bits(bits),
                scored_at: s.scored_at,
                cases,
                behaviour: behaviour.first().copied(),
                age: s.age,
            })
        };
        if saved.population.is_empty() {
            return Err(bad("the population is empty"));
        }
        if self.stats.last().map(|s| s.generation) != Some(saved.generation) {
            return Err(bad(
                "its statistics do not end at its generation (an edited or mixed-up file?)",
            ));
        }
        Ok(GaSnapshot {
            generation: saved.generation,
            population: saved
                .population
                .iter()
                .map(read)
                .collect::<Result<_, _>>()?,
            best: read(&saved.best)?,
            rng: RngState {
                seed: unhex(&saved.rng_seed).ok_or_else(|| bad("bad rng seed"))?,
                stream: saved.rng_stream,
                word_pos: saved
                    .rng_word_pos
                    .parse()
                    .map_err(|_| bad("bad rng position"))?,
            },
            evaluations: saved.evaluations,
            cache_hits: saved.cache_hits,
            steps: saved.steps,
            cached: read_hex_words(&saved.cached)
                .filter(|w| w.len() % 2 == 0)
                .ok_or_else(|| bad("bad cached trees"))?
                .chunks(2)
                .map(|p| (p[0], p[1]))
                .collect(),
            archive: read_behaviours(&saved.archive_bits).ok_or_else(|| bad("bad archive bits"))?,
            layers: saved.layers.clone(),
        })
    }
}

/// `words` as 16 hex digits each, run together ([`read_hex_words`] reads them back).
fn hex_words(words: impl Iterator<Item = u64>) -> String {
    words.map(|w| format!("{w:016x}")).collect()
}

/// The 64-bit words of `text`, 16 hex digits each, or None if it is not that.
fn read_hex_words(text: &str) -> Option<Vec<u64>> {
    if !text.len().is_multiple_of(16) || !text.is_ascii() {
        return None;
    }
    (0..text.len() / 16)
        .map(|k| u64::from_str_radix(&text[16 * k..16 * k + 16], 16).ok())
        .collect()
}

/// The behaviours of `text` ([`BEHAVIOUR_LEN`] numbers of 16 hex digits each), or None if it
/// is not that.
fn read_behaviours(text: &str) -> Option<Vec<Behaviour>> {
    let words = read_hex_words(text)?;
    if !words.len().is_multiple_of(BEHAVIOUR_LEN) {
        return None;
    }
    Some(
        words
            .chunks(BEHAVIOUR_LEN)
            .map(|c| std::array::from_fn(|k| f64::from_bits(c[k])))
            .collect(),
    )
}

/// The scores of `case_bits` (16 hex digits each), or None if it is not that.
fn read_case_bits(text: &str) -> Option<Vec<f64>> {
    Some(
        read_hex_words(text)?
            .into_iter()
            .map(f64::from_bits)
            .collect(),
    )
}
