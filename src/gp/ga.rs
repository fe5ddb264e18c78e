//! GAlib's "simple" genetic algorithm (thesis §2.4): non-overlapping generations, elitism,
//! fitness-proportional selection over linearly scaled scores (or tournaments), crossover with
//! P_cross and mutation with P_mut. Evaluation is the caller's: episodes per tree, computed in
//! parallel and cached by tree; the score is recomputed from them each generation, so eq. 2's
//! growing γ never sees stale episodes.

use super::alps::{self, AlpsConfig};
use super::bloat::{tarpeian_struck, Bloat};
use super::distinct::{Duplicates, Identity};
use super::init::{population, InitConfig};
use super::novelty::{self, Behaviour};
use super::operators::{crossover, mutate, OperatorConfig};
pub use super::selection::{linear_scaling, roulette, SelectionMethod};
use super::selection::{Parents, Standing};
use super::stats::{population_stats, GenStats};
use super::{GpError, Rng};
use crate::fitness::{EpisodeSummary, FitnessFn};
use crate::grammar::{Language, Template};
use crate::tree::Tree;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::sync::Arc;

mod inputs;
mod layers;
mod snapshot;
use inputs::{part, SelectionInputs};
pub use snapshot::{GaSnapshot, RngState};

/// How many generations a tree's episodes stay cached after it was last asked for. Trees
/// that died long ago rarely come back, and a bounded cache keeps long runs' memory flat;
/// eviction changes only the evaluation counters, never a result.
pub const CACHE_GENERATIONS: u64 = 20;

/// Fresh mutations of a bred child that repeats one already in the next generation, when
/// breeding keeps duplicates apart ([`Duplicates`]), before the copy is let in.
pub const DUPLICATE_RETRIES: usize = 8;

/// Runs one tree on the experiment's maps.
pub trait Evaluator: Sync {
    /// The episodes of `tree` in `generation` (an evaluator that draws its maps anew each
    /// generation reads it; others ignore it).
    fn evaluate(&self, tree: &Tree, generation: u64) -> Vec<EpisodeSummary>;

    /// Whether [`Evaluator::evaluate`] depends on the generation. Then no result is reused
    /// across generations, the elite is re-scored on the new maps, and [`Ga::best`] is the
    /// best of the latest generation (scores of different generations are not comparable).
    fn varies_by_generation(&self) -> bool {
        false
    }

    /// The episodes of each of `trees`, in their order: exactly what [`Evaluator::evaluate`]
    /// gives for each. The default runs the trees in parallel on this process's threads; a
    /// distributed evaluator farms them out to other processes instead.
    fn evaluate_all(&self, trees: &[Tree], generation: u64) -> Vec<Vec<EpisodeSummary>> {
        trees
            .par_iter()
            .map(|t| self.evaluate(t, generation))
            .collect()
    }
}

/// When the elite's score is recomputed instead of carried over (thesis §4.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EliteRescore {
    /// GAlib's behaviour: the copied best keeps the score it got when it was evaluated. A
    /// resumed run then equals an uninterrupted one exactly, whatever the fitness.
    #[default]
    Never,
    /// Re-score the population when a run is resumed (the thesis's sub-evolutions, which
    /// helped eq. 2's changing γ); for generation-independent fitness this changes nothing.
    OnResume,
    /// Re-score the elite every generation.
    EveryGeneration,
}

/// Parameters of the GA proper.
#[derive(Clone, Debug, PartialEq)]
pub struct GaConfig {
    pub population: usize,
    pub p_cross: f64,
    pub p_mut: f64,
    pub init: InitConfig,
    pub operators: OperatorConfig,
    pub selection: SelectionMethod,
    pub fitness: FitnessFn,
    pub elitism: bool,
    pub rescore: EliteRescore,
    /// Pressure towards smaller trees in selection (none: selection ignores size).
    pub bloat: Option<Bloat>,
    /// Which trees count as copies of one another.
    pub duplicates: Duplicates,
    /// Age layers (none: one population, the plain GA).
    pub alps: Option<AlpsConfig>,
}

/// A member of the population with the score it was given and when.
#[derive(Clone, Debug, PartialEq)]
pub struct Individual {
    pub tree: Tree,
    pub fitness: f64,
    pub scored_at: u64,
    /// Its score on each episode, larger is better (only kept for lexicase selection, which
    /// reads them; empty otherwise).
    pub cases: Vec<f64>,
    /// What it did over its episodes (only kept for novelty selection, which reads it).
    pub behaviour: Option<Behaviour>,
    /// Generations since the random tree its oldest ancestor line starts from was made
    /// (counted under age layers only; 0 otherwise).
    pub age: u64,
}

impl Individual {
    /// A tree not scored yet.
    pub fn unscored(tree: Tree) -> Individual {
        Individual {
            tree,
            fitness: f64::NAN,
            scored_at: 0,
            cases: Vec::new(),
            behaviour: None,
            age: 0,
        }
    }
}

/// The evolving population and everything needed to continue it.
pub struct Ga {
    lang: Arc<Language>,
    /// The template trees are grown in, kept for the fresh trees of age layers.
    template: Option<Template>,
    cfg: GaConfig,
    generation: u64,
    population: Vec<Individual>,
    /// How many members each age layer has, the population ordered by layer (one layer, all
    /// of it, without age layers).
    layers: Vec<usize>,
    best: Individual,
    rng: Rng,
    /// Episodes of the trees seen in the last [`CACHE_GENERATIONS`] generations, with the
    /// generation each was last asked for: identical trees are simulated once.
    cache: HashMap<Tree, (Arc<Vec<EpisodeSummary>>, u64)>,
    /// The cache a resumed run's checkpoint named (tree fingerprint → generation last asked
    /// for) whose episodes it did not keep: such a tree is simulated again but counted as the
    /// uninterrupted run counted it, a cache hit, so the counters continue exactly.
    ghosts: HashMap<u64, u64>,
    evaluations: u64,
    cache_hits: u64,
    steps: u64,
    /// The behaviours novelty selection archived, in the order they joined (empty for other
    /// methods).
    archive: Vec<Behaviour>,
}

/// The next generation as it is bred: its individuals, which of them to score, the
/// identities taken, and each layer's size.
#[derive(Default)]
struct Generation {
    individuals: Vec<Individual>,
    fresh: Vec<usize>,
    seen: HashSet<Identity>,
    layers: Vec<usize>,
}

impl Ga {
    /// Makes and evaluates generation 0.
    pub fn new(
        lang: Arc<Language>,
        template: Option<Template>,
        cfg: GaConfig,
        mut rng: Rng,
        eval: &dyn Evaluator,
    ) -> Result<Ga, GpError> {
        let trees = population(
            &lang,
            template.as_ref(),
            &cfg.init,
            cfg.population,
            cfg.duplicates,
            &mut rng,
        )?;
        let placeholder = Individual::unscored(trees[0].clone());
        let mut ga = Ga {
            lang,
            template,
            layers: layers::quotas(&cfg),
            cfg,
            generation: 0,
            population: trees.into_iter().map(Individual::unscored).collect(),
            best: placeholder,
            rng,
            cache: HashMap::new(),
            ghosts: HashMap::new(),
            evaluations: 0,
            cache_hits: 0,
            steps: 0,
            archive: Vec::new(),
        };
        let all: Vec<usize> = (0..ga.population.len()).collect();
        ga.score(&all, eval);
        ga.best = ga.population[ga.best_index()].clone();
        Ok(ga)
    }

    /// Generations bred so far (0: the initial population).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    pub fn population(&self) -> &[Individual] {
        &self.population
    }

    /// The best individual found so far.
    pub fn best(&self) -> &Individual {
        &self.best
    }

    pub fn config(&self) -> &GaConfig {
        &self.cfg
    }

    /// Trees simulated so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Trees found in the episode cache so far.
    pub fn cache_hits(&self) -> u64 {
        self.cache_hits
    }

    /// Control steps simulated so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The episodes of a tree from the cache (after [`Ga::score`]).
    pub fn episodes(&self, t: &Tree) -> Option<&[EpisodeSummary]> {
        self.cache.get(t).map(|(v, _)| v.as_slice())
    }

    /// Scores the individuals at `which`: simulates the trees not yet cached (in parallel, in
    /// a fixed order so results do not depend on the thread count), then applies the fitness
    /// of the current generation.
    fn score(&mut self, which: &[usize], eval: &dyn Evaluator) {
        let mut todo: Vec<Tree> = Vec::new();
        let mut queued = std::collections::HashSet::new();
        for &i in which {
            let t = &self.population[i].tree;
            if let Some(entry) = self.cache.get_mut(t) {
                entry.1 = self.generation;
                self.cache_hits += 1;
            } else if queued.insert(t.clone()) {
                todo.push(t.clone());
            } else {
                self.cache_hits += 1;
            }
        }
        // Trees the checkpoint named as cached: simulated again, counted as the hits they were.
        let ghost: Vec<bool> = match self.ghosts.is_empty() {
            true => vec![false; todo.len()],
            false => todo
                .iter()
                .map(|t| self.ghosts.remove(&t.fingerprint()).is_some())
                .collect(),
        };
        let results = eval.evaluate_all(&todo, self.generation);
        for ((t, r), was_cached) in todo.into_iter().zip(results).zip(ghost) {
            if was_cached {
                self.cache_hits += 1;
            } else {
                self.evaluations += 1;
                self.steps += r.iter().map(|e| u64::from(e.steps)).sum::<u64>();
            }
            self.cache.insert(t, (Arc::new(r), self.generation));
        }
        for &i in which {
            let eps = self.cache[&self.population[i].tree].0.clone();
            self.population[i].fitness = self.cfg.fitness.score(&eps, self.generation);
            self.population[i].scored_at = self.generation;
            self.population[i].cases = if self.cfg.selection.reads_cases() {
                let f = self.cfg.fitness;
                eps.iter()
                    .map(|e| f.case_goodness(e, self.generation))
                    .collect()
            } else {
                Vec::new()
            };
            self.population[i].behaviour = self
                .cfg
                .selection
                .reads_behaviour()
                .then(|| novelty::behaviour(&eps));
        }
    }

    /// Index of the best individual of the current population (first among equals).
    pub fn best_index(&self) -> usize {
        self.best_in(0..self.population.len())
    }

    /// Index of the best individual at `which` (first among equals; `which.start` if empty).
    fn best_in(&self, which: Range<usize>) -> usize {
        let f = self.cfg.fitness;
        let mut best = which.start;
        for i in which {
            if f.better(self.population[i].fitness, self.population[best].fitness) {
                best = i;
            }
        }
        best
    }

    /// Re-scores the whole population under the current generation's fitness (on resume).
    pub fn rescore_all(&mut self, eval: &dyn Evaluator) {
        let all: Vec<usize> = (0..self.population.len()).collect();
        self.score(&all, eval);
    }

    /// Breeds and scores the next generation, layer by layer.
    pub fn step(&mut self, eval: &dyn Evaluator) {
        let inputs = self.selection_inputs();
        let mut next = Generation::default();
        for (l, quota) in layers::quotas(&self.cfg).into_iter().enumerate() {
            let start = next.individuals.len();
            if !(l == 0 && self.restart_layer_zero(quota, &mut next)) {
                self.breed_layer(l, quota, &inputs, &mut next, eval);
            }
            next.layers.push(next.individuals.len() - start);
        }
        if let Some(archive_add) = self.cfg.selection.archive_add() {
            for i in novelty::most_novel(&inputs.novelty, archive_add) {
                self.archive.push(inputs.behaviours[i]);
            }
        }
        self.population = next.individuals;
        self.layers = next.layers;
        self.generation += 1;
        let now = self.generation;
        if eval.varies_by_generation() {
            self.cache.clear();
            self.ghosts.clear();
        } else {
            self.cache
                .retain(|_, (_, used)| *used + CACHE_GENERATIONS >= now);
            self.ghosts
                .retain(|_, used| *used + CACHE_GENERATIONS >= now);
        }
        self.score(&next.fresh, eval);
        self.promote();
        let b = self.best_index();
        if eval.varies_by_generation()
            || self
                .cfg
                .fitness
                .better(self.population[b].fitness, self.best.fitness)
        {
            self.best = self.population[b].clone();
        }
    }

    /// Breeds layer `l`'s `quota` members of the next generation from its breeding pool (the
    /// whole population without age layers): its elite first, MAP-Elites' elites next, then
    /// children.
    fn breed_layer(
        &mut self,
        l: usize,
        quota: usize,
        s: &SelectionInputs,
        next: &mut Generation,
        eval: &dyn Evaluator,
    ) {
        let pool = alps::breeding_pool(&self.layers, l);
        let own = alps::spans(&self.layers)[l].clone();
        let p = || pool.clone();
        let parents = Parents::new(
            self.cfg.selection,
            self.cfg.fitness,
            Standing {
                scores: part(&s.scores, p()),
                cases: || part(&s.cases, p()).iter().map(Vec::as_slice).collect(),
                novelty: part(&s.novelty, p()),
                behaviours: part(&s.behaviours, p()),
                tie_sizes: part(&s.tie_sizes, p()).to_vec(),
            },
        );
        let target = next.individuals.len() + quota;
        let elite = (self.cfg.elitism && quota > 0 && !own.is_empty()).then(|| self.best_in(own));
        if let Some(best) = elite {
            self.carry(best, next, eval);
        }
        self.carry_risen(l, next, eval);
        // MAP-Elites' map persists: the cells' elites are kept, the best first, up to half
        // the population.
        let cells: Vec<usize> = parents.elites().iter().map(|&i| pool.start + i).collect();
        for i in self.best_first(&cells).into_iter().take(quota / 2) {
            if elite != Some(i) {
                self.carry(i, next, eval);
            }
        }
        while next.individuals.len() < target {
            let a = pool.start + parents.pick(&mut self.rng);
            let b = pool.start + parents.pick(&mut self.rng);
            let age = self.child_age(a, b);
            for c in self.offspring(a, b) {
                if next.individuals.len() < target {
                    let c = self.distinct_from(&mut next.seen, c);
                    next.fresh.push(next.individuals.len());
                    next.individuals.push(Individual {
                        age,
                        ..Individual::unscored(c)
                    });
                }
            }
        }
    }

    /// Copies individual `i` into the next generation (a generation older under age
    /// layers), to be scored again when the elite is rescored or the maps change.
    fn carry(&self, i: usize, next: &mut Generation, eval: &dyn Evaluator) {
        next.seen.insert(self.identity(&self.population[i].tree));
        if self.cfg.rescore == EliteRescore::EveryGeneration || eval.varies_by_generation() {
            next.fresh.push(next.individuals.len());
        }
        let mut ind = self.population[i].clone();
        if self.cfg.alps.is_some() {
            ind.age += 1;
        }
        next.individuals.push(ind);
    }

    /// Two children of the parents at `a` and `b`: crossed with P_cross, each mutated with
    /// P_mut.
    fn offspring(&mut self, a: usize, b: usize) -> [Tree; 2] {
        let (pa, pb) = (&self.population[a].tree, &self.population[b].tree);
        let (mut c1, mut c2) = if self.rng.random_bool(self.cfg.p_cross.clamp(0.0, 1.0)) {
            crossover(&self.lang, pa, pb, &self.cfg.operators, &mut self.rng)
        } else {
            (pa.clone(), pb.clone())
        };
        for c in [&mut c1, &mut c2] {
            if self.rng.random_bool(self.cfg.p_mut.clamp(0.0, 1.0)) {
                *c = mutate(&self.lang, c, &self.cfg.operators, &mut self.rng);
            }
        }
        [c1, c2]
    }

    /// `child`, or when breeding keeps duplicates apart and its identity is in `seen`, the
    /// child mutated again until it is new (at most [`DUPLICATE_RETRIES`] times; then the
    /// last try is kept). Records the identity kept.
    fn distinct_from(&mut self, seen: &mut HashSet<Identity>, mut child: Tree) -> Tree {
        if !self.cfg.duplicates.in_breeding() {
            return child;
        }
        for _ in 0..DUPLICATE_RETRIES {
            if seen.insert(self.identity(&child)) {
                return child;
            }
            child = mutate(&self.lang, &child, &self.cfg.operators, &mut self.rng);
        }
        seen.insert(self.identity(&child));
        child
    }

    /// A tree's identity under the run's duplicate rule.
    fn identity(&self, t: &Tree) -> Identity {
        self.cfg.duplicates.identity(&self.lang.grammar, t)
    }

    /// Novelty selection's archive, in the order behaviours joined it.
    pub fn archive(&self) -> &[Behaviour] {
        &self.archive
    }

    /// Statistics of the current population.
    pub fn stats(&self, wall_seconds: f64) -> GenStats {
        let pop: Vec<(f64, &Tree)> = self
            .population
            .iter()
            .map(|i| (i.fitness, &i.tree))
            .collect();
        GenStats {
            best_so_far: self.best.fitness,
            evaluations: self.evaluations,
            cache_hits: self.cache_hits,
            steps: self.steps,
            wall_seconds,
            ..population_stats(self.cfg.fitness, self.generation, &pop)
        }
    }

    /// The individuals at the top of the ranking by fitness, best first (ties in population
    /// order), so that the choice is the same on every machine.
    fn ranking(&self) -> Vec<usize> {
        let all: Vec<usize> = (0..self.population.len()).collect();
        self.best_first(&all)
    }

    /// The individuals `which` ordered from the best score to the worst (equals in their
    /// order).
    fn best_first(&self, which: &[usize]) -> Vec<usize> {
        let f = self.cfg.fitness;
        let mut order = which.to_vec();
        order.sort_by(|&a, &b| {
            let (x, y) = (self.population[a].fitness, self.population[b].fitness);
            if f.better(x, y) {
                std::cmp::Ordering::Less
            } else if f.better(y, x) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        });
        order
    }

    /// Copies of the `k` best individuals, best first: what this island sends to its
    /// neighbour.
    pub fn emigrants(&self, k: usize) -> Vec<Individual> {
        self.ranking()
            .into_iter()
            .take(k)
            .map(|i| self.population[i].clone())
            .collect()
    }

    /// Puts `incoming` in place of the worst individuals (the last of the ranking), keeping
    /// their scores: islands are in the same generation, so scores are comparable. The
    /// best-so-far follows if a newcomer beats it.
    pub fn immigrate(&mut self, incoming: Vec<Individual>) {
        let worst: Vec<usize> = self.ranking().into_iter().rev().collect();
        for (slot, ind) in worst.into_iter().zip(incoming) {
            self.population[slot] = ind;
        }
        let b = self.best_index();
        if self
            .cfg
            .fitness
            .better(self.population[b].fitness, self.best.fitness)
        {
            self.best = self.population[b].clone();
        }
    }
}

#[cfg(test)]
mod tests;
