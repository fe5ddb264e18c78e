//! Shared by the JIT tests: a random IR program generator over the Table 3 input layout,
//! adversarial input buffers, and the "bit for bit, NaN == NaN" comparison.
#![allow(dead_code)]

use gpc::inputs::{self, INPUT_LEN};
use gpc::ir::{BinaryOp, Op, Operation, Program, Slot, UnaryOp};
use rand::rngs::ChaCha8Rng;
use rand::RngExt;

/// Values that break naive code: signed zeros, NaN, infinities, the extremes and subnormals.
pub const SPECIAL: [f64; 16] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e308,
    -1e308,
    5e-324,
    -5e-324,
    1e-310,
    f64::MIN_POSITIVE,
    1.0,
    -1.0,
    0.5,
    f64::MAX,
    f64::MIN,
];

pub fn special_or_normal(rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..10) {
        0..=2 => SPECIAL[rng.random_range(0..SPECIAL.len())],
        3 => f64::from(rng.random_range(-3i32..=3)),
        4 => rng.random_range(-1e-3..1e-3),
        _ => rng.random_range(-10.0..10.0),
    }
}

/// An input buffer where a `special` fraction of the values are adversarial. Often the whole
/// scan is a plain range in metres, as the laser gives, with a few specials mixed in.
pub fn random_inputs(rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut buf = inputs::new_buffer();
    let mode = rng.random_range(0..4);
    for (i, x) in buf.iter_mut().enumerate() {
        *x = match mode {
            0 => special_or_normal(rng),
            1 if i >= inputs::SCAN => {
                if rng.random_bool(0.01) {
                    SPECIAL[rng.random_range(0..SPECIAL.len())]
                } else {
                    rng.random_range(0.05..inputs::LASER_RANGE)
                }
            }
            // Many equal values: exercises ±0 ties and equal tests.
            2 => [0.0, -0.0, 1.0, f64::NAN][rng.random_range(0..4)],
            _ => rng.random_range(-6.0..6.0),
        };
    }
    if rng.random_bool(0.5) {
        inputs::fill_constants(&mut buf);
    }
    buf
}

pub fn random_dt(rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..20) {
        0 => 0.0,
        1 => SPECIAL[rng.random_range(0..SPECIAL.len())],
        2 => rng.random_range(0.0..2.0),
        _ => 0.1,
    }
}

const UNARY: [UnaryOp; 9] = [
    UnaryOp::Min,
    UnaryOp::Max,
    UnaryOp::Mean,
    UnaryOp::CutLeft,
    UnaryOp::CutRight,
    UnaryOp::Double,
    UnaryOp::LeftThird,
    UnaryOp::CentralThird,
    UnaryOp::RightThird,
];

/// Random post-order programs over the real input windows.
pub struct ProgramGen {
    ops: Vec<Op>,
    states: u32,
    max_ops: usize,
}

impl ProgramGen {
    /// A program whose tree has depth `depth` at most (3..=8 in the tests).
    pub fn generate(rng: &mut ChaCha8Rng, depth: usize) -> Program {
        let mut g = ProgramGen {
            ops: Vec::new(),
            states: 0,
            max_ops: rng.random_range(8..80),
        };
        let root = if rng.random_bool(0.25) {
            g.op(rng, depth, Some(Operation::IfGrDelay))
        } else {
            g.node(rng, depth)
        };
        Program::new(g.ops, root)
    }

    fn push(&mut self, op: Op) -> Slot {
        self.ops.push(op);
        (self.ops.len() - 1) as Slot
    }

    fn leaf(&mut self, rng: &mut ChaCha8Rng) -> Slot {
        let op = match rng.random_range(0..30) {
            0 => {
                let n = match rng.random_range(0..4) {
                    0 => 0,
                    1 => rng.random_range(9..20),
                    _ => rng.random_range(1..4),
                };
                Op::Const((0..n).map(|_| special_or_normal(rng)).collect())
            }
            // An empty window: the IR allows it, and it exercises `first()` of nothing.
            1 => Op::Input {
                offset: rng.random_range(0..INPUT_LEN as u32 + 1),
                len: 0,
            },
            // Some odd windows of the scan, for lengths the slicing rules treat specially.
            2 => {
                let len = rng.random_range(1..12);
                Op::Input {
                    offset: rng.random_range(inputs::SCAN..INPUT_LEN - len) as u32,
                    len: len as u32,
                }
            }
            _ => {
                let k = rng.random_range(1..=14);
                let (offset, len) = inputs::terminal_slot(k).expect("k in 1..=14");
                Op::Input {
                    offset: offset as u32,
                    len: len as u32,
                }
            }
        };
        self.push(op)
    }

    fn node(&mut self, rng: &mut ChaCha8Rng, depth: usize) -> Slot {
        if depth <= 1 || self.ops.len() >= self.max_ops || rng.random_bool(0.2) {
            return self.leaf(rng);
        }
        let op = if rng.random_bool(0.15) {
            Operation::IfGreater
        } else if rng.random_bool(0.05) {
            Operation::IfGrDelay
        } else if rng.random_bool(0.05) {
            Operation::FreeHeading
        } else if rng.random_bool(0.05) {
            Operation::SinceBest
        } else if rng.random_bool(0.05) {
            Operation::Rotate
        } else if rng.random_bool(0.05) {
            Operation::Hold
        } else if rng.random_bool(0.4) {
            Operation::Unary(UNARY[rng.random_range(0..UNARY.len())])
        } else {
            let all = Operation::ALL;
            loop {
                if let (_, op @ Operation::Binary(_)) = all[rng.random_range(0..all.len())] {
                    break op;
                }
            }
        };
        self.op(rng, depth, Some(op))
    }

    fn op(&mut self, rng: &mut ChaCha8Rng, depth: usize, op: Option<Operation>) -> Slot {
        let op = op.expect("an operation");
        let mut args: Vec<Slot> = (0..op.arity()).map(|_| self.node(rng, depth - 1)).collect();
        // Reuse earlier slots sometimes (the IR is a DAG after CSE).
        if rng.random_bool(0.1) && !self.ops.is_empty() {
            let i = rng.random_range(0..args.len());
            args[i] = rng.random_range(0..self.ops.len()) as Slot;
        }
        let op = match op {
            Operation::Unary(op) => Op::Unary { op, a: args[0] },
            Operation::Binary(op) => Op::Binary {
                op,
                a: args[0],
                b: args[1],
            },
            Operation::IfGreater => Op::IfGreater {
                a: args[0],
                b: args[1],
                c: args[2],
                d: args[3],
            },
            Operation::IfGrDelay => {
                self.states += 1;
                Op::IfGrDelay {
                    a: args[0],
                    b: args[1],
                    c: args[2],
                    d: args[3],
                    e: args[4],
                    state: self.states - 1,
                }
            }
            Operation::FreeHeading => Op::FreeHeading {
                s: args[0],
                l: args[1],
                w: args[2],
                g: args[3],
            },
            Operation::SinceBest => {
                self.states += gpc::ir::semantics::SINCE_BEST_CELLS as u32;
                Op::SinceBest {
                    a: args[0],
                    m: args[1],
                    state: self.states - gpc::ir::semantics::SINCE_BEST_CELLS as u32,
                }
            }
            Operation::Rotate => Op::Rotate {
                a: args[0],
                b: args[1],
            },
            Operation::Hold => {
                self.states += 1;
                Op::Hold {
                    a: args[0],
                    c: args[1],
                    state: self.states - 1,
                }
            }
        };
        self.push(op)
    }
}

/// Equal bit for bit, except that any two NaNs are equal (payloads are unspecified).
pub fn same(x: f64, y: f64) -> bool {
    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())
}

pub fn same_vec(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| same(x, y))
}

/// All binary ops, for per-op tests.
pub const BINARY: [BinaryOp; 15] = [
    BinaryOp::PlusLong,
    BinaryOp::PlusShort,
    BinaryOp::MinusLong,
    BinaryOp::MinusShort,
    BinaryOp::ProductLong,
    BinaryOp::ProductShort,
    BinaryOp::RatioLong,
    BinaryOp::RatioShort,
    BinaryOp::MergeVectors,
    BinaryOp::PlusNumber,
    BinaryOp::MinusNumber,
    BinaryOp::ProductNumber,
    BinaryOp::RatioNumber,
    BinaryOp::MergeFirst,
    BinaryOp::PlusMinus,
];

pub const ALL_UNARY: [UnaryOp; 9] = UNARY;
