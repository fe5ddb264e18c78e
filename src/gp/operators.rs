//! Crossover (Algorithm 2) and mutation (Algorithm 3) at non-terminals of the cut types, never
//! inside frozen parts, within a maximum depth.

use super::init::grow;
use super::Rng;
use crate::grammar::{Language, NtId};
use crate::tree::Tree;
use rand::RngExt;

/// Limits of the operators.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatorConfig {
    /// Largest height of the evolved part of a tree.
    pub max_depth: u32,
    /// Largest height of a subtree grown by mutation.
    pub mutation_depth: u32,
    /// Re-draws of the cut points before an over-deep offspring is replaced by its parent.
    pub retries: usize,
}

impl Default for OperatorConfig {
    fn default() -> Self {
        OperatorConfig {
            max_depth: 17,
            mutation_depth: 6,
            retries: 8,
        }
    }
}

/// Nodes where crossover and mutation may cut: unfrozen, of a cut type. Returns `(node,
/// type, depth below the nearest free root)`.
pub fn cut_points(lang: &Language, t: &Tree) -> Vec<(usize, NtId, u32)> {
    let types = t.types(&lang.grammar);
    let mut depth = vec![0u32; t.len()];
    for i in 0..t.len() {
        for c in t.children(i) {
            // Depth counts from each free root: frozen parents do not add to it.
            depth[c] = if t.nodes[i].frozen { 0 } else { depth[i] + 1 };
        }
    }
    (0..t.len())
        .filter(|&i| !t.nodes[i].frozen && lang.cut_types[types[i]])
        .map(|i| (i, types[i], depth[i]))
        .collect()
}

/// Algorithm 2: swaps the subtrees below two nodes of the same type, the pair drawn uniformly
/// from all same-type pairs. An offspring over `max_depth` is redrawn up to `retries` times,
/// then replaced by a copy of its parent (Koza's rule).
pub fn crossover(
    lang: &Language,
    p1: &Tree,
    p2: &Tree,
    cfg: &OperatorConfig,
    rng: &mut Rng,
) -> (Tree, Tree) {
    let a = cut_points(lang, p1);
    let b = cut_points(lang, p2);
    let pairs: Vec<(usize, usize)> = a
        .iter()
        .flat_map(|&(i, ti, _)| {
            b.iter()
                .filter(move |&&(_, tj, _)| tj == ti)
                .map(move |&(j, _, _)| (i, j))
        })
        .collect();
    if pairs.is_empty() {
        return (p1.clone(), p2.clone());
    }
    let (mut c1, mut c2) = (None, None);
    for _ in 0..=cfg.retries {
        let (i, j) = pairs[rng.random_range(0..pairs.len())];
        if c1.is_none() {
            let t = p1.replace(i, p2.subtree(j));
            if t.evolved_height() <= cfg.max_depth {
                c1 = Some(t);
            }
        }
        if c2.is_none() {
            let t = p2.replace(j, p1.subtree(i));
            if t.evolved_height() <= cfg.max_depth {
                c2 = Some(t);
            }
        }
        if c1.is_some() && c2.is_some() {
            break;
        }
    }
    (
        c1.unwrap_or_else(|| p1.clone()),
        c2.unwrap_or_else(|| p2.clone()),
    )
}

/// Algorithm 3: replaces the subtree below a random cut point by a new one grown with
/// Algorithm 1, no deeper than `mutation_depth` nor than the depth limit leaves room for.
pub fn mutate(lang: &Language, t: &Tree, cfg: &OperatorConfig, rng: &mut Rng) -> Tree {
    let points: Vec<(usize, NtId, u32)> = cut_points(lang, t)
        .into_iter()
        .filter(|&(_, nt, d)| {
            let room = cfg.max_depth.saturating_sub(d);
            lang.nt_min(nt)
                .is_some_and(|m| m <= room.min(cfg.mutation_depth))
        })
        .collect();
    if points.is_empty() {
        return t.clone();
    }
    let (i, nt, d) = points[rng.random_range(0..points.len())];
    let budget = cfg.max_depth.saturating_sub(d).min(cfg.mutation_depth);
    let sub = grow(lang, nt, budget, rng);
    t.replace(i, &sub.nodes)
}
