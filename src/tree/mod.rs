//! Derivation trees: an arena of nodes in pre-order, each an alternative of the grammar.
//!
//! A subtree is a contiguous range `[i, i + size)` of the arena, so crossover and mutation are
//! range splices. Frozen nodes (template parts) are marked; below an unfrozen node nothing is
//! frozen, which keeps every cut point's subtree free.

mod canonical;
pub mod display;
mod template;

use crate::grammar::{AltId, Grammar, NtId, Rhs};
use std::collections::BTreeSet;

/// What a node is.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum NodeKind {
    /// An alternative of the grammar.
    Alt(AltId),
    /// A frozen literal vector from a template, as `f64` bit patterns (so trees hash).
    Const(Vec<u64>),
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Node {
    pub kind: NodeKind,
    /// Nodes in this subtree, itself included.
    pub size: u32,
    pub frozen: bool,
}

/// A derivation tree. Equality and hashing are structural (the fitness cache's key).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Tree {
    pub nodes: Vec<Node>,
}

/// Number of children a node kind has.
pub fn arity(g: &Grammar, kind: &NodeKind) -> usize {
    match kind {
        NodeKind::Alt(a) => g.alts[*a].rhs.children().len(),
        NodeKind::Const(_) => 0,
    }
}

impl Tree {
    /// Builds a tree from pre-order kinds and frozen flags, computing subtree sizes.
    ///
    /// # Panics
    /// If the kinds do not form exactly one tree (a bug in the caller, not bad input).
    pub fn from_preorder(g: &Grammar, items: Vec<(NodeKind, bool)>) -> Tree {
        let mut nodes: Vec<Node> = items
            .into_iter()
            .map(|(kind, frozen)| Node {
                kind,
                size: 1,
                frozen,
            })
            .collect();
        fn fill(g: &Grammar, nodes: &mut [Node], i: usize) -> usize {
            let mut next = i + 1;
            for _ in 0..arity(g, &nodes[i].kind) {
                assert!(next < nodes.len(), "pre-order list ends inside a node");
                next = fill(g, nodes, next);
            }
            nodes[i].size = (next - i) as u32;
            next
        }
        assert!(!nodes.is_empty(), "a tree has a root");
        let end = fill(g, &mut nodes, 0);
        assert_eq!(
            end,
            nodes.len(),
            "pre-order list has nodes after the root's subtree"
        );
        Tree { nodes }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// A hash of the tree's structure, the same on every machine and build (FNV-1a over each
    /// node's kind, size and frozen flag): how a checkpoint names the trees a run had cached.
    pub fn fingerprint(&self) -> u64 {
        let mut bytes = Vec::with_capacity(13 * self.nodes.len());
        for n in &self.nodes {
            match &n.kind {
                NodeKind::Alt(a) => {
                    bytes.push(0);
                    bytes.extend_from_slice(&(*a as u64).to_le_bytes());
                }
                NodeKind::Const(v) => {
                    bytes.push(1);
                    bytes.extend_from_slice(&(v.len() as u64).to_le_bytes());
                    v.iter()
                        .for_each(|b| bytes.extend_from_slice(&b.to_le_bytes()));
                }
            }
            bytes.extend_from_slice(&n.size.to_le_bytes());
            bytes.push(u8::from(n.frozen));
        }
        crate::syntax::source::fnv1a(&bytes)
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The subtree rooted at `i`.
    pub fn subtree(&self, i: usize) -> &[Node] {
        &self.nodes[i..i + self.nodes[i].size as usize]
    }

    /// Indices of the children of node `i`, in order.
    pub fn children(&self, i: usize) -> Vec<usize> {
        let end = i + self.nodes[i].size as usize;
        let mut out = Vec::new();
        let mut j = i + 1;
        while j < end {
            out.push(j);
            j += self.nodes[j].size as usize;
        }
        out
    }

    /// 0-based depth of every node (the root is at 0).
    pub fn depths(&self) -> Vec<u32> {
        let mut d = vec![0u32; self.nodes.len()];
        for i in 0..self.nodes.len() {
            for c in self.children(i) {
                d[c] = d[i] + 1;
            }
        }
        d
    }

    /// Height in derivation steps: the number of nodes on the longest root-to-leaf path.
    pub fn height(&self) -> u32 {
        self.height_at(0)
    }

    /// Height of the subtree at `i`.
    pub fn height_at(&self, i: usize) -> u32 {
        let d = self.subtree_depths(i);
        d.into_iter().max().unwrap_or(0) + 1
    }

    fn subtree_depths(&self, i: usize) -> Vec<u32> {
        let sub = Tree {
            nodes: self.subtree(i).to_vec(),
        };
        sub.depths()
    }

    /// Height of what evolution controls: the tallest maximal unfrozen subtree (the whole tree
    /// when nothing is frozen; 0 when everything is).
    pub fn evolved_height(&self) -> u32 {
        if !self.nodes[0].frozen {
            return self.height();
        }
        self.free_roots()
            .into_iter()
            .map(|i| self.height_at(i))
            .max()
            .unwrap_or(0)
    }

    /// Unfrozen nodes whose parent is frozen: the holes a template left.
    pub fn free_roots(&self) -> Vec<usize> {
        let mut out = Vec::new();
        for i in 0..self.nodes.len() {
            if self.nodes[i].frozen {
                out.extend(
                    self.children(i)
                        .into_iter()
                        .filter(|&c| !self.nodes[c].frozen),
                );
            }
        }
        if out.is_empty() && !self.nodes[0].frozen {
            out.push(0);
        }
        out
    }

    /// The non-terminal each node derives (a literal takes its position's type).
    pub fn types(&self, g: &Grammar) -> Vec<NtId> {
        let mut t = vec![g.start; self.nodes.len()];
        for i in 0..self.nodes.len() {
            if let NodeKind::Alt(a) = self.nodes[i].kind {
                for (c, &nt) in self.children(i).into_iter().zip(g.alts[a].rhs.children()) {
                    t[c] = nt;
                }
            }
        }
        t
    }

    /// A copy with the subtree at `at` replaced by `sub` (a well-formed pre-order subtree).
    pub fn replace(&self, at: usize, sub: &[Node]) -> Tree {
        let old = self.nodes[at].size as i64;
        let delta = sub.len() as i64 - old;
        let mut nodes = Vec::with_capacity((self.nodes.len() as i64 + delta) as usize);
        nodes.extend_from_slice(&self.nodes[..at]);
        nodes.extend_from_slice(sub);
        nodes.extend_from_slice(&self.nodes[at + old as usize..]);
        // Ancestors of `at` are the earlier nodes whose range covers it.
        for (j, (new, old)) in nodes[..at].iter_mut().zip(&self.nodes[..at]).enumerate() {
            if j + old.size as usize > at {
                new.size = (new.size as i64 + delta) as u32;
            }
        }
        Tree { nodes }
    }

    /// Checks that every node is an alternative of the type its parent expects, the root one
    /// of the start symbol, and that nothing below an unfrozen node is frozen.
    pub fn check(&self, g: &Grammar) -> Result<(), String> {
        let types = self.types(g);
        for (i, n) in self.nodes.iter().enumerate() {
            if let NodeKind::Alt(a) = n.kind {
                if a >= g.alts.len() {
                    return Err(format!("node {i}: alternative {a} is not in the grammar"));
                }
                if g.alts[a].lhs != types[i] {
                    return Err(format!(
                        "node {i}: `{}` where a `{}` is expected",
                        g.alt_text(a),
                        g.nonterminals[types[i]]
                    ));
                }
            }
            if !n.frozen && self.subtree(i).iter().any(|m| m.frozen) {
                return Err(format!("node {i}: a frozen node below an unfrozen one"));
            }
            match &n.kind {
                NodeKind::Alt(a) if matches!(g.alts[*a].rhs, Rhs::Random(_)) => {
                    return Err(format!(
                        "node {i}: an evolved constant must be stored as its value"
                    ));
                }
                NodeKind::Const(bits) if !n.frozen && !g.admits_constant(types[i], bits) => {
                    return Err(format!(
                        "node {i}: a literal outside a frozen part that no `{} ::= const(lo, hi)` admits",
                        g.nonterminals[types[i]]
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Input terminals the tree reads (indices into `Grammar::inputs`).
    pub fn inputs_used(&self, g: &Grammar) -> BTreeSet<usize> {
        self.nodes
            .iter()
            .filter_map(|n| match n.kind {
                NodeKind::Alt(a) => match g.alts[a].rhs {
                    Rhs::Input(i) => Some(i),
                    _ => None,
                },
                NodeKind::Const(_) => None,
            })
            .collect()
    }
}

/// The node kind of a literal vector.
pub fn const_kind(v: &[f64]) -> NodeKind {
    NodeKind::Const(v.iter().map(|x| x.to_bits()).collect())
}

/// The values of a literal node.
pub fn const_values(bits: &[u64]) -> Vec<f64> {
    bits.iter().map(|b| f64::from_bits(*b)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingerprints_are_stable_and_tell_trees_apart() {
        let g = Grammar::load(std::path::Path::new("grammars/nav.cfg")).unwrap();
        let leaf = |a: usize| Tree::from_preorder(&g, vec![(NodeKind::Alt(a), false)]);
        let inputs: Vec<usize> = (0..g.alts.len())
            .filter(|&a| g.alts[a].rhs.children().is_empty())
            .collect();
        let (a, b) = (leaf(inputs[0]), leaf(inputs[1]));
        assert_ne!(a.fingerprint(), b.fingerprint());
        let mut frozen = a.clone();
        frozen.nodes[0].frozen = true;
        assert_ne!(a.fingerprint(), frozen.fingerprint());
        // A checkpoint's names must mean the same trees to every later build: FNV-1a of
        // [1, 1u64, 0.5f64, 1u32, 1] (const tag, one value, its bits, size, frozen), in LE.
        let c = Tree::from_preorder(&g, vec![(NodeKind::Const(vec![0.5f64.to_bits()]), true)]);
        assert_eq!(
            c.fingerprint(),
            0x6664_0222_2795_a5b0,
            "{:016x}",
            c.fingerprint()
        );
    }
}
