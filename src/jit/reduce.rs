//! The translator's reductions (min, max, mean): one element or none, with long windows
//! reduced in SIMD lanes where the order cannot change the result.

use cranelift_codegen::ir::{types, InstBuilder, MemFlagsData, Value};
use cranelift_module::Module;

use super::translate::Translator;
use super::values::{flags, Idx, Len, Mem, Vector, UNROLL};
use crate::ir::{Slot, UnaryOp};

impl<M: Module> Translator<'_, M> {
    /// min/max/mean: one element, or none for an empty argument.
    pub(super) fn translate_reduction(&mut self, s: Slot, op: UnaryOp, a: Slot) {
        let na = self.len(a);
        let len = self.len_map(
            na,
            |n| n.min(1),
            |t, n| {
                let one = t.iconst(1);
                t.b.ins().umin(n, one)
            },
        );
        let r = self.reduce(op, a);
        match (len, r) {
            (Len::Const(_), None) => {
                let zero = self.fconst(0.0);
                self.set(s, len, Some(Vector::Regs(vec![])), Some(zero));
            }
            (Len::Const(_), Some(r)) => self.set(s, len, Some(Vector::Regs(vec![r])), Some(r)),
            (Len::Dyn(_), r) => {
                let r = r.expect("runtime lengths always get a reduction");
                let zero = self.fconst(0.0);
                let first = self.if_nonempty(len, r, zero);
                let off = self.alloc(1);
                self.b.ins().store(flags(), r, self.scratch, off);
                let m = Mem {
                    base: self.scratch,
                    off,
                    len,
                };
                self.set(s, len, Some(Vector::Mem(m)), Some(first));
            }
        }
    }

    /// The reduction of slot `a` (unspecified for a runtime length of 0); `None` when `a` is
    /// known to be empty. min/max are exact in any order (NaN payloads aside), so long windows
    /// use four `f64x2` accumulators; mean is summed strictly left to right, like `ops::unary`.
    fn reduce(&mut self, op: UnaryOp, a: Slot) -> Option<Value> {
        let combine = |t: &mut Self, x: Value, y: Value| match op {
            UnaryOp::Min => t.b.ins().fmin(x, y),
            UnaryOp::Max => t.b.ins().fmax(x, y),
            _ => t.b.ins().fadd(x, y),
        };
        let na = self.len(a);
        let acc = match na {
            Len::Const(0) => return None,
            Len::Const(n) if n <= UNROLL || matches!(self.vec(a), Vector::Regs(_)) => {
                let mut acc = self.elem(a, Idx::Const(0));
                for k in 1..n {
                    let x = self.elem(a, Idx::Const(k));
                    acc = combine(self, acc, x);
                }
                acc
            }
            Len::Const(n) if op != UnaryOp::Mean && n >= 16 => self.reduce_simd(op, a, n),
            _ => {
                self.ensure_mem(a);
                let init = self.first(a);
                let one = self.iconst(1);
                let hi = self.len_value(na);
                let known = matches!(na, Len::Const(n) if n > 1);
                self.emit_loop(one, hi, 1, known, &[init], |t, i, acc| {
                    let x = t.elem(a, Idx::Dyn(i));
                    vec![combine(t, acc[0], x)]
                })[0]
            }
        };
        Some(if op == UnaryOp::Mean {
            let n = match na {
                Len::Const(n) => self.fconst(n as f64),
                Len::Dyn(n) => self.b.ins().fcvt_from_sint(types::F64, n),
            };
            self.b.ins().fdiv(acc, n)
        } else {
            acc
        })
    }

    fn reduce_simd(&mut self, op: UnaryOp, a: Slot, n: usize) -> Value {
        const LANES: usize = 8;
        let m = self.mem_of(a);
        // Unaligned vector loads: windows start at any f64.
        let vflags = MemFlagsData::new().with_notrap();
        let vmin = |t: &mut Self, x: Value, y: Value| match op {
            UnaryOp::Min => t.b.ins().fmin(x, y),
            _ => t.b.ins().fmax(x, y),
        };
        let init: Vec<Value> = (0..4)
            .map(|k| {
                self.b
                    .ins()
                    .load(types::F64X2, vflags, m.base, m.off + 16 * k)
            })
            .collect();
        let end = n - n % LANES;
        let accs = if end > LANES {
            let (lo, hi) = (self.iconst(LANES), self.iconst(end));
            self.emit_loop(lo, hi, LANES as i64, true, &init, |t, i, accs| {
                let scaled = t.b.ins().ishl_imm_u(i, 3);
                let p = t.b.ins().iadd(m.base, scaled);
                (0..4)
                    .map(|k| {
                        let x =
                            t.b.ins()
                                .load(types::F64X2, vflags, p, m.off + 16 * k as i32);
                        vmin(t, accs[k], x)
                    })
                    .collect()
            })
        } else {
            init
        };
        let x = vmin(self, accs[0], accs[1]);
        let y = vmin(self, accs[2], accs[3]);
        let v = vmin(self, x, y);
        let lo = self.b.ins().extractlane(v, 0);
        let hi = self.b.ins().extractlane(v, 1);
        let mut acc = vmin(self, lo, hi);
        for k in end..n {
            let x = self.elem(a, Idx::Const(k));
            acc = vmin(self, acc, x);
        }
        acc
    }
}
