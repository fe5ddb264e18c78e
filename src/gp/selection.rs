//! How parents are chosen: the methods an experiment's `[selection]` table names and the
//! chooser each makes of a generation ([`Parents`]): GAlib-style linear scaling and the roulette
//! over it, tournaments, lexicase over per-episode scores ([`super::lexicase`]), tournaments
//! over a blend of fitness and novelty ([`super::novelty`]), and MAP-Elites' uniform choice
//! over behaviour niches ([`super::elites`]).

use super::elites;
use super::lexicase::{CasePool, Epsilon};
use super::novelty::{self, Behaviour};
use super::Rng;
use crate::fitness::FitnessFn;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// How parents are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum SelectionMethod {
    /// Roulette wheel over GAlib-style linearly scaled scores.
    Roulette {
        /// The scaled best is this multiple of the scaled mean (GAlib's default 1.2).
        #[serde(default = "default_multiplier")]
        multiplier: f64,
    },
    /// The best of `size` uniformly drawn individuals.
    Tournament { size: usize },
    /// ε-lexicase over the episodes (one case per map; [`super::lexicase`]).
    Lexicase {
        /// The tolerance on every case; absent: each case's median absolute deviation.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        epsilon: Option<f64>,
        /// With it, each individual's novelty (against this many nearest neighbours,
        /// [`super::novelty`]) is one more case, and the archive grows as under novelty
        /// selection; absent: the episodes alone.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        novelty_k: Option<usize>,
    },
    /// Tournaments over a blend of fitness and novelty ranks, with an archive of behaviours
    /// ([`super::novelty`]).
    Novelty {
        #[serde(default = "novelty_size")]
        size: usize,
        /// Nearest neighbours a novelty averages over.
        #[serde(default = "novelty_k")]
        k: usize,
        /// Share of novelty in the blend.
        #[serde(default = "novelty_weight")]
        weight: f64,
        /// Behaviours archived each generation (the most novel).
        #[serde(default = "novelty_archive_add")]
        archive_add: usize,
    },
    /// MAP-Elites: parents drawn uniformly over the occupied cells of a grid over behaviours,
    /// each cell's elite carried into the next generation ([`super::elites`]).
    MapElites {
        /// Cells a behaviour dimension.
        #[serde(default = "elite_bins")]
        bins: usize,
    },
}

fn elite_bins() -> usize {
    elites::DEFAULT_BINS
}

fn novelty_size() -> usize {
    novelty::DEFAULT_SIZE
}
fn novelty_k() -> usize {
    novelty::DEFAULT_K
}
fn novelty_weight() -> f64 {
    novelty::DEFAULT_WEIGHT
}
fn novelty_archive_add() -> usize {
    novelty::DEFAULT_ARCHIVE_ADD
}

impl SelectionMethod {
    /// Whether selection reads each episode's score, not only the total.
    pub fn reads_cases(self) -> bool {
        matches!(self, SelectionMethod::Lexicase { .. })
    }

    /// Whether selection reads each individual's behaviour.
    pub fn reads_behaviour(self) -> bool {
        self.novelty_k().is_some() || self.elite_bins().is_some()
    }

    /// Cells a behaviour dimension, for MAP-Elites.
    pub fn elite_bins(self) -> Option<usize> {
        match self {
            SelectionMethod::MapElites { bins } => Some(bins),
            _ => None,
        }
    }

    /// The neighbours a novelty averages over, for the methods that read novelty.
    pub fn novelty_k(self) -> Option<usize> {
        match self {
            SelectionMethod::Novelty { k, .. } => Some(k),
            SelectionMethod::Lexicase { novelty_k, .. } => novelty_k,
            _ => None,
        }
    }

    /// Behaviours the archive takes each generation, for the methods that keep one.
    pub fn archive_add(self) -> Option<usize> {
        match self {
            SelectionMethod::Novelty { archive_add, .. } => Some(archive_add),
            SelectionMethod::Lexicase {
                novelty_k: Some(_), ..
            } => Some(novelty::DEFAULT_ARCHIVE_ADD),
            _ => None,
        }
    }
}

fn default_multiplier() -> f64 {
    1.2
}

impl Default for SelectionMethod {
    fn default() -> Self {
        SelectionMethod::Roulette {
            multiplier: default_multiplier(),
        }
    }
}

/// A generation's parent chooser, built once from the population's scores: goodness for the
/// roulette (linearly scaled) and tournaments, the per-episode case pool for lexicase.
pub enum Parents<'a> {
    Roulette(Vec<f64>),
    /// `sizes`: each individual's tree size, to break ties by (empty: ties to the first
    /// drawn).
    Tournament {
        size: usize,
        good: Vec<f64>,
        sizes: Vec<usize>,
    },
    Lexicase(CasePool<'a>),
    /// The elite of each occupied behaviour cell, in cell order.
    Elites(Vec<usize>),
}

/// What selection reads of a population (or of one age layer), member by member; each
/// method reads only its own parts.
pub struct Standing<'a, C: FnOnce() -> Vec<&'a [f64]>> {
    /// Total scores under the fitness.
    pub scores: &'a [f64],
    /// Per-episode scores (and, under lexicase with novelty, the novelty last): asked for by
    /// lexicase alone, so the others never build them.
    pub cases: C,
    /// Novelty, read by novelty selection alone.
    pub novelty: &'a [f64],
    /// Behaviours, read by MAP-Elites alone.
    pub behaviours: &'a [Behaviour],
    /// Tree sizes, when not empty: among candidates selection cannot tell apart the smallest
    /// wins (lexicographic parsimony, [`super::bloat`]).
    pub tie_sizes: Vec<usize>,
}

impl<'a> Parents<'a> {
    /// The chooser `method` makes of a population standing as `s` under `f`.
    pub fn new(
        method: SelectionMethod,
        f: FitnessFn,
        s: Standing<'a, impl FnOnce() -> Vec<&'a [f64]>>,
    ) -> Parents<'a> {
        let Standing {
            scores,
            cases,
            novelty,
            behaviours,
            tie_sizes,
        } = s;
        match method {
            SelectionMethod::Roulette { multiplier } => {
                Parents::Roulette(linear_scaling(&goodness(f, scores), multiplier))
            }
            SelectionMethod::Tournament { size } => Parents::Tournament {
                size,
                good: goodness(f, scores),
                sizes: tie_sizes,
            },
            SelectionMethod::Lexicase { epsilon, .. } => Parents::Lexicase(
                CasePool::new(cases(), epsilon.map_or(Epsilon::Mad, Epsilon::Fixed))
                    .ties_to_smallest(tie_sizes),
            ),
            SelectionMethod::Novelty { size, weight, .. } => Parents::Tournament {
                size,
                good: novelty::blend(&goodness(f, scores), novelty, weight),
                sizes: tie_sizes,
            },
            SelectionMethod::MapElites { bins } => Parents::Elites(elites::elites(
                behaviours,
                &goodness(f, scores),
                &tie_sizes,
                bins,
            )),
        }
    }

    /// The elites MAP-Elites carries into the next generation, in cell order (none for the
    /// other methods).
    pub fn elites(&self) -> &[usize] {
        match self {
            Parents::Elites(e) => e,
            _ => &[],
        }
    }

    /// One parent's index.
    pub fn pick(&self, rng: &mut Rng) -> usize {
        match self {
            Parents::Roulette(weights) => roulette(weights, rng),
            Parents::Tournament { size, good, sizes } => {
                let mut best = rng.random_range(0..good.len());
                for _ in 1..(*size).max(1) {
                    let c = rng.random_range(0..good.len());
                    let smaller = !sizes.is_empty() && sizes[c] < sizes[best];
                    if good[c] > good[best] || (good[c] == good[best] && smaller) {
                        best = c;
                    }
                }
                best
            }
            Parents::Lexicase(pool) => pool.select(rng),
            Parents::Elites(e) => elites::pick(e, rng),
        }
    }
}

/// Goodness of these scores: larger is better whatever the direction; NaN and −∞ count as the
/// worst finite score (0 when none is finite).
fn goodness(f: FitnessFn, scores: &[f64]) -> Vec<f64> {
    let raw: Vec<f64> = scores
        .iter()
        .map(|&x| if f.maximise() { x } else { -x })
        .collect();
    let finite_min = raw
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::INFINITY, f64::min);
    let floor = if finite_min.is_finite() {
        finite_min
    } else {
        0.0
    };
    raw.iter()
        .map(|&x| {
            if x.is_nan() || x == f64::NEG_INFINITY {
                floor
            } else {
                x
            }
        })
        .collect()
}

/// GAlib-style linear scaling (Goldberg): scores are shifted to be non-negative, then mapped to
/// `a·x + b` keeping the mean, with the best at `multiplier` × mean, or, where that would make
/// the worst negative, the worst at 0.
pub fn linear_scaling(good: &[f64], multiplier: f64) -> Vec<f64> {
    if good.is_empty() {
        return Vec::new();
    }
    if good.contains(&f64::INFINITY) {
        return good
            .iter()
            .map(|&x| if x == f64::INFINITY { 1.0 } else { 0.0 })
            .collect();
    }
    let min = good.iter().copied().fold(f64::INFINITY, f64::min);
    let shifted: Vec<f64> = good.iter().map(|x| x - min).collect();
    let max = shifted.iter().copied().fold(0.0, f64::max);
    let avg = shifted.iter().sum::<f64>() / shifted.len() as f64;
    if max <= avg * (1.0 + 1e-12) || max == 0.0 {
        return vec![1.0; good.len()];
    }
    let c = multiplier.max(1.0 + 1e-9);
    let (a, b) = if 0.0 > (c * avg - max) / (c - 1.0) {
        let delta = max - avg;
        ((c - 1.0) * avg / delta, avg * (max - c * avg) / delta)
    } else {
        // The shifted minimum is 0, so this branch maps it to 0.
        (1.0, 0.0)
    };
    shifted.iter().map(|x| (a * x + b).max(0.0)).collect()
}

/// Fitness-proportional choice; uniform if every weight is zero.
pub fn roulette(weights: &[f64], rng: &mut Rng) -> usize {
    let total: f64 = weights.iter().sum();
    if total.is_nan() || total <= 0.0 || !total.is_finite() {
        return rng.random_range(0..weights.len());
    }
    let mut x = rng.random::<f64>() * total;
    for (i, w) in weights.iter().enumerate() {
        if x < *w {
            return i;
        }
        x -= w;
    }
    weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_keeps_the_mean_and_caps_the_best() {
        let s = linear_scaling(&[1.0, 2.0, 3.0, 10.0], 1.2);
        let shifted_mean = (0.0 + 1.0 + 2.0 + 9.0) / 4.0;
        let mean = s.iter().sum::<f64>() / 4.0;
        assert!((mean - shifted_mean).abs() < 1e-9, "{s:?}");
        let best = s.iter().copied().fold(0.0, f64::max);
        // Here the worst would go negative at 1.2 × mean, so the worst is pinned at 0 instead.
        assert!(s[0] >= 0.0 && best <= 9.0 + 1e-9, "{s:?}");
        let flat = linear_scaling(&[-5.0, -5.0], 1.2);
        assert_eq!(flat, vec![1.0, 1.0]);
        // Clustered scores: the best gets exactly 1.2 × the mean.
        let s = linear_scaling(&[10.0, 11.0, 11.0, 12.0], 1.2);
        let mean = s.iter().sum::<f64>() / 4.0;
        assert!((s[3] - 1.2 * mean).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn roulette_picks_in_proportion() {
        let w = [1.0, 2.0, 0.0, 7.0];
        let mut rng = super::super::rng_from_seed(11);
        let mut counts = [0usize; 4];
        let n = 200_000;
        for _ in 0..n {
            counts[roulette(&w, &mut rng)] += 1;
        }
        assert_eq!(counts[2], 0);
        for (i, &wi) in w.iter().enumerate() {
            let expect = wi / 10.0 * n as f64;
            let sd = (n as f64 * wi / 10.0 * (1.0 - wi / 10.0)).sqrt();
            assert!(
                (counts[i] as f64 - expect).abs() < 5.0 * sd + 1.0,
                "slot {i}: {} vs {expect}",
                counts[i]
            );
        }
    }
}
