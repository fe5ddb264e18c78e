//! The canonical derivation of a tree: the one its printed text reads back as.
//!
//! Chain productions (`S → R`) print nothing, so a grammar can derive one expression in two
//! ways: navplus with subsets 3 and 8 has both `S → ifGrDelay R R R R R` and `S → R`,
//! `R → ifGrDelay R R R R R`. A tree file keeps the expression, and reading it back takes the
//! shortest chain ([`Grammar::derivation`]). Evolution keeps its trees in that form too, so a
//! tree is the same after a checkpoint or a `.tree` file as before, and two derivations of one
//! expression are one tree to the duplicate check.

use super::{const_values, NodeKind, Tree};
use crate::grammar::{AltId, Grammar, NtId, Rhs};

impl Tree {
    /// The derivation of this tree's expression that reading its text back gives: each run of
    /// chain productions and the alternative below it replaced by the shortest chain from the
    /// same type to an alternative that prints alike (the same operation, input or constant
    /// range). The expression, and so the program, is unchanged; a tree already canonical,
    /// as every tree of a grammar without such overlaps is, comes back equal.
    pub fn canonical(&self, g: &Grammar) -> Tree {
        let mut out = Vec::with_capacity(self.nodes.len());
        match self.canonical_at(g, 0, g.start, &mut out) {
            Some(_) => Tree::from_preorder(g, out),
            // Only a tree its own text would not read back as (a grammar whose overlapping
            // alternatives take different argument types): left as it is.
            None => self.clone(),
        }
    }

    /// Appends the canonical nodes of the subtree at `i`, read as a `nt`; the index after it.
    fn canonical_at(
        &self,
        g: &Grammar,
        i: usize,
        nt: NtId,
        out: &mut Vec<(NodeKind, bool)>,
    ) -> Option<usize> {
        let mut end = i;
        while let NodeKind::Alt(a) = self.nodes[end].kind {
            if !matches!(g.alts[a].rhs, Rhs::Chain(_)) {
                break;
            }
            end += 1;
        }
        let below = &self.nodes[end];
        let path = match &below.kind {
            NodeKind::Const(bits) => {
                let v = const_values(bits);
                let mut path = g
                    .derivation(nt, |r| matches!(r, Rhs::Random(c) if c.admits(&v)))
                    .unwrap_or_default();
                // A template's literal has no alternative of its own: no chain above it.
                path.pop();
                path
            }
            NodeKind::Alt(a) => g.derivation(nt, |r| r.prints_like(&g.alts[*a].rhs))?,
        };
        self.push_chain(i, end, &path, out);
        if let NodeKind::Const(_) = below.kind {
            out.push((below.kind.clone(), below.frozen));
            return Some(end + 1);
        }
        let last = *path.last().expect("a derivation ends in its alternative");
        out.push((NodeKind::Alt(last), below.frozen));
        let kids = self.children(end);
        let arg_types = g.alts[last].rhs.children();
        if kids.len() != arg_types.len() {
            return None;
        }
        for (c, &ant) in kids.into_iter().zip(arg_types) {
            self.canonical_at(g, c, ant, out)?;
        }
        Some(end + self.nodes[end].size as usize)
    }

    /// The chain productions of `path` (all but its last alternative for an operation or an
    /// input, all of it for a literal), frozen as the nodes `i..end` they replace were.
    fn push_chain(&self, i: usize, end: usize, path: &[AltId], out: &mut Vec<(NodeKind, bool)>) {
        let chain = match self.nodes[end].kind {
            NodeKind::Const(_) => path,
            NodeKind::Alt(_) => &path[..path.len() - 1],
        };
        let unchanged = chain.len() == end - i
            && chain
                .iter()
                .zip(&self.nodes[i..end])
                .all(|(a, n)| n.kind == NodeKind::Alt(*a));
        for (k, &a) in chain.iter().enumerate() {
            let frozen = if unchanged {
                self.nodes[i + k].frozen
            } else {
                self.nodes[end].frozen
            };
            out.push((NodeKind::Alt(a), frozen));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn navplus() -> Grammar {
        Grammar::load(Path::new("grammars/navplus.cfg")).unwrap()
    }

    fn alt(g: &Grammar, lhs: &str, text: &str) -> usize {
        let nt = g.nt(lhs).unwrap();
        (0..g.alts.len())
            .find(|&a| g.alts[a].lhs == nt && g.alt_text(a).contains(text))
            .unwrap_or_else(|| panic!("no `{lhs} → {text}`"))
    }

    fn tree(g: &Grammar, alts: &[usize]) -> Tree {
        Tree::from_preorder(g, alts.iter().map(|&a| (NodeKind::Alt(a), false)).collect())
    }

    #[test]
    fn a_timer_below_the_start_chain_becomes_the_start_symbols_own() {
        let g = navplus();
        let (s_r, r_delay, s_delay) = (
            alt(&g, "S", "R"),
            alt(&g, "R", "ifGrDelay"),
            alt(&g, "S", "ifGrDelay"),
        );
        let scan = alt(&g, "R", "in9");
        let long = tree(&g, &[s_r, r_delay, scan, scan, scan, scan, scan]);
        let short = tree(&g, &[s_delay, scan, scan, scan, scan, scan]);
        assert_eq!(long.canonical(&g), short);
        assert_eq!(short.canonical(&g), short);
        // Below the top, R's own timer is the only one: nothing changes.
        let nested = tree(
            &g,
            &[
                s_delay, r_delay, scan, scan, scan, scan, scan, scan, scan, scan, scan,
            ],
        );
        assert_eq!(nested.canonical(&g), nested);
    }

    #[test]
    fn the_start_chain_above_an_input_or_a_constant_stays() {
        let g = navplus();
        let s_r = alt(&g, "S", "R");
        let t = tree(&g, &[s_r, alt(&g, "R", "in2")]);
        assert_eq!(t.canonical(&g), t);
        let c = Tree::from_preorder(
            &g,
            vec![
                (NodeKind::Alt(s_r), false),
                (NodeKind::Const(vec![0.25f64.to_bits()]), false),
            ],
        );
        assert_eq!(c.canonical(&g), c);
    }
}
