//! Lowering an expression to the flat IR, sharing identical pure subexpressions.

use super::{Expr, ExprKind};
use crate::inputs;
use crate::ir::{Op, Operation, Program, Slot};
use std::collections::HashMap;

/// Lowers an expression to the flat IR. Identical subexpressions share one slot, and constant
/// inputs become literals.
pub fn lower(e: &Expr) -> Program {
    let mut l = Lowering::default();
    let out = l.emit(e);
    Program::new(l.ops, out)
}

#[derive(Default)]
struct Lowering {
    ops: Vec<Op>,
    /// Pure ops already emitted, for sharing. ifGrDelay is never shared: each has its timer.
    memo: HashMap<String, Slot>,
    states: u32,
}

impl Lowering {
    fn push(&mut self, key: Option<String>, op: Op) -> Slot {
        if let Some(k) = &key {
            if let Some(&s) = self.memo.get(k) {
                return s;
            }
        }
        let s = self.ops.len() as Slot;
        self.ops.push(op);
        if let Some(k) = key {
            self.memo.insert(k, s);
        }
        s
    }

    fn emit(&mut self, e: &Expr) -> Slot {
        match &e.kind {
            ExprKind::Input { value: Some(v), .. } => {
                self.push(Some(format!("c{:?}", bits(v))), Op::Const(v.clone().into()))
            }
            ExprKind::Input { k, value: None, .. } => {
                let (offset, len) =
                    inputs::terminal_slot(*k).expect("declared inputs are in1..in14");
                self.push(
                    Some(format!("i{offset}:{len}")),
                    Op::Input {
                        offset: offset as u32,
                        len: len as u32,
                    },
                )
            }
            ExprKind::Const(v) => {
                self.push(Some(format!("c{:?}", bits(v))), Op::Const(v.clone().into()))
            }
            ExprKind::Call { op, args } => {
                let a: Vec<Slot> = args.iter().map(|x| self.emit(x)).collect();
                match op {
                    Operation::Unary(u) => {
                        self.push(Some(format!("u{u:?}{a:?}")), Op::Unary { op: *u, a: a[0] })
                    }
                    Operation::Binary(b) => self.push(
                        Some(format!("b{b:?}{a:?}")),
                        Op::Binary {
                            op: *b,
                            a: a[0],
                            b: a[1],
                        },
                    ),
                    Operation::IfGreater => self.push(
                        Some(format!("g{a:?}")),
                        Op::IfGreater {
                            a: a[0],
                            b: a[1],
                            c: a[2],
                            d: a[3],
                        },
                    ),
                    Operation::FreeHeading => self.push(
                        Some(format!("f{a:?}")),
                        Op::FreeHeading {
                            s: a[0],
                            l: a[1],
                            w: a[2],
                            g: a[3],
                        },
                    ),
                    Operation::IfGrDelay => {
                        let state = self.states;
                        self.states += 1;
                        self.push(
                            None,
                            Op::IfGrDelay {
                                a: a[0],
                                b: a[1],
                                c: a[2],
                                d: a[3],
                                e: a[4],
                                state,
                            },
                        )
                    }
                }
            }
        }
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}
