//! Lowering an expression to the flat IR, sharing identical pure subexpressions.

use super::{Expr, ExprKind};
use crate::inputs;
use crate::ir::{Op, Operation, Program, Slot};
use std::collections::HashMap;

/// Lowers an expression to the flat IR. Identical subexpressions share one slot, and constant
/// inputs become literals.
pub fn lower(e: &Expr) -> Program {
    lower_with_slots(e).0
}

/// [`lower`], with the slot that computes each expression node, the nodes in pre-order (the
/// root first, then each argument's subtree in turn): how a viewer maps what an op did back to
/// the expression. Shared subexpressions give several nodes the same slot; the program is the
/// one `lower` makes.
pub fn lower_with_slots(e: &Expr) -> (Program, Vec<Slot>) {
    let mut l = Lowering::default();
    let out = l.emit(e);
    (Program::new(l.ops, out), l.slots)
}

#[derive(Default)]
struct Lowering {
    ops: Vec<Op>,
    /// Pure ops already emitted, for sharing. ifGrDelay, sinceBest and hold are never shared:
    /// each has its own state cells.
    memo: HashMap<String, Slot>,
    states: u32,
    /// The slot of each expression node, in pre-order.
    slots: Vec<Slot>,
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

    /// An op with `cells` state cells of its own (made by `op` from the first of them):
    /// never shared, as two instances keep two states.
    fn with_state(&mut self, cells: u32, op: impl FnOnce(u32) -> Op) -> Slot {
        let state = self.states;
        self.states += cells;
        self.push(None, op(state))
    }

    fn emit(&mut self, e: &Expr) -> Slot {
        let node = self.slots.len();
        self.slots.push(0);
        let slot = self.emit_node(e);
        self.slots[node] = slot;
        slot
    }

    fn emit_node(&mut self, e: &Expr) -> Slot {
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
                    Operation::Rotate => {
                        self.push(Some(format!("r{a:?}")), Op::Rotate { a: a[0], b: a[1] })
                    }
                    Operation::SinceBest => {
                        let cells = crate::ir::semantics::SINCE_BEST_CELLS as u32;
                        self.with_state(cells, |state| Op::SinceBest {
                            a: a[0],
                            m: a[1],
                            state,
                        })
                    }
                    Operation::Hold => self.with_state(1, |state| Op::Hold {
                        a: a[0],
                        c: a[1],
                        state,
                    }),
                    Operation::IfGrDelay => self.with_state(1, |state| Op::IfGrDelay {
                        a: a[0],
                        b: a[1],
                        c: a[2],
                        d: a[3],
                        e: a[4],
                        state,
                    }),
                }
            }
        }
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(k: usize, name: &str) -> Expr {
        Expr {
            kind: ExprKind::Input {
                k,
                name: name.into(),
                value: None,
            },
            frozen: false,
        }
    }

    fn call(op: &str, args: Vec<Expr>) -> Expr {
        Expr {
            kind: ExprKind::Call {
                op: Operation::from_name(op).unwrap(),
                args,
            },
            frozen: false,
        }
    }

    #[test]
    fn slots_follow_the_nodes_in_pre_order() {
        // ifGreater(min(scan), min(scan), wheels, goal): the two min(scan) share one slot.
        let e = call(
            "ifGreater",
            vec![
                call("min", vec![input(9, "scan")]),
                call("min", vec![input(9, "scan")]),
                input(1, "wheels"),
                input(2, "goal"),
            ],
        );
        let (p, slots) = lower_with_slots(&e);
        assert_eq!(p, lower(&e));
        assert_eq!(slots.len(), e.size());
        // Pre-order: ifGreater, min, scan, min, scan, wheels, goal.
        assert_eq!(slots[1], slots[3]);
        assert_eq!(slots[2], slots[4]);
        assert_eq!(slots[0], p.output);
        assert!(matches!(p.ops[slots[0] as usize], Op::IfGreater { .. }));
        assert!(matches!(
            p.ops[slots[5] as usize],
            Op::Input { offset: 0, len: 2 }
        ));
    }
}
