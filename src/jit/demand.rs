//! Demand analysis: which slots the step function must compute, and whether all of a slot or
//! only its first element.
//!
//! The interpreter computes every slot every step, but only two things are observable: the
//! output vector and the state (ifGrDelay timers, sinceBest records, hold registers). Many
//! arguments are read only through `first()` (the tests of ifGreater/ifGrDelay, the number of
//! the `…Number` ops, mergeFirst, hold's arguments), so a subtree like
//! `double(in9)` used as a test costs one multiply instead of 680.

use crate::ir::{BinaryOp, Op, Program, Slot, UnaryOp};

/// How much of a slot's value the rest of the program reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Demand {
    /// Every element is read.
    pub full: bool,
    /// Element 1 (or 0.0 when empty) is read; implied by `full`.
    pub first: bool,
}

impl Demand {
    pub fn any(self) -> bool {
        self.full || self.first
    }
}

/// Demand of every slot, parallel to `program.ops`. The length of a demanded slot is always
/// needed (an empty vector reads 0.0, and the Long ops copy the longer tail), so every slot a
/// demanded op reads is demanded at least `first`.
pub(super) fn analyse(program: &Program) -> Vec<Demand> {
    let mut demand = vec![Demand::default(); program.ops.len()];
    demand[program.output as usize].full = true;
    let full = |d: &mut [Demand], s: Slot| d[s as usize].full = true;
    let first = |d: &mut [Demand], s: Slot| d[s as usize].first = true;
    // Post-order: every reader comes after what it reads, so one backward pass is a fixpoint.
    for (i, op) in program.ops.iter().enumerate().rev() {
        let here = demand[i];
        let timer = op.has_state();
        if !here.any() && !timer {
            continue;
        }
        let d = &mut demand[..];
        match *op {
            Op::Input { .. } | Op::Const(_) => {}
            Op::FreeHeading { s, l, w, g } => {
                full(d, s);
                first(d, l);
                first(d, w);
                full(d, g);
            }
            Op::SinceBest { a, m, .. } | Op::Hold { a, c: m, .. } => {
                first(d, a);
                first(d, m);
            }
            Op::Rotate { a, b } => {
                full(d, a);
                first(d, b);
            }
            Op::Unary { op, a } => match op {
                UnaryOp::Double if !here.full => first(d, a),
                _ => full(d, a),
            },
            Op::Binary { op, a, b } => {
                use BinaryOp::*;
                match op {
                    PlusNumber | MinusNumber | ProductNumber | RatioNumber | PlusMinus => {
                        if here.full {
                            full(d, a);
                        } else {
                            first(d, a);
                        }
                        first(d, b);
                    }
                    MergeFirst => {
                        first(d, a);
                        if here.full {
                            first(d, b);
                        }
                    }
                    _ if here.full => {
                        full(d, a);
                        full(d, b);
                    }
                    _ => {
                        first(d, a);
                        first(d, b);
                    }
                }
            }
            Op::IfGreater { a, b, c, d: e } | Op::IfGrDelay { a, b, c, e, .. } => {
                first(d, a);
                first(d, b);
                if let Op::IfGrDelay { d: hold, .. } = *op {
                    first(d, hold);
                }
                if here.full {
                    full(d, c);
                    full(d, e);
                } else if here.first {
                    first(d, c);
                    first(d, e);
                }
            }
        }
    }
    demand
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tests_read_only_first_and_dead_code_is_skipped() {
        let ops = vec![
            Op::Input {
                offset: 13,
                len: 680,
            },
            Op::Unary {
                op: UnaryOp::Double,
                a: 0,
            },
            Op::Input { offset: 0, len: 2 },
            Op::Input { offset: 2, len: 3 },
            Op::IfGreater {
                a: 1,
                b: 2,
                c: 2,
                d: 3,
            },
            Op::Unary {
                op: UnaryOp::Mean,
                a: 0,
            },
        ];
        let d = analyse(&Program::new(ops, 4));
        assert_eq!(
            d[1],
            Demand {
                full: false,
                first: true
            }
        );
        assert!(d[2].full && d[3].full);
        assert!(!d[5].any());
    }

    #[test]
    fn timers_run_even_when_dead() {
        let ops = vec![
            Op::Input { offset: 0, len: 2 },
            Op::Unary {
                op: UnaryOp::Max,
                a: 0,
            },
            Op::IfGrDelay {
                a: 1,
                b: 0,
                c: 0,
                d: 0,
                e: 0,
                state: 0,
            },
            Op::Input { offset: 2, len: 3 },
        ];
        let d = analyse(&Program::new(ops, 3));
        assert!(!d[2].any());
        assert!(d[1].first && d[0].full);
    }
}
