//! A GA's checkpoint: everything it needs to continue exactly where it was, and the way back.

use super::{layers, Ga, GaConfig, GpError, Individual, Rng};
use crate::gp::novelty::Behaviour;
use crate::grammar::{Language, Template};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Arc;

/// Where the generator stands: its key, stream and position (ChaCha8's whole state).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    pub word_pos: u128,
}

impl RngState {
    pub fn of(rng: &Rng) -> RngState {
        RngState {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos(),
        }
    }

    pub fn to_rng(&self) -> Rng {
        use rand::SeedableRng;
        let mut rng = Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos);
        rng
    }
}

/// Everything a GA needs to continue exactly where it was, apart from its configuration. The
/// episode cache is kept by name only (its trees' fingerprints): the episodes are simulated
/// again when asked for, the counters go on as if they had been kept.
#[derive(Clone, Debug, PartialEq)]
pub struct GaSnapshot {
    pub generation: u64,
    pub population: Vec<Individual>,
    pub best: Individual,
    pub rng: RngState,
    pub evaluations: u64,
    pub cache_hits: u64,
    pub steps: u64,
    /// `(fingerprint, generation last asked for)` of every cached tree, sorted.
    pub cached: Vec<(u64, u64)>,
    /// Novelty selection's archive.
    pub archive: Vec<Behaviour>,
    /// Each age layer's size, the population ordered by layer (empty without age layers).
    pub layers: Vec<usize>,
}

impl Ga {
    /// A GA continuing from `snapshot` (see [`Ga::snapshot`]), growing new trees in
    /// `template` when age layers restart. The snapshot must fit the configuration: as many
    /// individuals as `cfg.population` (under age layers, at most each layer's quota), each
    /// a tree of `lang`.
    pub fn restore(
        lang: Arc<Language>,
        template: Option<Template>,
        cfg: GaConfig,
        snapshot: GaSnapshot,
    ) -> Result<Ga, GpError> {
        let layers = fitting_layers(&cfg, &snapshot)?;
        for ind in snapshot.population.iter().chain([&snapshot.best]) {
            ind.tree
                .check(&lang.grammar)
                .map_err(GpError::SnapshotMismatch)?;
        }
        Ok(Ga {
            lang,
            template,
            cfg,
            layers,
            generation: snapshot.generation,
            population: snapshot.population,
            best: snapshot.best,
            rng: snapshot.rng.to_rng(),
            cache: HashMap::new(),
            ghosts: snapshot.cached.into_iter().collect(),
            evaluations: snapshot.evaluations,
            cache_hits: snapshot.cache_hits,
            steps: snapshot.steps,
            archive: snapshot.archive,
        })
    }

    /// What [`Ga::restore`] needs to continue this run exactly.
    pub fn snapshot(&self) -> GaSnapshot {
        GaSnapshot {
            generation: self.generation,
            population: self.population.clone(),
            best: self.best.clone(),
            rng: RngState::of(&self.rng),
            evaluations: self.evaluations,
            cache_hits: self.cache_hits,
            steps: self.steps,
            archive: self.archive.clone(),
            layers: match self.cfg.alps {
                Some(_) => self.layers.clone(),
                None => Vec::new(),
            },
            cached: {
                let mut c: Vec<(u64, u64)> = self
                    .cache
                    .iter()
                    .map(|(t, (_, used))| (t.fingerprint(), *used))
                    .chain(self.ghosts.iter().map(|(&f, &u)| (f, u)))
                    .collect();
                c.sort_unstable();
                c
            },
        }
    }
}

/// The layer sizes of `snapshot` if it fits `cfg`: one layer of exactly the population
/// without age layers; with them, as many layers as configured, each within its quota,
/// holding every individual.
fn fitting_layers(cfg: &GaConfig, snapshot: &GaSnapshot) -> Result<Vec<usize>, GpError> {
    let n = snapshot.population.len();
    let quotas = layers::quotas(cfg);
    let saved = &snapshot.layers;
    let mismatch = |why: String| Err(GpError::SnapshotMismatch(why));
    match cfg.alps {
        None if !saved.is_empty() => mismatch("age layers, the configuration none".to_string()),
        None if n != cfg.population => mismatch(format!(
            "it holds {n} individuals, the configuration asks for {}",
            cfg.population
        )),
        None => Ok(quotas),
        Some(_) if saved.len() != quotas.len() => mismatch(format!(
            "it holds {} age layers, the configuration asks for {}",
            saved.len(),
            quotas.len()
        )),
        Some(_)
            if saved.iter().zip(&quotas).any(|(s, q)| s > q)
                || saved.iter().sum::<usize>() != n =>
        {
            mismatch(format!(
                "its age layers {saved:?} do not fit quotas {quotas:?} and {n} individuals"
            ))
        }
        Some(_) => Ok(saved.clone()),
    }
}
