//! MAP-Elites (Mouret & Clune 2015) inside the generational GA: a generation's individuals are
//! binned by their behaviour ([`super::novelty::behaviour`]: progress, wander, reached,
//! contact, each in [0, 1]) into a grid of `bins` cells a dimension; each occupied cell keeps
//! its best individual, its **elite**. Parents are drawn uniformly over the occupied cells
//! (each cell's elite), and the elites are carried into the next generation, so the map of
//! niches persists from generation to generation as the population (docs/semantics.md,
//! "Selection").

use super::novelty::Behaviour;
use super::Rng;
use rand::RngExt;

/// Cells a dimension by default: 3⁴ = 81 cells at most.
pub const DEFAULT_BINS: usize = 3;

/// The grid cell of `b` with `bins` cells a dimension: each number `x` falls in cell
/// `min(⌊x · bins⌋, bins − 1)` (a NaN in cell 0), the cells numbered dimension by dimension,
/// the first dimension the most significant.
pub fn cell(b: &Behaviour, bins: usize) -> usize {
    b.iter().fold(0, |at, &x| {
        let k = if x.is_nan() {
            0
        } else {
            ((x.clamp(0.0, 1.0) * bins as f64) as usize).min(bins - 1)
        };
        at * bins + k
    })
}

/// The elite of every occupied cell, in the order of the cells' numbers: the individual of
/// the cell with the highest `good` (larger is better), ties to the smaller tree where
/// `sizes` is not empty (lexicographic parsimony), then to the lower index.
pub fn elites(behaviours: &[Behaviour], good: &[f64], sizes: &[usize], bins: usize) -> Vec<usize> {
    let mut best: std::collections::BTreeMap<usize, usize> = Default::default();
    for (i, b) in behaviours.iter().enumerate() {
        let e = best.entry(cell(b, bins)).or_insert(i);
        let smaller = !sizes.is_empty() && sizes[i] < sizes[*e];
        if good[i] > good[*e] || (good[i] == good[*e] && smaller) {
            *e = i;
        }
    }
    best.into_values().collect()
}

/// One parent: the elite of a uniformly drawn occupied cell.
pub fn pick(elites: &[usize], rng: &mut Rng) -> usize {
    elites[rng.random_range(0..elites.len())]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_split_each_dimension_and_keep_the_edges_inside() {
        assert_eq!(cell(&[0.0, 0.0, 0.0, 0.0], 3), 0);
        assert_eq!(cell(&[1.0, 1.0, 1.0, 1.0], 3), 80);
        assert_eq!(cell(&[0.34, 0.0, 0.0, 0.0], 3), 27);
        assert_eq!(cell(&[0.0, 0.0, 0.0, 0.5], 3), 1);
        assert_eq!(cell(&[f64::NAN, 2.0, -1.0, 0.99], 2), 0b0101);
    }

    #[test]
    fn each_cell_keeps_its_best_ties_to_the_smaller_then_the_first() {
        let far = [1.0, 0.0, 1.0, 0.0];
        let near = [0.1, 0.0, 0.0, 0.0];
        let bs = [far, near, far, near, far];
        let good = [0.5, 0.2, 0.9, 0.2, 0.9];
        // `near`'s cell (0) comes before `far`'s (60); 1 and 3 tie, and 1 is first.
        assert_eq!(elites(&bs, &good, &[], 3), vec![1, 2]);
        // With sizes, the smaller of the equals wins.
        assert_eq!(elites(&bs, &good, &[5, 9, 7, 4, 3], 3), vec![3, 4]);
    }

    #[test]
    fn parents_are_uniform_over_the_cells() {
        let mut rng = super::super::rng_from_seed(3);
        let cells = [4, 9];
        let nines = (0..10_000).filter(|_| pick(&cells, &mut rng) == 9).count();
        assert!((4_700..5_300).contains(&nines), "{nines}");
    }
}
