//! The age-layered population structure (ALPS; G. S. Hornby, "ALPS: the age-layered
//! population structure for reducing the problem of premature convergence", GECCO 2006).
//!
//! The population is split into layers by age, the number of generations since the oldest
//! random tree a lineage descends from was made: a random tree is 0, a child is one older than
//! its older parent, a carried elite one older than it was. Every `age_gap` generations layer 0
//! is replaced by new random trees, so the search keeps starting afresh without discarding
//! what it found; each layer breeds from itself and the layer below, and a member that grows
//! too old for its layer moves up, where it must beat the members there to stay. Young
//! lineages thus compete only with young ones until they are good enough to rise.
//!
//! This file holds the policy (limits, quotas, which layers breed, who moves up); the GA
//! ([`super::ga`]) applies it.

use serde::{Deserialize, Serialize};
use std::ops::Range;

/// How the age limits grow from one layer to the next: layer `l` keeps ages below
/// `age_gap × factor(l)`, the top layer keeps every age.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Aging {
    /// 1, 2, 3, 4, …
    Linear,
    /// Hornby's 1, 2, 4, 9, 16, 25, … (l² from layer 2 on).
    #[default]
    Polynomial,
    /// 1, 2, 4, 8, 16, …
    Exponential,
}

impl Aging {
    /// The factor of layer `l`'s age limit.
    pub fn factor(self, l: usize) -> u64 {
        let l = l as u64;
        match self {
            Aging::Linear => l + 1,
            Aging::Polynomial if l < 2 => l + 1,
            Aging::Polynomial => l * l,
            Aging::Exponential => 1u64.checked_shl(l as u32).unwrap_or(u64::MAX),
        }
    }
}

/// The `[alps]` table of an experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlpsConfig {
    /// Layers the population is split into (the experiment's `population` shared among them).
    pub layers: usize,
    /// Generations between two fresh starts of layer 0, and the unit of the age limits.
    pub age_gap: u64,
    pub aging: Aging,
}

impl Default for AlpsConfig {
    fn default() -> Self {
        AlpsConfig {
            layers: 4,
            age_gap: 4,
            aging: Aging::Polynomial,
        }
    }
}

impl AlpsConfig {
    /// The age below which a member may stay in layer `l` (None: the top layer, any age).
    pub fn age_limit(&self, l: usize) -> Option<u64> {
        (l + 1 < self.layers).then(|| self.age_gap.saturating_mul(self.aging.factor(l)))
    }

    /// Each layer's share of a population of `n`: as even as can be, the lower layers taking
    /// the remainder.
    pub fn quotas(&self, n: usize) -> Vec<usize> {
        let k = self.layers.max(1);
        (0..k).map(|l| n / k + usize::from(l < n % k)).collect()
    }

    /// Whether generation `g` starts layer 0 afresh instead of breeding it.
    pub fn restarts(&self, g: u64) -> bool {
        g > 0 && g.is_multiple_of(self.age_gap.max(1))
    }
}

/// Where each layer's members sit in a population ordered by layer of these sizes.
pub fn spans(sizes: &[usize]) -> Vec<Range<usize>> {
    let mut start = 0;
    sizes
        .iter()
        .map(|&s| {
            start += s;
            start - s..start
        })
        .collect()
}

/// The members layer `l` breeds from: itself and the layer below, contiguous in a population
/// ordered by layer; when both are empty, the nearest non-empty layer below (layer 0 never
/// is, so neither is the pool of a population that is not empty).
pub fn breeding_pool(sizes: &[usize], l: usize) -> Range<usize> {
    let spans = spans(sizes);
    let lowest = l.saturating_sub(1);
    let pool = spans[lowest].start..spans[l].end;
    if !pool.is_empty() {
        return pool;
    }
    spans[..lowest]
        .iter()
        .rev()
        .find(|s| !s.is_empty())
        .cloned()
        .unwrap_or(pool)
}

/// The layers after this generation's members have moved up: `layers` holds each layer's
/// members (indices), `age` and `better` tell about a member. Going up from layer 0, the
/// members too old for their layer join the next one, and a layer holding more than its
/// quota keeps its best (the earlier among equals: residents before newcomers); the rest die.
pub fn promote(
    cfg: &AlpsConfig,
    layers: Vec<Vec<usize>>,
    quotas: &[usize],
    age: impl Fn(usize) -> u64,
    better: impl Fn(usize, usize) -> bool,
) -> Vec<Vec<usize>> {
    let mut rising: Vec<usize> = Vec::new();
    let mut out = Vec::with_capacity(layers.len());
    for (l, members) in layers.into_iter().enumerate() {
        let candidates: Vec<usize> = members.into_iter().chain(rising.drain(..)).collect();
        let (mut stay, up): (Vec<usize>, Vec<usize>) = match cfg.age_limit(l) {
            Some(limit) => candidates.into_iter().partition(|&i| age(i) < limit),
            None => (candidates, Vec::new()),
        };
        rising = up;
        if stay.len() > quotas[l] {
            // Stable: equals keep their order.
            stay.sort_by(|&a, &b| match (better(a, b), better(b, a)) {
                (true, _) => std::cmp::Ordering::Less,
                (_, true) => std::cmp::Ordering::Greater,
                _ => std::cmp::Ordering::Equal,
            });
            stay.truncate(quotas[l]);
        }
        out.push(stay);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(layers: usize, age_gap: u64, aging: Aging) -> AlpsConfig {
        AlpsConfig {
            layers,
            age_gap,
            aging,
        }
    }

    #[test]
    fn limits_follow_the_aging_scheme_and_the_top_layer_has_none() {
        let limits = |a: AlpsConfig| (0..a.layers).map(|l| a.age_limit(l)).collect::<Vec<_>>();
        let some = |v: &[u64]| v.iter().map(|&x| Some(x)).chain([None]).collect::<Vec<_>>();
        assert_eq!(
            limits(cfg(6, 3, Aging::Polynomial)),
            some(&[3, 6, 12, 27, 48])
        );
        assert_eq!(limits(cfg(4, 2, Aging::Linear)), some(&[2, 4, 6]));
        assert_eq!(limits(cfg(4, 5, Aging::Exponential)), some(&[5, 10, 20]));
        assert_eq!(limits(cfg(2, 7, Aging::Polynomial)), some(&[7]));
        assert_eq!(
            cfg(70, u64::MAX, Aging::Exponential).age_limit(68),
            Some(u64::MAX)
        );
    }

    #[test]
    fn quotas_share_the_population_and_restarts_come_every_gap() {
        assert_eq!(cfg(4, 4, Aging::Linear).quotas(10), vec![3, 3, 2, 2]);
        assert_eq!(cfg(3, 4, Aging::Linear).quotas(300), vec![100; 3]);
        let a = cfg(3, 4, Aging::Linear);
        let r: Vec<u64> = (0..13).filter(|&g| a.restarts(g)).collect();
        assert_eq!(r, vec![4, 8, 12]);
    }

    #[test]
    fn a_layer_breeds_from_itself_and_the_one_below_or_the_nearest_filled() {
        assert_eq!(breeding_pool(&[3, 2, 4], 0), 0..3);
        assert_eq!(breeding_pool(&[3, 2, 4], 2), 3..9);
        assert_eq!(breeding_pool(&[3, 0, 4], 1), 0..3);
        assert_eq!(breeding_pool(&[3, 0, 0, 4], 2), 0..3);
        assert_eq!(breeding_pool(&[3, 0, 0, 4], 3), 3..7);
    }

    #[test]
    fn too_old_members_move_up_and_a_full_layer_keeps_its_best() {
        // Limits 2, 4, none; quotas 2 each. Larger index = better, except ties below.
        let a = cfg(3, 2, Aging::Linear);
        let ages = [0, 2, 1, 3, 4, 5, 9];
        let layers = vec![vec![0, 1, 2], vec![3, 4], vec![5, 6]];
        let out = promote(&a, layers, &[2, 2, 2], |i| ages[i], |x, y| x > y);
        // 1 (age 2) leaves layer 0; layer 1 gets 3, 1 (4 is too old, rises); layer 2 keeps
        // the best two of 5, 6, 4.
        assert_eq!(out, vec![vec![0, 2], vec![3, 1], vec![6, 5]]);
        // Among equals residents stay before newcomers; the top layer keeps any age.
        let b = cfg(2, 2, Aging::Linear);
        let out = promote(
            &b,
            vec![vec![1, 0], vec![6]],
            &[1, 1],
            |i| ages[i],
            |_, _| false,
        );
        assert_eq!(out, vec![vec![0], vec![6]]);
    }
}
