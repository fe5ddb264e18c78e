//! What counts as a duplicate (an experiment's `duplicates`). The thesis's initial population
//! holds no two equal trees; under `semantic`, trees whose simplified expressions print alike
//! are equal too, and the bred generations are kept free of them as well. Derivation trees
//! that differ only in chain productions, in a branch that can never run or in a constant
//! subexpression that folds to the same value compute the same controller: evaluating both
//! spends episodes on one behaviour and lets copies crowd the population.

use crate::expr::{self, Expr};
use crate::grammar::Grammar;
use crate::tree::Tree;
use serde::{Deserialize, Serialize};

/// Which trees a population keeps apart.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Duplicates {
    /// The thesis and GAlib: the initial population holds no two equal trees, bred children
    /// may repeat one.
    #[default]
    Kept,
    /// No two equal derivation trees in any generation: a child equal to one already bred
    /// this generation is mutated again.
    Structural,
    /// No two trees with the same simplified expression in any generation (the expression
    /// printed exactly, constants to the bit, after [`expr::simplify`]).
    Semantic,
}

/// A tree's identity under a [`Duplicates`] rule: equal identities are duplicates.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Identity {
    Tree(Tree),
    Expression(String),
}

impl Duplicates {
    /// Whether bred children are kept apart too (not only the initial population).
    pub fn in_breeding(self) -> bool {
        self != Duplicates::Kept
    }

    pub fn is_kept(&self) -> bool {
        *self == Duplicates::Kept
    }

    /// The identity of `t` under this rule.
    pub fn identity(self, g: &Grammar, t: &Tree) -> Identity {
        match self {
            Duplicates::Kept | Duplicates::Structural => Identity::Tree(t.clone()),
            Duplicates::Semantic => {
                Identity::Expression(expr::flat(&expr::simplify(&Expr::from_tree(g, t)), false))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn tree(g: &Grammar, body: &str) -> Tree {
        crate::files::tree_file::parse(&format!("---\n{body}\n"), Path::new("t.tree"), g)
            .unwrap()
            .tree
    }

    #[test]
    fn semantic_identity_sees_through_folded_constants_and_dead_branches() {
        let g = Grammar::load(Path::new("grammars/nav.cfg")).unwrap();
        let plain = tree(&g, "plusMinus(goal, scan)");
        // ones > zeros always, so the first branch is the only one that runs.
        let dead = tree(&g, "ifGreater(ones, zeros, plusMinus(goal, scan), wheels)");
        let other = tree(&g, "plusMinus(scan, goal)");
        let id = |d: Duplicates, t: &Tree| d.identity(&g, t);
        assert_ne!(plain, dead);
        assert_ne!(
            id(Duplicates::Structural, &plain),
            id(Duplicates::Structural, &dead)
        );
        assert_eq!(
            id(Duplicates::Semantic, &plain),
            id(Duplicates::Semantic, &dead)
        );
        assert_ne!(
            id(Duplicates::Semantic, &plain),
            id(Duplicates::Semantic, &other)
        );
        let sum = tree(&g, "plusNumber(productNumber(ones, zeros), goal)");
        let same = tree(&g, "plusNumber(productNumber(zeros, ones), goal)");
        assert_eq!(
            id(Duplicates::Semantic, &sum),
            id(Duplicates::Semantic, &same)
        );
        assert!(!Duplicates::Kept.in_breeding() && Duplicates::Semantic.in_breeding());
    }
}
