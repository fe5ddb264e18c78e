//! The island model: several GAs ("islands") evolving side by side, each from a generator
//! derived from (seed, island), sending copies of their best individuals to the next island of
//! a ring every few generations. One island is exactly the plain GA, so an experiment without
//! `[islands]` runs as it always did.

use super::ga::{Evaluator, Ga, GaConfig, GaSnapshot, Individual};
use super::stats::{population_stats, GenStats};
use super::{rng_from_seed, GpError, Rng};
use crate::grammar::{Language, Template};
use crate::tree::Tree;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// How islands are connected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Topology {
    /// Island `i` sends to island `i + 1`, the last to the first.
    #[default]
    Ring,
}

/// The `[islands]` table of an experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IslandConfig {
    /// Islands, each with its own population of the experiment's `population` size.
    pub count: usize,
    /// Generations between migrations (after generations `k·interval`).
    pub migration_interval: u64,
    /// Individuals each island sends at a migration.
    pub migrants: usize,
    pub topology: Topology,
}

impl Default for IslandConfig {
    fn default() -> Self {
        IslandConfig {
            count: 1,
            migration_interval: 10,
            migrants: 2,
            topology: Topology::Ring,
        }
    }
}

/// The generator of island `island` of a run seeded with `seed`: the seed's ChaCha8 key on
/// stream `island`, so island 0 draws exactly what a one-island run draws.
pub fn island_rng(seed: u64, island: usize) -> Rng {
    let mut rng = rng_from_seed(seed);
    rng.set_stream(island as u64);
    rng
}

/// The islands of a run, stepped together.
pub struct Islands {
    gas: Vec<Ga>,
    cfg: IslandConfig,
}

impl Islands {
    /// Makes and evaluates generation 0 of every island.
    pub fn new(
        lang: Arc<Language>,
        template: Option<Template>,
        cfg: GaConfig,
        islands: IslandConfig,
        seed: u64,
        eval: &dyn Evaluator,
    ) -> Result<Islands, GpError> {
        let gas = (0..islands.count.max(1))
            .into_par_iter()
            .map(|i| {
                let rng = island_rng(seed, i);
                Ga::new(lang.clone(), template.clone(), cfg.clone(), rng, eval)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Islands { gas, cfg: islands })
    }

    /// Islands continuing from `snapshots`, one per island in order (see [`Islands::snapshot`]).
    pub fn restore(
        lang: Arc<Language>,
        template: Option<Template>,
        cfg: GaConfig,
        islands: IslandConfig,
        snapshots: Vec<GaSnapshot>,
    ) -> Result<Islands, GpError> {
        if snapshots.len() != islands.count.max(1) {
            return Err(GpError::SnapshotMismatch(format!(
                "it holds {} islands, the configuration asks for {}",
                snapshots.len(),
                islands.count.max(1)
            )));
        }
        let gas = snapshots
            .into_iter()
            .map(|s| Ga::restore(lang.clone(), template.clone(), cfg.clone(), s))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Islands { gas, cfg: islands })
    }

    /// What [`Islands::restore`] needs, island by island.
    pub fn snapshot(&self) -> Vec<GaSnapshot> {
        self.gas.iter().map(Ga::snapshot).collect()
    }

    /// The islands' GAs, in order.
    pub fn islands(&self) -> &[Ga] {
        &self.gas
    }

    /// Generations bred so far (the same on every island).
    pub fn generation(&self) -> u64 {
        self.gas[0].generation()
    }

    pub fn config(&self) -> &GaConfig {
        self.gas[0].config()
    }

    /// Trees simulated so far, on all islands.
    pub fn evaluations(&self) -> u64 {
        self.gas.iter().map(Ga::evaluations).sum()
    }

    /// Control steps simulated so far, on all islands.
    pub fn steps(&self) -> u64 {
        self.gas.iter().map(Ga::steps).sum()
    }

    /// Every island's individuals, island after island.
    pub fn population(&self) -> Vec<&Individual> {
        self.gas.iter().flat_map(|g| g.population()).collect()
    }

    /// The best found so far: the best of the islands' bests (the first island among equals).
    pub fn best(&self) -> &Individual {
        self.first_best(|g| g.best())
    }

    /// The best of the current populations (the first among equals).
    pub fn current_best(&self) -> &Individual {
        self.first_best(|g| &g.population()[g.best_index()])
    }

    fn first_best<'a>(&'a self, of: impl Fn(&'a Ga) -> &'a Individual) -> &'a Individual {
        let f = self.config().fitness;
        self.gas.iter().map(&of).fold(of(&self.gas[0]), |b, x| {
            if f.better(x.fitness, b.fitness) {
                x
            } else {
                b
            }
        })
    }

    /// Re-scores every island's population under the current generation's fitness.
    pub fn rescore_all(&mut self, eval: &dyn Evaluator) {
        self.gas.par_iter_mut().for_each(|g| g.rescore_all(eval));
    }

    /// Breeds and scores the next generation of every island (in parallel: each draws only
    /// from its own generator), then migrates if it is time to.
    pub fn step(&mut self, eval: &dyn Evaluator) {
        self.gas.par_iter_mut().for_each(|g| g.step(eval));
        let n = self.gas.len();
        let interval = self.cfg.migration_interval.max(1);
        if n > 1 && self.cfg.migrants > 0 && self.generation().is_multiple_of(interval) {
            // Every island's emigrants are chosen before any island receives, so the order in
            // which islands are visited cannot matter.
            let out: Vec<Vec<Individual>> = self
                .gas
                .iter()
                .map(|g| g.emigrants(self.cfg.migrants))
                .collect();
            for (i, m) in out.into_iter().enumerate() {
                match self.cfg.topology {
                    Topology::Ring => self.gas[(i + 1) % n].immigrate(m),
                }
            }
        }
    }

    /// Statistics over all islands together (for one island, [`Ga::stats`]).
    pub fn stats(&self, wall_seconds: f64) -> GenStats {
        let pop = self.population();
        let pop: Vec<(f64, &Tree)> = pop.iter().map(|i| (i.fitness, &i.tree)).collect();
        GenStats {
            best_so_far: self.best().fitness,
            evaluations: self.evaluations(),
            cache_hits: self.gas.iter().map(Ga::cache_hits).sum(),
            steps: self.steps(),
            wall_seconds,
            ..population_stats(self.config().fitness, self.generation(), &pop)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn island_zero_draws_what_a_plain_run_draws_and_the_others_differ() {
        let draws = |mut r: Rng| (0..4).map(|_| r.random::<u64>()).collect::<Vec<_>>();
        assert_eq!(draws(island_rng(7, 0)), draws(rng_from_seed(7)));
        assert_ne!(draws(island_rng(7, 1)), draws(island_rng(7, 0)));
        assert_ne!(draws(island_rng(7, 1)), draws(island_rng(8, 1)));
    }
}
