//! Bloat control (an experiment's `[bloat]` table): pressure towards smaller trees inside
//! selection, so that trees stop growing without gaining fitness. Two classic forms:
//! lexicographic parsimony (Luke & Panait 2002), where size decides only between equals, and
//! the Tarpeian method (Poli 2003), where a share of the larger-than-average trees is made
//! unselectable each generation. Neither touches a tree's recorded fitness or the best so far.

use super::Rng;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// How selection favours smaller trees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Bloat {
    /// Between candidates selection cannot tell apart (a tournament's equal scores,
    /// lexicase's survivors of every case), the smallest wins; ties among those as before.
    Lexicographic,
    /// Each generation, each tree larger than the population's mean size is, with
    /// probability `rate`, given the worst score and −∞ on every lexicase case for this
    /// generation's selection.
    Tarpeian {
        #[serde(default = "default_rate")]
        rate: f64,
    },
}

/// Poli's suggested share of the larger trees struck each generation.
pub const DEFAULT_RATE: f64 = 0.3;

fn default_rate() -> f64 {
    DEFAULT_RATE
}

/// The trees the Tarpeian method strikes this generation: of those larger than the mean of
/// `sizes`, each with probability `rate`, drawn in population order (one draw per larger
/// tree, none for the others).
pub fn tarpeian_struck(sizes: &[usize], rate: f64, rng: &mut Rng) -> Vec<bool> {
    let mean = sizes.iter().sum::<usize>() as f64 / sizes.len().max(1) as f64;
    sizes
        .iter()
        .map(|&s| s as f64 > mean && rng.random_bool(rate.clamp(0.0, 1.0)))
        .collect()
}

/// Of the candidate indices `pool`, those of the smallest size (all of them when `sizes` is
/// empty).
pub fn smallest(pool: &mut Vec<usize>, sizes: &[usize]) {
    if sizes.is_empty() {
        return;
    }
    if let Some(least) = pool.iter().map(|&i| sizes[i]).min() {
        pool.retain(|&i| sizes[i] == least);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::rng_from_seed;

    #[test]
    fn only_trees_above_the_mean_are_struck_about_rate_of_the_time() {
        let sizes: Vec<usize> = (0..2000)
            .map(|i| if i % 2 == 0 { 10 } else { 30 })
            .collect();
        let struck = tarpeian_struck(&sizes, 0.3, &mut rng_from_seed(1));
        assert!(
            struck.iter().step_by(2).all(|&s| !s),
            "small trees are never struck"
        );
        let n = struck.iter().filter(|&&s| s).count();
        assert!((240..360).contains(&n), "{n} of 1000 large trees struck");
        assert_eq!(struck, tarpeian_struck(&sizes, 0.3, &mut rng_from_seed(1)));
        assert!(tarpeian_struck(&[5, 5, 5], 1.0, &mut rng_from_seed(1))
            .iter()
            .all(|&s| !s));
    }

    #[test]
    fn smallest_keeps_the_least_size_only() {
        let mut pool = vec![0, 2, 3];
        smallest(&mut pool, &[4, 1, 2, 2]);
        assert_eq!(pool, vec![2, 3]);
        let mut pool = vec![0, 1];
        smallest(&mut pool, &[]);
        assert_eq!(pool, vec![0, 1]);
    }
}
