//! The readable expression of a tree (`Expr`), and what is done with it: printing (`gpc
//! show`, tree files), simplification, and lowering to the flat IR. Chain productions
//! (`S → R`) have no text and no code, so they vanish here.

mod lower;
mod print;
mod simplify;
pub mod stats;

pub use lower::{lower, lower_with_slots};
pub use print::{flat, pretty, PrintOptions};
pub use simplify::simplify;

use crate::grammar::{Grammar, InputKind, Rhs};
use crate::ir::Operation;
use crate::tree::{const_values, NodeKind, Tree};

/// A resolved expression node.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    /// Part of a frozen template region (printed in braces).
    pub frozen: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// Input terminal `in<k>` with its readable name; constants carry their value.
    Input {
        k: usize,
        name: String,
        value: Option<Vec<f64>>,
    },
    /// A literal vector.
    Const(Vec<f64>),
    Call {
        op: Operation,
        args: Vec<Expr>,
    },
}

impl Expr {
    /// The expression a tree computes.
    pub fn from_tree(g: &Grammar, t: &Tree) -> Expr {
        Self::build(g, t, 0)
    }

    fn build(g: &Grammar, t: &Tree, i: usize) -> Expr {
        let node = &t.nodes[i];
        let kind = match &node.kind {
            NodeKind::Const(bits) => ExprKind::Const(const_values(bits)),
            NodeKind::Alt(a) => match &g.alts[*a].rhs {
                Rhs::Chain(_) => {
                    let mut e = Self::build(g, t, i + 1);
                    e.frozen &= node.frozen;
                    return e;
                }
                Rhs::Input(inp) => {
                    let d = &g.inputs[*inp];
                    ExprKind::Input {
                        k: d.k,
                        name: d.name.clone(),
                        value: match &d.kind {
                            InputKind::Constant(v) => Some(v.clone()),
                            InputKind::Sensor(_) => None,
                        },
                    }
                }
                // Tree::check: the nodes of an evolved constant are literals.
                Rhs::Random(_) => unreachable!("an evolved constant's node is a literal"),
                Rhs::Op { op, .. } => ExprKind::Call {
                    op: *op,
                    args: t
                        .children(i)
                        .into_iter()
                        .map(|c| Self::build(g, t, c))
                        .collect(),
                },
            },
        };
        Expr {
            kind,
            frozen: node.frozen,
        }
    }

    /// Number of expression nodes.
    pub fn size(&self) -> usize {
        1 + match &self.kind {
            ExprKind::Call { args, .. } => args.iter().map(Expr::size).sum(),
            _ => 0,
        }
    }
}
