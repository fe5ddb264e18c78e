//! ε-lexicase selection (La Cava, Spector & Danai 2016) over episodes: each parent is chosen
//! by walking the cases (one episode per map) in a fresh random order and keeping, at each,
//! only the candidates within ε of the best candidate on it, until one is left or the cases
//! run out. A tree that solves the hard maps others fail survives even when its total score
//! is middling, which a tournament over the total would not let it do.
//!
//! The variant is La Cava's semi-dynamic one: ε per case is the median absolute deviation of
//! the whole population's scores on it (fixed for the generation), measured from the best of
//! the candidates still in the pool. `epsilon = 0` gives plain lexicase.

use super::stats::median;
use super::Rng;
use rand::RngExt;

/// The per-case scores of a population, larger is better, ready to select from.
pub struct CasePool<'a> {
    /// `cases[i][k]`: individual i's score on case k (NaN already mapped to −∞).
    cases: Vec<&'a [f64]>,
    /// The tolerance of each case.
    epsilon: Vec<f64>,
    /// Each individual's tree size when the survivors of every case go to the smallest
    /// (empty: to a uniform draw among them all).
    sizes: Vec<usize>,
}

/// How ε is chosen per case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Epsilon {
    /// The median absolute deviation of the population's scores on the case.
    Mad,
    /// The same tolerance for every case (0: plain lexicase).
    Fixed(f64),
}

impl<'a> CasePool<'a> {
    /// A pool over `cases` (one slice per individual). Individuals scored on fewer cases than
    /// the others are compared on the cases they all share.
    pub fn new(cases: Vec<&'a [f64]>, epsilon: Epsilon) -> CasePool<'a> {
        let shared = cases.iter().map(|c| c.len()).min().unwrap_or(0);
        let cases: Vec<&[f64]> = cases.into_iter().map(|c| &c[..shared]).collect();
        let epsilon = (0..shared)
            .map(|k| match epsilon {
                Epsilon::Fixed(e) => e,
                Epsilon::Mad => mad(cases.iter().map(|c| c[k])),
            })
            .collect();
        CasePool {
            cases,
            epsilon,
            sizes: Vec::new(),
        }
    }

    /// The same pool, whose walks end on the smallest of their survivors (`sizes`: each
    /// individual's tree size; empty: no preference).
    pub fn ties_to_smallest(mut self, sizes: Vec<usize>) -> CasePool<'a> {
        self.sizes = sizes;
        self
    }

    /// The tolerance of each case.
    pub fn epsilon(&self) -> &[f64] {
        &self.epsilon
    }

    /// One parent's index. Draws the case order, then one of the survivors, from `rng`.
    pub fn select(&self, rng: &mut Rng) -> usize {
        let n = self.cases.len();
        let mut pool: Vec<usize> = (0..n).collect();
        let mut order: Vec<usize> = (0..self.epsilon.len()).collect();
        // Fisher–Yates, drawn lazily: the walk often ends after a few cases.
        for pos in 0..order.len() {
            if pool.len() <= 1 {
                break;
            }
            let pick = rng.random_range(pos..order.len());
            order.swap(pos, pick);
            let k = order[pos];
            let best = pool
                .iter()
                .map(|&i| self.cases[i][k])
                .fold(f64::NEG_INFINITY, f64::max);
            let floor = best - self.epsilon[k];
            pool.retain(|&i| {
                let x = self.cases[i][k];
                x >= floor || x == best
            });
        }
        super::bloat::smallest(&mut pool, &self.sizes);
        pool[rng.random_range(0..pool.len())]
    }
}

/// The median absolute deviation of the finite values (0 when fewer than two).
fn mad(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return 0.0;
    }
    let m = median(&mut v);
    let mut dev: Vec<f64> = v.iter().map(|x| (x - m).abs()).collect();
    median(&mut dev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::rng_from_seed;

    fn counts(cases: &[Vec<f64>], eps: Epsilon, draws: usize) -> Vec<usize> {
        let pool = CasePool::new(cases.iter().map(|c| c.as_slice()).collect(), eps);
        let mut rng = rng_from_seed(7);
        let mut n = vec![0; cases.len()];
        for _ in 0..draws {
            n[pool.select(&mut rng)] += 1;
        }
        n
    }

    #[test]
    fn specialists_survive_where_the_total_would_drop_them() {
        // 0 and 1 each solve one case; 2 is middling on both (the best total); 3 is dominated.
        let cases = vec![
            vec![1.0, 0.0],
            vec![0.0, 1.0],
            vec![0.6, 0.6],
            vec![0.1, 0.1],
        ];
        let n = counts(&cases, Epsilon::Fixed(0.0), 4000);
        assert_eq!(n[2], 0, "{n:?}: the generalist is never best on a case");
        assert_eq!(n[3], 0, "{n:?}");
        assert!(
            n[0] > 1800 && n[1] > 1800,
            "{n:?}: each specialist about half"
        );
    }

    #[test]
    fn epsilon_keeps_the_near_best() {
        let cases = vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![0.95, 0.95]];
        let n = counts(&cases, Epsilon::Fixed(0.1), 3000);
        // Within 0.1 of the best on every case, the generalist survives every walk.
        assert!(n[2] > 900, "{n:?}");
    }

    #[test]
    fn a_dominating_individual_is_always_chosen() {
        let cases = vec![
            vec![0.2, 0.3, 0.4],
            vec![0.9, 0.9, 0.9],
            vec![0.5, 0.1, 0.0],
        ];
        assert_eq!(counts(&cases, Epsilon::Mad, 500), vec![0, 500, 0]);
    }

    #[test]
    fn ties_are_broken_uniformly_and_minus_infinity_is_worst() {
        let cases = vec![vec![1.0, 1.0], vec![1.0, 1.0], vec![f64::NEG_INFINITY, 1.0]];
        let n = counts(&cases, Epsilon::Fixed(0.0), 4000);
        assert_eq!(n[2], 0, "{n:?}");
        assert!((1800..2200).contains(&n[0]), "{n:?}");
        // An all −∞ case keeps everyone.
        let cases = vec![vec![f64::NEG_INFINITY], vec![f64::NEG_INFINITY]];
        let n = counts(&cases, Epsilon::Mad, 1000);
        assert!(n[0] > 400 && n[1] > 400, "{n:?}");
    }

    #[test]
    fn ties_go_to_the_smallest_when_asked() {
        let cases = [
            vec![1.0, 1.0],
            vec![1.0, 1.0],
            vec![1.0, 1.0],
            vec![0.0, 1.0],
        ];
        let pool = CasePool::new(cases.iter().map(|c| c.as_slice()).collect(), Epsilon::Mad)
            .ties_to_smallest(vec![9, 4, 7, 1]);
        let mut rng = rng_from_seed(3);
        // Individual 3 is smallest but loses case 0; of the three survivors 1 is smallest.
        assert!((0..200).all(|_| pool.select(&mut rng) == 1));
    }

    #[test]
    fn mad_per_case() {
        let cases = [
            vec![1.0, 5.0],
            vec![2.0, 5.0],
            vec![4.0, 5.0],
            vec![10.0, 5.0],
        ];
        let pool = CasePool::new(cases.iter().map(|c| c.as_slice()).collect(), Epsilon::Mad);
        // Case 0: median 3, deviations 2, 1, 1, 7 → 1.5; case 1: all equal → 0.
        assert_eq!(pool.epsilon(), &[1.5, 0.0]);
        assert_eq!(mad([f64::NEG_INFINITY, 2.0].into_iter()), 0.0);
    }

    #[test]
    fn the_same_seed_selects_the_same_parents() {
        let cases: Vec<Vec<f64>> = (0..50)
            .map(|i| (0..8).map(|k| ((i * 7 + k * 13) % 11) as f64).collect())
            .collect();
        assert_eq!(
            counts(&cases, Epsilon::Mad, 300),
            counts(&cases, Epsilon::Mad, 300)
        );
    }
}
