//! What selection reads of a generation: each individual's score, per-episode cases,
//! behaviour, novelty and size, computed once before the layers are bred (the Tarpeian strike
//! drawn here, over the whole population).

use super::{novelty, tarpeian_struck, Behaviour, Bloat, Ga, SelectionMethod};
use std::ops::Range;

/// What selection reads of the current population, one entry per individual (empty where the
/// method reads none), computed once a generation.
pub(super) struct SelectionInputs {
    pub(super) scores: Vec<f64>,
    pub(super) cases: Vec<Vec<f64>>,
    pub(super) novelty: Vec<f64>,
    pub(super) behaviours: Vec<Behaviour>,
    pub(super) tie_sizes: Vec<usize>,
}

/// `v`'s entries at `r`, or none when `v` holds none.
pub(super) fn part<T>(v: &[T], r: Range<usize>) -> &[T] {
    v.get(r).unwrap_or(&[])
}

impl Ga {
    /// The population's scores, cases, behaviours, novelty and sizes as this generation's
    /// selection reads them.
    pub(super) fn selection_inputs(&mut self) -> SelectionInputs {
        let behaviours = match self.cfg.selection.reads_behaviour() {
            true => self.behaviours(),
            false => Vec::new(),
        };
        let novelty = match self.cfg.selection.novelty_k() {
            Some(k) => novelty::novelty(&behaviours, &self.archive, k),
            None => Vec::new(),
        };
        let (scores, cases) = self.selection_scores(&novelty);
        let tie_sizes = match self.cfg.bloat {
            Some(Bloat::Lexicographic) => self.population.iter().map(|i| i.tree.len()).collect(),
            _ => Vec::new(),
        };
        SelectionInputs {
            scores,
            cases,
            novelty,
            behaviours,
            tie_sizes,
        }
    }

    /// Each individual's total score and, for lexicase, its cases (its novelty last when
    /// lexicase reads novelty), as this generation's selection sees them: under the Tarpeian
    /// method the struck trees get the worst score and −∞ on every case.
    fn selection_scores(&mut self, novelty: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let mut scores: Vec<f64> = self.population.iter().map(|i| i.fitness).collect();
        let mut cases: Vec<Vec<f64>> = match self.cfg.selection {
            SelectionMethod::Lexicase { novelty_k, .. } => self
                .population
                .iter()
                .enumerate()
                .map(|(k, i)| {
                    let last = novelty_k.map(|_| novelty[k]);
                    i.cases.iter().copied().chain(last).collect()
                })
                .collect(),
            _ => Vec::new(),
        };
        if let Some(Bloat::Tarpeian { rate }) = self.cfg.bloat {
            let sizes: Vec<usize> = self.population.iter().map(|i| i.tree.len()).collect();
            for (i, struck) in tarpeian_struck(&sizes, rate, &mut self.rng)
                .into_iter()
                .enumerate()
            {
                if struck {
                    // goodness() reads NaN as the worst score of the population.
                    scores[i] = f64::NAN;
                    if let Some(c) = cases.get_mut(i) {
                        c.fill(f64::NEG_INFINITY);
                    }
                }
            }
        }
        (scores, cases)
    }

    /// Each individual's behaviour (zeros for one scored without it).
    pub(super) fn behaviours(&self) -> Vec<Behaviour> {
        self.population
            .iter()
            .map(|i| i.behaviour.unwrap_or_default())
            .collect()
    }
}
