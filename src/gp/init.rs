//! Algorithm 1 and §2.3: random trees by the grow and full methods, and ramped half-and-half
//! without duplicates. With a template, only its holes are generated and depths count from
//! each hole.

use super::distinct::{Duplicates, Identity};
use super::{GpError, Rng};
use crate::grammar::{AltId, Language, NtId, Rhs, Template};
use crate::tree::{const_kind, Node, NodeKind, Tree};
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// How the initial population is made (`[init] method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PopulationInit {
    /// Koza's ramped half-and-half over `d_min..=d_max` (§2.3).
    #[default]
    Ramped,
    /// Every tree by the grow method at `d_max`.
    Grow,
    /// Every tree by the full method at `d_max`.
    Full,
}

/// How the initial population is made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitConfig {
    pub method: PopulationInit,
    pub d_min: u32,
    pub d_max: u32,
    /// Redraws of a duplicate before giving up.
    pub tries: usize,
}

impl Default for InitConfig {
    fn default() -> Self {
        InitConfig {
            method: PopulationInit::Ramped,
            d_min: 3,
            d_max: 6,
            tries: 1000,
        }
    }
}

/// How one new tree is grown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitMethod {
    /// Any alternative whose minDS fits the depth left: trees of any shape up to the depth.
    Grow,
    /// Alternatives that also reach the depth left: every leaf at the full depth.
    Full,
}

/// A subtree of type `nt` no deeper than `depth`, by the grow method.
pub fn grow(lang: &Language, nt: NtId, depth: u32, rng: &mut Rng) -> Tree {
    build(lang, nt, depth, InitMethod::Grow, rng)
}

/// A subtree of type `nt` of depth `depth`, by the full method. Where the grammar has no
/// alternative that reaches the depth left, the deepest one available is taken (documented in
/// docs/semantics.md): the tree is then as full as the grammar allows.
pub fn full(lang: &Language, nt: NtId, depth: u32, rng: &mut Rng) -> Tree {
    build(lang, nt, depth, InitMethod::Full, rng)
}

fn build(lang: &Language, nt: NtId, depth: u32, method: InitMethod, rng: &mut Rng) -> Tree {
    let mut nodes = Vec::new();
    expand(lang, nt, depth, method, rng, &mut nodes);
    Tree { nodes }
}

/// Expands `nt` with `left` derivation steps allowed, appending the subtree in pre-order.
fn expand(
    lang: &Language,
    nt: NtId,
    left: u32,
    method: InitMethod,
    rng: &mut Rng,
    out: &mut Vec<Node>,
) {
    let alt = choose(lang, nt, left, method, rng);
    let at = out.len();
    let kind = match &lang.grammar.alts[alt].rhs {
        Rhs::Random(r) => const_kind(&[r.at(rng.random::<f64>())]),
        _ => NodeKind::Alt(alt),
    };
    out.push(Node {
        kind,
        size: 1,
        frozen: false,
    });
    for &child in lang.grammar.alts[alt].rhs.children() {
        expand(lang, child, left.saturating_sub(1), method, rng, out);
    }
    out[at].size = (out.len() - at) as u32;
}

fn choose(lang: &Language, nt: NtId, left: u32, method: InitMethod, rng: &mut Rng) -> AltId {
    let alts = &lang.by_nt[nt];
    let fits: Vec<AltId> = alts
        .iter()
        .copied()
        .filter(|&a| lang.alt_min(a) <= left)
        .collect();
    // Callers keep `left` at or above the non-terminal's minDS; should they not, the
    // shallowest alternatives still finish the tree.
    let fits = if fits.is_empty() {
        let m = alts
            .iter()
            .map(|&a| lang.alt_min(a))
            .min()
            .expect("productive");
        alts.iter()
            .copied()
            .filter(|&a| lang.alt_min(a) == m)
            .collect()
    } else {
        fits
    };
    let pool: Vec<AltId> = match method {
        InitMethod::Grow => fits,
        InitMethod::Full => {
            let reach: Vec<AltId> = fits
                .iter()
                .copied()
                .filter(|&a| lang.alt_max(a).at_least(left))
                .collect();
            if reach.is_empty() {
                let deepest = fits
                    .iter()
                    .map(|&a| lang.alt_max(a))
                    .max()
                    .expect("non-empty");
                fits.into_iter()
                    .filter(|&a| lang.alt_max(a) == deepest)
                    .collect()
            } else {
                reach
            }
        }
    };
    pool[rng.random_range(0..pool.len())]
}

/// One new individual: a whole tree of the start symbol, or a template with its holes grown;
/// in its canonical derivation ([`Tree::canonical`]), as every tree evolution makes.
pub fn individual(
    lang: &Language,
    template: Option<&Template>,
    method: InitMethod,
    depth: u32,
    rng: &mut Rng,
) -> Tree {
    let g = &lang.grammar;
    let t = match template {
        None => build(lang, g.start, depth, method, rng),
        Some(t) => Tree::from_template(g, t, |nt| build(lang, nt, depth, method, rng)),
    };
    t.canonical(g)
}

/// The smallest depth at which the language (or the template's holes) has a tree.
pub fn min_depth(lang: &Language, template: Option<&Template>) -> u32 {
    match template {
        None => lang
            .nt_min(lang.grammar.start)
            .expect("start is productive"),
        Some(t) => t
            .nodes
            .iter()
            .filter_map(|n| match n {
                crate::grammar::TemplateNode::Hole(nt) => lang.nt_min(*nt),
                _ => None,
            })
            .max()
            .unwrap_or(1),
    }
}

/// Koza's ramped half-and-half over depths `dmin..=dmax` (§2.3): equal groups per depth, half
/// grow and half full in each (an odd group's last tree takes a random method), the remainder
/// a random depth and method; duplicates are redrawn up to `tries` times each.
pub fn ramped_half_and_half(
    lang: &Language,
    template: Option<&Template>,
    n: usize,
    dmin: u32,
    dmax: u32,
    tries: usize,
    rng: &mut Rng,
) -> Result<Vec<Tree>, GpError> {
    let depths = Depths { dmin, dmax, tries };
    ramped_distinct(lang, template, n, depths, Duplicates::Kept, rng)
}

/// The depths and redraws of an initialisation.
#[derive(Clone, Copy)]
struct Depths {
    dmin: u32,
    dmax: u32,
    tries: usize,
}

/// Ramped half-and-half with no two trees of the same identity under `dups`.
fn ramped_distinct(
    lang: &Language,
    template: Option<&Template>,
    n: usize,
    Depths { dmin, dmax, tries }: Depths,
    dups: Duplicates,
    rng: &mut Rng,
) -> Result<Vec<Tree>, GpError> {
    let least = min_depth(lang, template);
    if dmax < least {
        return Err(GpError::DepthTooSmall {
            depth: dmax,
            min: least,
        });
    }
    let dmin = dmin.max(least).min(dmax);
    let depths: Vec<u32> = (dmin..=dmax).collect();
    let per = n / depths.len();
    let mut plan: Vec<(u32, Option<InitMethod>)> = Vec::with_capacity(n);
    for &d in &depths {
        for k in 0..per {
            let m = if per % 2 == 1 && k == per - 1 {
                None
            } else if k < per / 2 {
                Some(InitMethod::Grow)
            } else {
                Some(InitMethod::Full)
            };
            plan.push((d, m));
        }
    }
    while plan.len() < n {
        plan.push((depths[rng.random_range(0..depths.len())], None));
    }
    let mut seen: HashSet<Identity> = HashSet::with_capacity(n);
    let mut out = Vec::with_capacity(n);
    for (depth, method) in plan {
        let mut made = None;
        for _ in 0..tries {
            let m = method.unwrap_or_else(|| {
                if rng.random_bool(0.5) {
                    InitMethod::Grow
                } else {
                    InitMethod::Full
                }
            });
            let t = individual(lang, template, m, depth, rng);
            if seen.insert(dups.identity(&lang.grammar, &t)) {
                made = Some(t);
                break;
            }
        }
        match made {
            Some(t) => out.push(t),
            None => {
                return Err(GpError::TooFewDistinct {
                    wanted: n,
                    got: out.len(),
                    dmin,
                    dmax,
                    tries,
                })
            }
        }
    }
    Ok(out)
}

/// The initial population of `n` trees, no two of the same identity under `dups`, as `cfg`
/// says.
pub fn population(
    lang: &Language,
    template: Option<&Template>,
    cfg: &InitConfig,
    n: usize,
    dups: Duplicates,
    rng: &mut Rng,
) -> Result<Vec<Tree>, GpError> {
    let method = match cfg.method {
        PopulationInit::Ramped => {
            let depths = Depths {
                dmin: cfg.d_min,
                dmax: cfg.d_max,
                tries: cfg.tries,
            };
            return ramped_distinct(lang, template, n, depths, dups, rng);
        }
        PopulationInit::Grow => InitMethod::Grow,
        PopulationInit::Full => InitMethod::Full,
    };
    let mut seen = HashSet::new();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let made = (0..cfg.tries)
            .map(|_| individual(lang, template, method, cfg.d_max, rng))
            .find(|t| seen.insert(dups.identity(&lang.grammar, t)));
        match made {
            Some(t) => out.push(t),
            None => {
                return Err(GpError::TooFewDistinct {
                    wanted: n,
                    got: out.len(),
                    dmin: cfg.d_max,
                    dmax: cfg.d_max,
                    tries: cfg.tries,
                })
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grammar::{parse_grammar, Selection};
    use crate::tree::const_values;
    use std::sync::Arc;

    const SUMS: &str = "grammar sums;\nstart S;\ninputs { in5 ones = [1.0]; }\n\
        subset 1 {\n  S ::= R;\n  R ::= plusLong R R;\n  R ::= const(2, 3);\n}\n\
        subset 2 {\n  R ::= in5;\n}\n";

    fn sums(subsets: &[u32]) -> Language {
        let g = parse_grammar(SUMS, std::path::Path::new("sums.cfg")).unwrap();
        let sel = Selection {
            subsets: subsets.to_vec(),
            inputs: None,
        };
        Language::new(Arc::new(g), &sel).unwrap()
    }

    #[test]
    fn evolved_constants_are_drawn_in_their_range_from_the_seed() {
        let lang = sums(&[1]);
        let draw = |seed| {
            full(
                &lang,
                lang.grammar.start,
                4,
                &mut super::super::rng_from_seed(seed),
            )
        };
        let t = draw(7);
        assert_eq!(t, draw(7));
        assert_ne!(t, draw(8));
        t.check(&lang.grammar).unwrap();
        let leaves: Vec<f64> = t
            .nodes
            .iter()
            .filter_map(|n| match &n.kind {
                NodeKind::Const(bits) => Some(const_values(bits)),
                NodeKind::Alt(_) => None,
            })
            .map(|v| {
                assert_eq!(v.len(), 1);
                v[0]
            })
            .collect();
        // Four derivation steps: S → R, two levels of plusLong, the constants: 4 leaves,
        // each a different draw in [2, 3).
        assert_eq!(leaves.len(), 4);
        assert!(leaves.iter().all(|x| (2.0..3.0).contains(x)), "{leaves:?}");
        let distinct: std::collections::BTreeSet<u64> =
            leaves.iter().map(|x| x.to_bits()).collect();
        assert_eq!(distinct.len(), 4);
        // The tree computes their sum (plusLong of one-element vectors).
        let e = crate::expr::Expr::from_tree(&lang.grammar, &t);
        let mut run = crate::interp::Interpreter::new(crate::expr::lower(&e));
        let out = run.step(&crate::inputs::new_buffer(), 0.1).to_vec();
        let sum: f64 = leaves.iter().sum();
        assert!((out[0] - sum).abs() < 1e-12, "{out:?} vs {sum}");
    }

    #[test]
    fn a_literal_outside_every_range_is_not_grammatical() {
        let lang = sums(&[1, 2]);
        let g = &lang.grammar;
        let chain = g.alts.iter().position(|a| a.rhs == Rhs::Chain(1)).unwrap();
        let ok = Tree::from_preorder(
            g,
            vec![(NodeKind::Alt(chain), false), (const_kind(&[2.5]), false)],
        );
        ok.check(g).unwrap();
        for bad in [vec![3.5], vec![2.5, 2.5]] {
            let t = Tree::from_preorder(
                g,
                vec![(NodeKind::Alt(chain), false), (const_kind(&bad), false)],
            );
            let e = t.check(g).unwrap_err();
            assert!(e.contains("no `R ::= const(lo, hi)` admits"), "{e}");
        }
        let random = g
            .alts
            .iter()
            .position(|a| matches!(a.rhs, Rhs::Random(_)))
            .unwrap();
        let t = Tree::from_preorder(
            g,
            vec![
                (NodeKind::Alt(chain), false),
                (NodeKind::Alt(random), false),
            ],
        );
        assert!(t.check(g).unwrap_err().contains("stored as its value"));
    }
}
