//! Simplification: constant folding with the reference semantics, and dead branches removed.

use super::{Expr, ExprKind};
use crate::ir::semantics as ops;
use crate::ir::Operation;

/// Folds constant subexpressions and removes branches that can never run. The result computes
/// the same outputs as `e` for every input and state (property-tested).
pub fn simplify(e: &Expr) -> Expr {
    let frozen = e.frozen;
    let value = |x: &Expr| -> Option<Vec<f64>> {
        match &x.kind {
            ExprKind::Const(v) => Some(v.clone()),
            ExprKind::Input { value, .. } => value.clone(),
            _ => None,
        }
    };
    let ExprKind::Call { op, args } = &e.kind else {
        return e.clone();
    };
    let args: Vec<Expr> = args.iter().map(simplify).collect();
    let konst = |v: Vec<f64>| Expr {
        kind: ExprKind::Const(v),
        frozen,
    };
    let vals: Vec<Option<Vec<f64>>> = args.iter().map(value).collect();
    match op {
        Operation::Unary(u) => {
            if let Some(a) = &vals[0] {
                let mut out = vec![0.0; a.len().max(1)];
                let n = ops::unary(*u, a, &mut out);
                out.truncate(n);
                return konst(out);
            }
        }
        Operation::Binary(b) => {
            if let (Some(x), Some(y)) = (&vals[0], &vals[1]) {
                let mut out = vec![0.0; x.len() + y.len() + 2];
                let n = ops::binary(*b, x, y, &mut out);
                out.truncate(n);
                return konst(out);
            }
        }
        Operation::IfGreater => {
            if let (Some(x), Some(y)) = (&vals[0], &vals[1]) {
                return if ops::greater(x, y) {
                    args[2].clone()
                } else {
                    args[3].clone()
                };
            }
        }
        Operation::IfGrDelay => {
            // A test that always holds never starts the timer: the output is always `c`.
            // A test that never holds still depends on the timer only through which of e's
            // values is shown, and e is shown either way.
            if let (Some(x), Some(y)) = (&vals[0], &vals[1]) {
                return if ops::greater(x, y) {
                    args[2].clone()
                } else {
                    args[4].clone()
                };
            }
        }
        // A record changes with time even for a constant argument.
        Operation::SinceBest => {}
        // A register whose condition never holds stays 0; one whose condition always holds
        // is set at every step, so it is `[a1]` (a constant only when `a` is).
        Operation::Hold => {
            if let Some(c) = &vals[1] {
                let fires = ops::first(c) > 0.0;
                if !fires {
                    return konst(vec![0.0]);
                }
                if let Some(a) = &vals[0] {
                    return konst(vec![ops::first(a)]);
                }
            }
        }
        Operation::Rotate => {
            if let (Some(a), Some(b)) = (&vals[0], &vals[1]) {
                return konst(ops::rotate(a, ops::first(b)).to_vec());
            }
        }
        Operation::FreeHeading => {
            if let (Some(s), Some(l), Some(w), Some(g)) = (&vals[0], &vals[1], &vals[2], &vals[3]) {
                return konst(vec![ops::free_heading(s, ops::first(l), ops::first(w), g)]);
            }
        }
    }
    Expr {
        kind: ExprKind::Call { op: *op, args },
        frozen,
    }
}
