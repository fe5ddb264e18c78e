//! The readable expression of a tree: printing (`gpc show`), simplification, and lowering to
//! the flat IR. Chain productions (`S → R`) have no text and no code, so they vanish here.

use crate::grammar::{Grammar, InputKind, Rhs};
use crate::inputs;
use crate::interp::ops;
use crate::ir::{Op, Operation, Program, Slot};
use crate::tree::{const_values, NodeKind, Tree};
use std::collections::HashMap;
use std::fmt::Write as _;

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

/// How to print an expression.
#[derive(Clone, Debug)]
pub struct PrintOptions {
    /// Break lines longer than this.
    pub width: usize,
    /// Wrap frozen template parts in `{...}`.
    pub mark_frozen: bool,
}

impl Default for PrintOptions {
    fn default() -> Self {
        PrintOptions {
            width: 100,
            mark_frozen: true,
        }
    }
}

/// A number as gpc writes it everywhere: shortest round-trip text, `NaN`, `inf`, `-inf`.
pub fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        // Debug gives the shortest text that reads back to the same bits.
        format!("{x:?}")
    }
}

fn fmt_const(v: &[f64]) -> String {
    if v.len() == 1 {
        fmt_num(v[0])
    } else {
        let parts: Vec<String> = v.iter().map(|x| fmt_num(*x)).collect();
        format!("[{}]", parts.join(", "))
    }
}

/// One-line form.
pub fn flat(e: &Expr, mark_frozen: bool) -> String {
    let mut s = String::new();
    write_flat(e, mark_frozen, false, &mut s);
    s
}

fn write_flat(e: &Expr, mark: bool, inside_frozen: bool, out: &mut String) {
    let whole_frozen = mark && e.frozen && !inside_frozen && fully_frozen(e);
    if whole_frozen {
        out.push('{');
    }
    let inside = inside_frozen || whole_frozen;
    match &e.kind {
        ExprKind::Input { name, .. } => out.push_str(name),
        ExprKind::Const(v) => out.push_str(&fmt_const(v)),
        ExprKind::Call { op, args } => {
            if mark && e.frozen && !inside {
                let _ = write!(out, "{{{}}}", op.name());
            } else {
                out.push_str(op.name());
            }
            out.push('(');
            for (i, a) in args.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write_flat(a, mark, inside, out);
            }
            out.push(')');
        }
    }
    if whole_frozen {
        out.push('}');
    }
}

fn fully_frozen(e: &Expr) -> bool {
    e.frozen
        && match &e.kind {
            ExprKind::Call { args, .. } => args.iter().all(fully_frozen),
            _ => true,
        }
}

/// The readable form: one line when it fits, else each argument on its own indented line.
pub fn pretty(e: &Expr, opts: &PrintOptions) -> String {
    let mut s = String::new();
    write_pretty(e, opts, 0, false, &mut s);
    s
}

fn write_pretty(e: &Expr, opts: &PrintOptions, indent: usize, inside: bool, out: &mut String) {
    let mut one = String::new();
    write_flat(e, opts.mark_frozen, inside, &mut one);
    let whole_frozen = opts.mark_frozen && e.frozen && !inside && fully_frozen(e);
    match &e.kind {
        ExprKind::Call { op, args } if indent + one.len() > opts.width => {
            let inside_now = inside || whole_frozen;
            if whole_frozen {
                out.push('{');
            }
            if opts.mark_frozen && e.frozen && !inside_now {
                let _ = write!(out, "{{{}}}(", op.name());
            } else {
                let _ = write!(out, "{}(", op.name());
            }
            for (i, a) in args.iter().enumerate() {
                out.push('\n');
                out.push_str(&" ".repeat(indent + 2));
                write_pretty(a, opts, indent + 2, inside_now, out);
                if i + 1 < args.len() {
                    out.push(',');
                }
            }
            out.push('\n');
            out.push_str(&" ".repeat(indent));
            out.push(')');
            if whole_frozen {
                out.push('}');
            }
        }
        _ => out.push_str(&one),
    }
}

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
    }
    Expr {
        kind: ExprKind::Call { op: *op, args },
        frozen,
    }
}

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
