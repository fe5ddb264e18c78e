//! Crossover (Algorithm 2) and mutation (Algorithm 3) at non-terminals of the cut types, never
//! inside frozen parts, within a maximum depth; and, where asked for, Gaussian mutation of the
//! evolved constants in place of Algorithm 3.

use super::init::grow;
use super::Rng;
use crate::grammar::{Language, NtId};
use crate::tree::{NodeKind, Tree};
use rand::RngExt;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Limits of the operators.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatorConfig {
    /// Largest height of the evolved part of a tree.
    pub max_depth: u32,
    /// Largest height of a subtree grown by mutation.
    pub mutation_depth: u32,
    /// Re-draws of the cut points before an over-deep offspring is replaced by its parent.
    pub retries: usize,
    /// Gaussian mutation of evolved constants; absent: mutation is Algorithm 3 alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constants: Option<ConstantMutation>,
}

/// Gaussian mutation of evolved constants (an experiment's `[constant_mutation]`): of the
/// mutations of a tree that has free constants, a `share` moves every one of them by a normal
/// step of standard deviation `sigma` × its range, reflected back into the range, instead of
/// replacing a subtree (docs/semantics.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantMutation {
    /// The step's standard deviation as a share of the constant's range (hi − lo).
    pub sigma: f64,
    /// The share of mutations, of trees with free constants, that move constants.
    #[serde(default = "half")]
    pub share: f64,
}

fn half() -> f64 {
    0.5
}

impl Default for OperatorConfig {
    fn default() -> Self {
        OperatorConfig {
            max_depth: 17,
            mutation_depth: 6,
            retries: 8,
            constants: None,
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
            let t = p1.replace(i, p2.subtree(j)).canonical(&lang.grammar);
            if t.evolved_height() <= cfg.max_depth {
                c1 = Some(t);
            }
        }
        if c2.is_none() {
            let t = p2.replace(j, p1.subtree(i)).canonical(&lang.grammar);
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
    if let Some(cm) = cfg.constants {
        let free = free_constants(t);
        if !free.is_empty() && rng.random_bool(cm.share.clamp(0.0, 1.0)) {
            return perturb_constants(lang, t, &free, cm.sigma, rng).canonical(&lang.grammar);
        }
    }
    replace_subtree(lang, t, cfg, rng).canonical(&lang.grammar)
}

/// The unfrozen constant leaves of `t`, in pre-order.
fn free_constants(t: &Tree) -> Vec<usize> {
    (0..t.len())
        .filter(|&i| !t.nodes[i].frozen && matches!(t.nodes[i].kind, NodeKind::Const(_)))
        .collect()
}

/// Moves each constant at `at` by a normal step of `sigma` × its range, in pre-order, folding
/// a value past a bound back inside (reflection, then clamping where one step spans the range
/// more than once), so every value stays one its alternative admits.
fn perturb_constants(lang: &Language, t: &Tree, at: &[usize], sigma: f64, rng: &mut Rng) -> Tree {
    let types = t.types(&lang.grammar);
    let mut out = t.clone();
    for &i in at {
        let NodeKind::Const(bits) = &t.nodes[i].kind else {
            continue;
        };
        let x = f64::from_bits(bits[0]);
        let Some(r) = lang.grammar.constant_range(types[i], x) else {
            continue;
        };
        let (lo, hi) = (r.lo(), r.hi());
        let step = Normal::new(0.0, sigma * (hi - lo)).map_or(0.0, |n| n.sample(rng));
        let mut y = x + step;
        if y < lo {
            y = 2.0 * lo - y;
        } else if y > hi {
            y = 2.0 * hi - y;
        }
        out.nodes[i].kind = NodeKind::Const(vec![y.clamp(lo, hi).to_bits()]);
    }
    out
}

/// Algorithm 3 proper.
fn replace_subtree(lang: &Language, t: &Tree, cfg: &OperatorConfig, rng: &mut Rng) -> Tree {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grammar::{Grammar, Selection};
    use std::sync::Arc;

    fn navplus() -> Language {
        let g = Grammar::load(std::path::Path::new("grammars/navplus.cfg")).unwrap();
        let sel = Selection {
            subsets: vec![1, 2, 3, 4, 5, 6],
            inputs: None,
        };
        Language::new(Arc::new(g), &sel).unwrap()
    }

    /// A tree of the language with at least three free constants.
    fn with_constants(lang: &Language, rng: &mut Rng) -> Tree {
        loop {
            let t = grow(lang, lang.grammar.start, 6, rng);
            if free_constants(&t).len() >= 3 {
                return t;
            }
        }
    }

    #[test]
    fn gaussian_mutation_moves_every_constant_and_nothing_else() {
        let lang = navplus();
        let mut rng = super::super::rng_from_seed(5);
        for sigma in [0.01, 0.3, 10.0] {
            let t = with_constants(&lang, &mut rng);
            let free = free_constants(&t);
            let seed = rng.random::<u64>();
            let draw = || {
                let mut r = super::super::rng_from_seed(seed);
                perturb_constants(&lang, &t, &free, sigma, &mut r)
            };
            let m = draw();
            assert_eq!(m, draw(), "the same generator, the same steps");
            m.check(&lang.grammar).unwrap();
            for (i, (a, b)) in t.nodes.iter().zip(&m.nodes).enumerate() {
                if !free.contains(&i) {
                    assert_eq!(a, b, "node {i} is not a constant");
                    continue;
                }
                let (NodeKind::Const(x), NodeKind::Const(y)) = (&a.kind, &b.kind) else {
                    unreachable!()
                };
                let (x, y) = (f64::from_bits(x[0]), f64::from_bits(y[0]));
                assert!((-1.0..=1.0).contains(&y), "{y} left const(-1, 1)");
                assert_ne!(x, y);
                if sigma == 0.01 {
                    assert!((x - y).abs() < 0.2, "a step of 10 σ: {x} → {y}");
                }
            }
        }
    }

    #[test]
    fn share_decides_between_constants_and_subtrees() {
        let lang = navplus();
        let mut rng = super::super::rng_from_seed(8);
        let t = with_constants(&lang, &mut rng);
        let only = |share: f64| OperatorConfig {
            max_depth: 12,
            constants: Some(ConstantMutation { sigma: 0.1, share }),
            ..OperatorConfig::default()
        };
        let same_shape = |m: &Tree| {
            m.len() == t.len()
                && t.nodes
                    .iter()
                    .zip(&m.nodes)
                    .all(|(a, b)| a.kind == b.kind || matches!(a.kind, NodeKind::Const(_)))
        };
        for _ in 0..20 {
            assert!(same_shape(&mutate(&lang, &t, &only(1.0), &mut rng)));
        }
        let reshaped = (0..20)
            .filter(|_| !same_shape(&mutate(&lang, &t, &only(0.0), &mut rng)))
            .count();
        assert!(
            reshaped >= 10,
            "share 0 is subtree mutation: {reshaped} of 20 reshaped"
        );
    }
}
