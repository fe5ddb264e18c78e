//! The flat intermediate representation that the interpreter and the JIT both consume.
//!
//! A [`Program`] is a list of ops in post-order: op `i` writes slot `i`, and reads only slots
//! with smaller indices. Chain productions (`S → R`) and input terminals that are plain views of
//! the input buffer emit no copies; an `Input` op names a window of the flat input buffer laid
//! out by [`crate::inputs`]. The numeric meaning of every op is defined once in
//! `docs/semantics.md` and implemented by [`semantics`]; the JIT must agree bit for bit.

mod free_heading;
pub mod semantics;

/// Index of a slot (the value of one op).
pub type Slot = u32;

/// Operations of one argument (Table 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnaryOp {
    Min,
    Max,
    Mean,
    CutLeft,
    CutRight,
    Double,
    LeftThird,
    CentralThird,
    RightThird,
}

/// Operations of two arguments (Table 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinaryOp {
    PlusLong,
    PlusShort,
    MinusLong,
    MinusShort,
    ProductLong,
    ProductShort,
    RatioLong,
    RatioShort,
    MergeVectors,
    PlusNumber,
    MinusNumber,
    ProductNumber,
    RatioNumber,
    MergeFirst,
    PlusMinus,
}

/// Every built-in operation of Table 4, by the name used in `.cfg` and `.tree` files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Operation {
    Unary(UnaryOp),
    Binary(BinaryOp),
    IfGreater,
    IfGrDelay,
    /// nav-plus (not in the thesis): the free heading closest to a goal.
    FreeHeading,
    /// nav-plus (not in the thesis): seconds since the first argument last set a new low.
    SinceBest,
    /// nav-plus (not in the thesis): a 2-D rotation of the first argument's first two elements.
    Rotate,
    /// nav-plus (not in the thesis): a register, the first argument's first element as it
    /// was when the second's last exceeded 0.
    Hold,
}

impl Operation {
    /// All operations with their file names, in Table 4 order.
    pub const ALL: [(&'static str, Operation); 30] = [
        ("min", Operation::Unary(UnaryOp::Min)),
        ("max", Operation::Unary(UnaryOp::Max)),
        ("mean", Operation::Unary(UnaryOp::Mean)),
        ("plusLong", Operation::Binary(BinaryOp::PlusLong)),
        ("plusShort", Operation::Binary(BinaryOp::PlusShort)),
        ("minusLong", Operation::Binary(BinaryOp::MinusLong)),
        ("minusShort", Operation::Binary(BinaryOp::MinusShort)),
        ("productLong", Operation::Binary(BinaryOp::ProductLong)),
        ("productShort", Operation::Binary(BinaryOp::ProductShort)),
        ("ratioLong", Operation::Binary(BinaryOp::RatioLong)),
        ("ratioShort", Operation::Binary(BinaryOp::RatioShort)),
        ("mergeVectors", Operation::Binary(BinaryOp::MergeVectors)),
        ("cutLeft", Operation::Unary(UnaryOp::CutLeft)),
        ("cutRight", Operation::Unary(UnaryOp::CutRight)),
        ("double", Operation::Unary(UnaryOp::Double)),
        ("leftThird", Operation::Unary(UnaryOp::LeftThird)),
        ("centralThird", Operation::Unary(UnaryOp::CentralThird)),
        ("rightThird", Operation::Unary(UnaryOp::RightThird)),
        ("plusNumber", Operation::Binary(BinaryOp::PlusNumber)),
        ("minusNumber", Operation::Binary(BinaryOp::MinusNumber)),
        ("productNumber", Operation::Binary(BinaryOp::ProductNumber)),
        ("ratioNumber", Operation::Binary(BinaryOp::RatioNumber)),
        ("mergeFirst", Operation::Binary(BinaryOp::MergeFirst)),
        ("plusMinus", Operation::Binary(BinaryOp::PlusMinus)),
        ("ifGreater", Operation::IfGreater),
        ("ifGrDelay", Operation::IfGrDelay),
        ("freeHeading", Operation::FreeHeading),
        ("sinceBest", Operation::SinceBest),
        ("rotate", Operation::Rotate),
        ("hold", Operation::Hold),
    ];

    /// The operation called `name` in a grammar or tree file.
    pub fn from_name(name: &str) -> Option<Operation> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, op)| *op)
    }

    /// The name used in files.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, op)| *op == self)
            .map(|(n, _)| *n)
            .expect("every operation is in ALL")
    }

    /// Number of vector arguments.
    pub fn arity(self) -> usize {
        match self {
            Operation::Unary(_) => 1,
            Operation::Binary(_) | Operation::SinceBest | Operation::Rotate | Operation::Hold => 2,
            Operation::IfGreater | Operation::FreeHeading => 4,
            Operation::IfGrDelay => 5,
        }
    }
}

/// One op of a [`Program`].
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// A window `[offset, offset + len)` of the flat input buffer.
    Input {
        offset: u32,
        len: u32,
    },
    /// A literal vector (template constants).
    Const(Box<[f64]>),
    Unary {
        op: UnaryOp,
        a: Slot,
    },
    Binary {
        op: BinaryOp,
        a: Slot,
        b: Slot,
    },
    /// `c` if `a1 > b1`, else `d`.
    IfGreater {
        a: Slot,
        b: Slot,
        c: Slot,
        d: Slot,
    },
    /// `c` if `a1 > b1`, else `e`, held for `d1` seconds; its timer is `state[state]`.
    IfGrDelay {
        a: Slot,
        b: Slot,
        c: Slot,
        d: Slot,
        e: Slot,
        state: u32,
    },
    /// `[the free heading]` of scan `s` towards goal `g` with look-ahead `l1` and half-width
    /// `w1` ([`semantics::free_heading`]).
    FreeHeading {
        s: Slot,
        l: Slot,
        w: Slot,
        g: Slot,
    },
    /// `[seconds since a1 last fell below its lowest value by more than m1]`; its record
    /// is the three cells from `state[state]` ([`semantics::since_best_step`]).
    SinceBest {
        a: Slot,
        m: Slot,
        state: u32,
    },
    /// `a`'s first two elements rotated by `b1` radians ([`semantics::rotate`]).
    Rotate {
        a: Slot,
        b: Slot,
    },
    /// `[r]`, the register `state[state]`, set to `a1` at each step where `c1 > 0`
    /// ([`semantics::hold_step`]).
    Hold {
        a: Slot,
        c: Slot,
        state: u32,
    },
}

impl Op {
    /// Whether the op owns state cells (ifGrDelay, sinceBest, hold): it runs at every step,
    /// also where its value is not used.
    pub fn has_state(&self) -> bool {
        matches!(
            self,
            Op::IfGrDelay { .. } | Op::SinceBest { .. } | Op::Hold { .. }
        )
    }

    /// Slots this op reads, in argument order.
    pub fn args(&self) -> Vec<Slot> {
        match *self {
            Op::Input { .. } | Op::Const(_) => vec![],
            Op::Unary { a, .. } => vec![a],
            Op::Binary { a, b, .. } => vec![a, b],
            Op::IfGreater { a, b, c, d } => vec![a, b, c, d],
            Op::IfGrDelay { a, b, c, d, e, .. } => vec![a, b, c, d, e],
            Op::FreeHeading { s, l, w, g } => vec![s, l, w, g],
            Op::SinceBest { a, m, .. } => vec![a, m],
            Op::Rotate { a, b } => vec![a, b],
            Op::Hold { a, c, .. } => vec![a, c],
        }
    }
}

/// Bounds on the length of a slot's vector: `min <= len <= max`. Inputs have fixed lengths, so
/// every slot has a finite bound; `min == max` means the length is known when compiling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LenBound {
    pub min: usize,
    pub max: usize,
}

impl LenBound {
    pub fn exact(n: usize) -> Self {
        LenBound { min: n, max: n }
    }
    pub fn is_exact(&self) -> bool {
        self.min == self.max
    }
}

/// A flat program: what a derivation tree computes.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    pub ops: Vec<Op>,
    /// The slot holding the controller's output vector.
    pub output: Slot,
    /// Number of `f64` state cells (one per ifGrDelay timer and hold register, three per
    /// sinceBest record), reset to 0.0 per episode.
    pub state_len: usize,
    /// Length bound of every slot, parallel to `ops`.
    pub lens: Vec<LenBound>,
}

impl Program {
    /// Builds a program from post-order ops, computing the length bounds.
    ///
    /// # Panics
    /// If an op reads a slot that is not before it (a bug in the lowering, not bad input).
    pub fn new(ops: Vec<Op>, output: Slot) -> Program {
        let mut lens: Vec<LenBound> = Vec::with_capacity(ops.len());
        let mut state_len = 0;
        for (i, op) in ops.iter().enumerate() {
            for a in op.args() {
                assert!(
                    (a as usize) < i,
                    "op {i} reads slot {a} that is not before it"
                );
            }
            let l = |s: Slot| lens[s as usize];
            let bound = match op {
                Op::Input { len, .. } => LenBound::exact(*len as usize),
                Op::Const(v) => LenBound::exact(v.len()),
                Op::Unary { op, a } => {
                    // The slicing ops are not monotone in the length (centralThird of 4 is
                    // longer than of 5), so the bound ranges over every possible length.
                    let a = l(*a);
                    let lens = (a.min..=a.max).map(|n| unary_len(*op, n));
                    LenBound {
                        min: lens.clone().min().unwrap_or(0),
                        max: lens.max().unwrap_or(0),
                    }
                }
                Op::Binary { op, a, b } => {
                    let (a, b) = (l(*a), l(*b));
                    LenBound {
                        min: binary_len(*op, a.min, b.min),
                        max: binary_len(*op, a.max, b.max),
                    }
                }
                Op::IfGreater { c, d, .. } => join(l(*c), l(*d)),
                Op::IfGrDelay { c, e, state, .. } => {
                    state_len = state_len.max(*state as usize + 1);
                    join(l(*c), l(*e))
                }
                Op::FreeHeading { .. } => LenBound::exact(1),
                Op::SinceBest { state, .. } => {
                    state_len = state_len.max(*state as usize + semantics::SINCE_BEST_CELLS);
                    LenBound::exact(1)
                }
                Op::Rotate { .. } => LenBound::exact(2),
                Op::Hold { state, .. } => {
                    state_len = state_len.max(*state as usize + 1);
                    LenBound::exact(1)
                }
            };
            lens.push(bound);
        }
        assert!((output as usize) < ops.len(), "output slot out of range");
        Program {
            ops,
            output,
            state_len,
            lens,
        }
    }

    /// Largest length any slot can have; sizes scratch buffers.
    pub fn max_len(&self) -> usize {
        self.lens.iter().map(|b| b.max).max().unwrap_or(0)
    }

    /// Which input-buffer positions the program can ever read (for skipping laser beams).
    pub fn inputs_read(&self, input_len: usize) -> Vec<bool> {
        let mut used = vec![false; input_len];
        for op in &self.ops {
            if let Op::Input { offset, len } = *op {
                let end = ((offset + len) as usize).min(input_len);
                for u in &mut used[offset as usize..end] {
                    *u = true;
                }
            }
        }
        used
    }
}

fn join(a: LenBound, b: LenBound) -> LenBound {
    LenBound {
        min: a.min.min(b.min),
        max: a.max.max(b.max),
    }
}

/// Output length of a unary op on a vector of length `n`.
pub fn unary_len(op: UnaryOp, n: usize) -> usize {
    match op {
        UnaryOp::Min | UnaryOp::Max | UnaryOp::Mean => n.min(1),
        UnaryOp::Double => n,
        UnaryOp::CutLeft => n - cut_left_start(n),
        UnaryOp::CutRight => n / 2,
        UnaryOp::LeftThird => third(n),
        UnaryOp::CentralThird => (n - third(n)) - central_start(n),
        UnaryOp::RightThird => n - right_start(n),
    }
}

/// Output length of a binary op on vectors of lengths `a`, `b` (monotone in both).
pub fn binary_len(op: BinaryOp, a: usize, b: usize) -> usize {
    use BinaryOp::*;
    match op {
        PlusLong | MinusLong | ProductLong | RatioLong => a.max(b),
        PlusShort | MinusShort | ProductShort | RatioShort => a.min(b),
        MergeVectors => a + b,
        PlusNumber | MinusNumber | ProductNumber | RatioNumber | PlusMinus => a,
        MergeFirst => 2,
    }
}

/// `round(n / 3)`; `n / 3` is never a half, so the rounding mode does not matter.
pub fn third(n: usize) -> usize {
    (n + 1) / 3
}

/// 0-based start of cutLeft: the table's 1-based `ceil(n/2)`, at least 1.
pub fn cut_left_start(n: usize) -> usize {
    n.div_ceil(2).max(1) - 1
}

/// 0-based start of centralThird: the table's 1-based `round(n/3)`, at least 1.
pub fn central_start(n: usize) -> usize {
    third(n).max(1) - 1
}

/// 0-based start of rightThird: the table's 1-based `n − round(n/3)`, at least 1.
pub fn right_start(n: usize) -> usize {
    (n - third(n)).max(1) - 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for (name, op) in Operation::ALL {
            assert_eq!(Operation::from_name(name), Some(op));
            assert_eq!(op.name(), name);
        }
        assert_eq!(Operation::from_name("plus"), None);
    }

    #[test]
    fn slice_lengths_of_the_scan() {
        assert_eq!(unary_len(UnaryOp::LeftThird, 680), 227);
        assert_eq!(unary_len(UnaryOp::CentralThird, 680), 227);
        assert_eq!(unary_len(UnaryOp::RightThird, 680), 228);
        assert_eq!(unary_len(UnaryOp::CutLeft, 680), 341);
        assert_eq!(unary_len(UnaryOp::CutRight, 680), 340);
        assert_eq!(unary_len(UnaryOp::CutRight, 1), 0);
        assert_eq!(unary_len(UnaryOp::CutLeft, 1), 1);
        assert_eq!(unary_len(UnaryOp::CutLeft, 0), 0);
        for n in 0..20 {
            for op in [
                UnaryOp::CentralThird,
                UnaryOp::RightThird,
                UnaryOp::LeftThird,
            ] {
                assert!(unary_len(op, n) <= n);
            }
        }
    }

    #[test]
    fn bounds_join_branches() {
        let ops = vec![
            Op::Input { offset: 0, len: 2 },
            Op::Input { offset: 2, len: 3 },
            Op::IfGreater {
                a: 0,
                b: 1,
                c: 0,
                d: 1,
            },
            Op::Unary {
                op: UnaryOp::Min,
                a: 2,
            },
        ];
        let p = Program::new(ops, 3);
        assert_eq!(p.lens[2], LenBound { min: 2, max: 3 });
        assert_eq!(p.lens[3], LenBound::exact(1));
        assert_eq!(p.max_len(), 3);
    }
}
