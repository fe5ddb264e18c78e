//! The GA's side of age layers ([`crate::gp::alps`]): each layer's quota, layer 0's fresh
//! start, ages of children, and the move up after scoring. Without `[alps]` every function
//! here is the identity of the plain GA: one layer holding the whole population.

use super::{alps, Evaluator, Ga, GaConfig, Generation, Individual};
use crate::gp::init::population;

/// Each layer's share of the population (one layer, all of it, without age layers).
pub(super) fn quotas(cfg: &GaConfig) -> Vec<usize> {
    match cfg.alps {
        Some(a) => a.quotas(cfg.population),
        None => vec![cfg.population],
    }
}

impl Ga {
    /// How many members each age layer holds, lowest first; the population is ordered by
    /// layer.
    pub fn layers(&self) -> &[usize] {
        &self.layers
    }

    /// Whether the generation being bred restarts layer 0.
    fn restarting(&self) -> bool {
        self.cfg
            .alps
            .is_some_and(|a| a.restarts(self.generation + 1))
    }

    /// In a generation that restarts layer 0, fills it with `quota` new random trees of age 0
    /// and says so; otherwise (and should the grammar not give `quota` distinct trees)
    /// leaves it to be bred.
    pub(super) fn restart_layer_zero(&mut self, quota: usize, next: &mut Generation) -> bool {
        if !self.restarting() {
            return false;
        }
        let (lang, cfg) = (&self.lang, &self.cfg);
        let made = population(
            lang,
            self.template.as_ref(),
            &cfg.init,
            quota,
            cfg.duplicates,
            &mut self.rng,
        );
        let Ok(trees) = made else {
            return false;
        };
        for t in trees {
            next.seen.insert(self.identity(&t));
            next.fresh.push(next.individuals.len());
            next.individuals.push(Individual::unscored(t));
        }
        true
    }

    /// When layer 0 restarts, its best moves up into layer 1 instead of dying with it.
    pub(super) fn carry_risen(&self, l: usize, next: &mut Generation, eval: &dyn Evaluator) {
        let bottom = alps::spans(&self.layers)[0].clone();
        if l == 1 && self.restarting() && !bottom.is_empty() {
            self.carry(self.best_in(bottom), next, eval);
        }
    }

    /// A child's age: one more than its older parent's (0 without age layers).
    pub(super) fn child_age(&self, a: usize, b: usize) -> u64 {
        match self.cfg.alps {
            Some(_) => self.population[a].age.max(self.population[b].age) + 1,
            None => 0,
        }
    }

    /// Moves the members too old for their layer up, keeping each layer within its quota
    /// (after scoring: a full layer keeps its best).
    pub(super) fn promote(&mut self) {
        let Some(cfg) = self.cfg.alps else {
            return;
        };
        let members = alps::spans(&self.layers)
            .into_iter()
            .map(|r| r.collect())
            .collect();
        let (pop, f) = (&self.population, self.cfg.fitness);
        let moved = alps::promote(
            &cfg,
            members,
            &cfg.quotas(self.cfg.population),
            |i| pop[i].age,
            |a, b| f.better(pop[a].fitness, pop[b].fitness),
        );
        self.layers = moved.iter().map(Vec::len).collect();
        let mut old: Vec<Option<Individual>> = std::mem::take(&mut self.population)
            .into_iter()
            .map(Some)
            .collect();
        self.population = moved
            .into_iter()
            .flatten()
            .map(|i| old[i].take().expect("a member sits in one layer"))
            .collect();
    }
}
