//! The reference interpreter: runs an [`ir::Program`](crate::ir::Program) one control step at
//! a time with [`ir::semantics`](crate::ir::semantics); the JIT and the compiled controllers
//! are tested against it. An [`Observer`] may watch which branch each ifGreater and ifGrDelay
//! takes (the viewer's recording); the plain [`Interpreter::step`] watches nothing and
//! compiles to the same loop as before.

use crate::ir::semantics as ops;
use crate::ir::{Op, Program};

/// Where a slot's current value lives.
#[derive(Clone, Copy, Debug)]
enum Loc {
    /// A window of the input buffer: nothing to compute.
    Input(usize),
    /// A region of the work buffer.
    Work(usize),
}

/// What one conditional op did in a control step, as an [`Observer`] sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Branch {
    /// An ifGreater: `then` is true when it output `c` (`a1 > b1`), false for `d`.
    IfGreater { then: bool },
    /// An ifGrDelay: `then` is true when it output `c`; `started` when this step began a
    /// manoeuvre (the test failed with the timer at 0); `hold` the timer after the step, the
    /// control steps of the manoeuvre still to come (a whole number, or +inf).
    IfGrDelay {
        then: bool,
        started: bool,
        hold: f64,
    },
}

/// Watches an interpreted step: called once per ifGreater and ifGrDelay op, in op order,
/// with the op's slot. It cannot change the result.
pub trait Observer {
    fn branch(&mut self, slot: usize, taken: Branch);
}

/// Watches nothing: the plain step.
impl Observer for () {
    #[inline(always)]
    fn branch(&mut self, _slot: usize, _taken: Branch) {}
}

/// Runs a program step by step; owns its work buffers and state cells.
#[derive(Clone, Debug)]
pub struct Interpreter {
    program: Program,
    locs: Vec<Loc>,
    lens: Vec<usize>,
    work: Vec<f64>,
    state: Vec<f64>,
    out: Vec<f64>,
}

impl Interpreter {
    pub fn new(program: Program) -> Interpreter {
        let mut next = 0;
        let locs = program
            .ops
            .iter()
            .zip(&program.lens)
            .map(|(op, bound)| match op {
                Op::Input { offset, .. } => Loc::Input(*offset as usize),
                _ => {
                    let at = next;
                    next += bound.max;
                    Loc::Work(at)
                }
            })
            .collect();
        Interpreter {
            lens: vec![0; program.ops.len()],
            state: vec![0.0; program.state_len],
            work: vec![0.0; next],
            out: Vec::new(),
            locs,
            program,
        }
    }

    pub fn program(&self) -> &Program {
        &self.program
    }

    /// Clears the ifGrDelay timers (start of an episode).
    pub fn reset(&mut self) {
        self.state.fill(0.0);
    }

    /// The ifGrDelay timers, for tests and the JIT's differential checks.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// Evaluates one control step of `dt` seconds and returns the output vector.
    ///
    /// # Panics
    /// If `inputs` is shorter than the windows the program reads.
    pub fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        self.step_observed(inputs, dt, &mut ())
    }

    /// [`step`](Self::step), telling `obs` which branch every ifGreater and ifGrDelay took.
    /// The output and the timers are exactly those of `step` (the observer only reads).
    ///
    /// # Panics
    /// If `inputs` is shorter than the windows the program reads.
    #[inline]
    pub fn step_observed<O: Observer>(&mut self, inputs: &[f64], dt: f64, obs: &mut O) -> &[f64] {
        for (i, op) in self.program.ops.iter().enumerate() {
            let Loc::Work(at) = self.locs[i] else {
                if let Op::Input { len, .. } = op {
                    self.lens[i] = *len as usize;
                }
                continue;
            };
            // Every earlier slot's region lies before `at`, so the split keeps reads and the
            // write apart.
            let (done, out) = self.work.split_at_mut(at);
            let (locs, lens) = (&self.locs, &self.lens);
            let val = |s: u32| -> &[f64] {
                let s = s as usize;
                match locs[s] {
                    Loc::Input(o) => &inputs[o..o + lens[s]],
                    Loc::Work(o) => &done[o..o + lens[s]],
                }
            };
            let n = match op {
                Op::Input { .. } => unreachable!("inputs are not in the work buffer"),
                Op::Const(v) => {
                    out[..v.len()].copy_from_slice(v);
                    v.len()
                }
                Op::Unary { op, a } => ops::unary(*op, val(*a), out),
                Op::Binary { op, a, b } => ops::binary(*op, val(*a), val(*b), out),
                Op::IfGreater { a, b, c, d } => {
                    let then = ops::greater(val(*a), val(*b));
                    obs.branch(i, Branch::IfGreater { then });
                    let src = if then { val(*c) } else { val(*d) };
                    out[..src.len()].copy_from_slice(src);
                    src.len()
                }
                Op::IfGrDelay {
                    a,
                    b,
                    c,
                    d,
                    e,
                    state,
                } => {
                    let test = ops::greater(val(*a), val(*b));
                    let hold = &mut self.state[*state as usize];
                    // The timer is a whole number of steps or +inf, never NaN.
                    let before = *hold;
                    let then = ops::delay_step(hold, test, ops::first(val(*d)), dt);
                    obs.branch(
                        i,
                        Branch::IfGrDelay {
                            then,
                            started: !then && before <= 0.0,
                            hold: *hold,
                        },
                    );
                    let src = if then { val(*c) } else { val(*e) };
                    out[..src.len()].copy_from_slice(src);
                    src.len()
                }
                Op::FreeHeading { s, l, w, g } => {
                    out[0] = ops::free_heading(
                        val(*s),
                        ops::first(val(*l)),
                        ops::first(val(*w)),
                        val(*g),
                    );
                    1
                }
                Op::SinceBest { a, m, state } => {
                    let at = *state as usize;
                    let cells = &mut self.state[at..at + ops::SINCE_BEST_CELLS];
                    out[0] =
                        ops::since_best_step(cells, ops::first(val(*a)), ops::first(val(*m)), dt);
                    1
                }
                Op::Rotate { a, b } => {
                    out[..2].copy_from_slice(&ops::rotate(val(*a), ops::first(val(*b))));
                    2
                }
                Op::Hold { a, c, state } => {
                    let r = &mut self.state[*state as usize];
                    out[0] = ops::hold_step(r, ops::first(val(*a)), ops::first(val(*c)));
                    1
                }
            };
            self.lens[i] = n;
        }
        let o = self.program.output as usize;
        match self.locs[o] {
            // A bare input as the whole program: copied, so the result borrows only `self`.
            Loc::Input(at) => {
                self.out.clear();
                self.out.extend_from_slice(&inputs[at..at + self.lens[o]]);
                &self.out
            }
            Loc::Work(at) => &self.work[at..at + self.lens[o]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ops::*;
    use crate::ir::{BinaryOp::*, UnaryOp::*};

    fn un(op: crate::ir::UnaryOp, a: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; a.len() + 1];
        let n = unary(op, a, &mut out);
        out.truncate(n);
        out
    }

    fn bin(op: crate::ir::BinaryOp, a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; a.len() + b.len() + 2];
        let n = binary(op, a, b, &mut out);
        out.truncate(n);
        out
    }

    #[test]
    fn reductions() {
        assert_eq!(un(Min, &[3.0, -1.0, 2.0]), vec![-1.0]);
        assert_eq!(un(Max, &[3.0, -1.0, 2.0]), vec![3.0]);
        assert_eq!(un(Mean, &[3.0, -1.0, 4.0]), vec![2.0]);
        assert_eq!(un(Min, &[]), Vec::<f64>::new());
        assert!(un(Min, &[1.0, f64::NAN, 0.0])[0].is_nan());
        assert!(un(Max, &[f64::NAN, 1.0])[0].is_nan());
        assert!(un(Min, &[0.0, -0.0])[0].is_sign_negative());
        assert!(un(Max, &[-0.0, 0.0])[0].is_sign_positive());
    }

    #[test]
    fn slices_follow_the_one_based_table() {
        let a: Vec<f64> = (1..=7).map(f64::from).collect();
        // cutLeft: from a_ceil(7/2) = a_4.
        assert_eq!(un(CutLeft, &a), vec![4.0, 5.0, 6.0, 7.0]);
        // cutRight: the first floor(7/2) = 3.
        assert_eq!(un(CutRight, &a), vec![1.0, 2.0, 3.0]);
        // round(7/3) = 2: left a1..a2, central a2..a5, right a5..a7.
        assert_eq!(un(LeftThird, &a), vec![1.0, 2.0]);
        assert_eq!(un(CentralThird, &a), vec![2.0, 3.0, 4.0, 5.0]);
        assert_eq!(un(RightThird, &a), vec![5.0, 6.0, 7.0]);
        assert_eq!(un(CutRight, &[9.0]), Vec::<f64>::new());
        assert_eq!(un(CutLeft, &[9.0]), vec![9.0]);
        assert_eq!(un(CentralThird, &[9.0]), vec![9.0]);
        assert_eq!(un(LeftThird, &[9.0]), Vec::<f64>::new());
        assert_eq!(un(Double, &[1.5, -2.0]), vec![3.0, -4.0]);
    }

    #[test]
    fn long_and_short() {
        let a = [1.0, 2.0, 3.0];
        let b = [10.0];
        assert_eq!(bin(PlusLong, &a, &b), vec![11.0, 2.0, 3.0]);
        assert_eq!(bin(PlusLong, &b, &a), vec![11.0, 2.0, 3.0]);
        assert_eq!(bin(MinusLong, &a, &b), vec![-9.0, 2.0, 3.0]);
        assert_eq!(bin(MinusLong, &b, &a), vec![9.0, -2.0, -3.0]);
        assert_eq!(bin(ProductLong, &b, &a), vec![10.0, 2.0, 3.0]);
        assert_eq!(bin(RatioLong, &b, &a), vec![10.0, 2.0, 3.0]);
        assert_eq!(bin(RatioLong, &a, &b), vec![0.1, 2.0, 3.0]);
        assert_eq!(bin(MinusShort, &b, &a), vec![9.0]);
        assert_eq!(
            bin(RatioShort, &[1.0, 1.0], &[0.0, -0.0]),
            vec![f64::INFINITY, f64::NEG_INFINITY]
        );
        // Equal lengths: the "otherwise" branch with an empty tail.
        assert_eq!(bin(MinusLong, &[1.0, 2.0], &[3.0, 5.0]), vec![-2.0, -3.0]);
    }

    #[test]
    fn number_ops_and_merges() {
        assert_eq!(
            bin(PlusNumber, &[1.0, 2.0], &[10.0, 20.0]),
            vec![11.0, 12.0]
        );
        assert_eq!(
            bin(RatioNumber, &[1.0, 2.0], &[]),
            vec![f64::INFINITY, f64::INFINITY]
        );
        assert_eq!(bin(MergeVectors, &[1.0], &[2.0, 3.0]), vec![1.0, 2.0, 3.0]);
        assert_eq!(bin(MergeFirst, &[1.0, 5.0], &[]), vec![1.0, 0.0]);
        assert_eq!(
            bin(PlusMinus, &[1.0, 1.0, 1.0], &[0.5]),
            vec![1.5, 0.5, 1.5]
        );
        assert_eq!(bin(PlusMinus, &[1.0, 1.0], &[0.5, 9.0]), vec![1.5, 0.5]);
    }

    #[test]
    fn delay_holds_for_d_seconds() {
        let mut hold = 0.0;
        // Obstacle seen (test false) with d = 0.35 s: e for ceil(0.35 / 0.1) = 4 steps.
        let mut outs = vec![delay_step(&mut hold, false, 0.35, 0.1)];
        for _ in 0..5 {
            outs.push(delay_step(&mut hold, true, 0.35, 0.1));
        }
        assert_eq!(outs, vec![false, false, false, false, true, true]);
        let mut hold = 0.0;
        assert!(!delay_step(&mut hold, false, f64::NAN, 0.1));
        assert!(delay_step(&mut hold, true, f64::NAN, 0.1));
    }

    #[test]
    fn observing_changes_nothing() {
        use crate::interp::{Branch, Interpreter, Observer};
        use crate::ir::{Op, Program};
        // ifGrDelay(in[0], in[1], in[2..4], in[4] (duration), ifGreater(in[1], in[0], c, e)).
        let input = |offset, len| Op::Input { offset, len };
        let ops = vec![
            input(0, 1),
            input(1, 1),
            input(2, 2),
            input(4, 1),
            input(5, 2),
            Op::IfGreater {
                a: 1,
                b: 0,
                c: 2,
                d: 4,
            },
            Op::IfGrDelay {
                a: 0,
                b: 1,
                c: 2,
                d: 3,
                e: 5,
                state: 0,
            },
        ];
        let p = Program::new(ops, 6);
        struct Log(Vec<(usize, Branch)>);
        impl Observer for Log {
            fn branch(&mut self, slot: usize, taken: Branch) {
                self.0.push((slot, taken));
            }
        }
        let (mut plain, mut seen) = (Interpreter::new(p.clone()), Interpreter::new(p));
        let mut log = Log(Vec::new());
        let mut inputs = [1.0, 0.0, 7.0, 8.0, 0.25, -1.0, -2.0];
        for k in 0..12 {
            // The test fails at steps 2 and 6: manoeuvres of ceil(0.25 / 0.1) = 3 steps.
            inputs[0] = if k == 2 || k == 6 { -1.0 } else { 1.0 };
            let a = plain.step(&inputs, 0.1).to_vec();
            let b = seen.step_observed(&inputs, 0.1, &mut log).to_vec();
            assert_eq!(a, b);
            assert_eq!(plain.state(), seen.state());
        }
        assert_eq!(log.0.len(), 24);
        let delays: Vec<(bool, f64)> = log
            .0
            .iter()
            .filter_map(|(_, b)| match *b {
                Branch::IfGrDelay { started, hold, .. } => Some((started, hold)),
                Branch::IfGreater { .. } => None,
            })
            .collect();
        let starts: Vec<usize> = (0..12).filter(|&k| delays[k].0).collect();
        assert_eq!(starts, vec![2, 6]);
        let holds: Vec<f64> = delays.iter().map(|d| d.1).collect();
        assert_eq!(holds, vec![0., 0., 2., 1., 0., 0., 2., 1., 0., 0., 0., 0.]);
        assert!(matches!(log.0[0], (5, Branch::IfGreater { then: false })));
    }
}
