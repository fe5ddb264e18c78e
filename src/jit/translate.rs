//! The translator: one Cranelift function body from one [`Program`], one `translate_<op>`
//! method per IR op (those of the ops with state cells in `stateful.rs`).
//!
//! Ops are translated in post-order into straight-line code (loops only for long vectors), so
//! every value defined outside a loop dominates everything after it. Views never copy: input
//! windows, slices and the chosen branch of ifGreater/ifGrDelay are a pointer and a length.

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{types, AbiParam, InstBuilder, Value};
use cranelift_codegen::Context;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_module::{DataDescription, Linkage, Module};

use super::demand::{self, Demand};
use super::values::{flags, Dest, Idx, Len, Mem, SlotVal, Vector, UNROLL};
use super::{JitError, Layout};
use crate::ir::{self, BinaryOp, Op, Program, Slot, UnaryOp};

pub(super) struct Translator<'a, M: Module> {
    pub(super) b: FunctionBuilder<'a>,
    pub(super) module: &'a mut M,
    program: &'a Program,
    pub(super) demand: Vec<Demand>,
    pub(super) slots: Vec<SlotVal>,
    inputs: Value,
    pub(super) state: Value,
    pub(super) dt: Value,
    pub(super) scratch: Value,
    out: Value,
    /// Scratch size in f64; cell 0 is the zero cell.
    pub(super) scratch_len: usize,
    pub(super) zero: Option<Value>,
    /// JIT mode: the output's address goes to a scratch cell instead of being copied.
    view_output: bool,
}

/// What [`translate`] built, besides the function body.
pub(super) struct Translated {
    pub layout: Layout,
    /// With `view_output`: the scratch cell (index in f64) that receives the output's address.
    pub view_cell: Option<usize>,
}

/// Builds the body of the step function in `ctx.func` (whose signature must already be
/// [`super::step_signature`]) and returns the buffer sizes the caller must provide.
///
/// With `view_output` (the in-process JIT), an output that is a window of memory is not
/// copied to `out`: its address is stored (as a 64-bit integer) in scratch cell
/// [`Translated::view_cell`], and the caller reads the result there. A window of the caller's
/// `inputs` must then be copied by the caller before `inputs` changes.
pub(super) fn translate<M: Module>(
    module: &mut M,
    ctx: &mut Context,
    fctx: &mut FunctionBuilderContext,
    program: &Program,
    view_output: bool,
) -> Result<Translated, JitError> {
    let mut b = FunctionBuilder::new(&mut ctx.func, fctx);
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    let p = b.block_params(entry).to_vec();
    let mut t = Translator {
        b,
        module,
        program,
        demand: demand::analyse(program),
        slots: vec![SlotVal::default(); program.ops.len()],
        inputs: p[0],
        state: p[1],
        dt: p[2],
        scratch: p[3],
        out: p[4],
        scratch_len: 1,
        zero: None,
        view_output,
    };
    for i in 0..program.ops.len() {
        t.translate_slot(i as Slot)?;
    }
    let (len, view_cell) = t.translate_output();
    t.b.ins().return_(&[len]);
    t.b.seal_all_blocks();
    let scratch_len = t.scratch_len;
    let config = t.module.target_config();
    t.b.finalize(config);
    Ok(Translated {
        layout: Layout::of(program, scratch_len),
        view_cell,
    })
}

impl<M: Module> Translator<'_, M> {
    fn translate_slot(&mut self, s: Slot) -> Result<(), JitError> {
        let d = self.demand[s as usize];
        let program = self.program;
        let op = &program.ops[s as usize];
        if !d.any() && !op.has_state() {
            return Ok(());
        }
        match *op {
            Op::Input { offset, len } => self.translate_input(s, offset, len),
            Op::Const(ref v) => self.translate_const(s, v)?,
            Op::Unary { op, a } => self.translate_unary(s, op, a),
            Op::Binary { op, a, b } => self.translate_binary(s, op, a, b),
            Op::IfGreater { a, b, c, d } => self.translate_if_greater(s, a, b, c, d),
            Op::IfGrDelay {
                a,
                b,
                c,
                d,
                e,
                state,
            } => self.translate_if_gr_delay(s, [a, b, c, d, e], state),
            Op::FreeHeading { s: scan, l, w, g } => {
                self.translate_free_heading(s, [scan, l, w, g])?
            }
            Op::SinceBest { a, m, state } => self.translate_since_best(s, a, m, state)?,
            Op::Rotate { a, b } => self.translate_rotate(s, a, b)?,
            Op::Hold { a, c, state } => self.translate_hold(s, a, c, state),
        }
        Ok(())
    }

    pub(super) fn set(&mut self, s: Slot, len: Len, vec: Option<Vector>, first: Option<Value>) {
        let sv = &mut self.slots[s as usize];
        sv.len = Some(len);
        sv.vec = vec;
        sv.first = first;
    }

    /// Where slot `s` writes a computed result: registers when its arguments' lengths are all
    /// known and the result is short, otherwise the slot's own scratch region.
    /// The output slot writes straight into the caller's `out` buffer (nothing after it
    /// reads more than its first element, which `out` then holds).
    fn dest(&mut self, s: Slot, args_known: bool) -> Dest {
        let bound = self.program.lens[s as usize];
        if args_known && bound.max <= UNROLL {
            Dest::Regs(Vec::with_capacity(bound.max))
        } else if s == self.program.output {
            Dest::Mem {
                base: self.out,
                off: 0,
            }
        } else {
            Dest::Mem {
                base: self.scratch,
                off: self.alloc(bound.max),
            }
        }
    }

    fn finish(&mut self, s: Slot, dest: Dest, len: Len) {
        let vec = match dest {
            Dest::Regs(r) => Vector::Regs(r),
            Dest::Mem { base, off } => Vector::Mem(Mem { base, off, len }),
        };
        self.set(s, len, Some(vec), None);
    }

    fn known(&self, slots: &[Slot]) -> bool {
        slots.iter().all(|&s| matches!(self.len(s), Len::Const(_)))
    }

    /// Input windows are read in place.
    fn translate_input(&mut self, s: Slot, offset: u32, len: u32) {
        let m = Mem {
            base: self.inputs,
            off: (offset * 8) as i32,
            len: Len::Const(len as usize),
        };
        self.set(s, Len::Const(len as usize), Some(Vector::Mem(m)), None);
    }

    /// Short constants are immediates; long ones live in a read-only data object.
    fn translate_const(&mut self, s: Slot, v: &[f64]) -> Result<(), JitError> {
        let len = Len::Const(v.len());
        if !self.demand[s as usize].full {
            let f = self.fconst(v.first().copied().unwrap_or(0.0));
            self.set(s, len, None, Some(f));
        } else if v.len() <= UNROLL {
            let r = v.iter().map(|&x| self.fconst(x)).collect();
            self.set(s, len, Some(Vector::Regs(r)), None);
        } else {
            let id = self.module.declare_anonymous_data(false, false)?;
            let mut data = DataDescription::new();
            data.define(v.iter().flat_map(|x| x.to_le_bytes()).collect());
            data.set_align(8);
            self.module.define_data(id, &data)?;
            let gv = self.module.declare_data_in_func(id, self.b.func);
            let ptr = self.module.target_config().pointer_type();
            let base = self.b.ins().symbol_value(ptr, gv);
            let m = Mem { base, off: 0, len };
            self.set(s, len, Some(Vector::Mem(m)), None);
        }
        Ok(())
    }

    fn translate_unary(&mut self, s: Slot, op: UnaryOp, a: Slot) {
        match op {
            UnaryOp::Min | UnaryOp::Max | UnaryOp::Mean => self.translate_reduction(s, op, a),
            UnaryOp::Double => self.translate_double(s, a),
            _ => self.translate_slice(s, op, a),
        }
    }

    fn translate_double(&mut self, s: Slot, a: Slot) {
        let na = self.len(a);
        if !self.demand[s as usize].full {
            // first(double(a)) = 2·first(a), also for an empty `a` (2·0.0 = 0.0).
            let two = self.fconst(2.0);
            let fa = self.first(a);
            let f = self.b.ins().fmul(two, fa);
            self.set(s, na, None, Some(f));
            return;
        }
        let mut dest = self.dest(s, self.known(&[a]));
        let two = self.fconst(2.0);
        self.emit_range(&mut dest, Len::Const(0), na, &[a], |t, i| {
            let x = t.elem(a, i);
            let two = t.broadcast(two, i);
            t.b.ins().fmul(two, x)
        });
        self.finish(s, dest, na);
    }

    /// cutLeft, cutRight and the thirds: a window of the argument, never a copy.
    fn translate_slice(&mut self, s: Slot, op: UnaryOp, a: Slot) {
        let n = self.len(a);
        let third = |t: &mut Self, n: Value| {
            let n1 = t.b.ins().iadd_imm_s(n, 1);
            t.b.ins().udiv_imm_u(n1, 3)
        };
        // max(x, 1) − 1: the table's 1-based start, at least 1, made 0-based.
        let at_least_one_minus_one = |t: &mut Self, x: Value| {
            let one = t.iconst(1);
            let m = t.b.ins().umax(x, one);
            t.b.ins().iadd_imm_s(m, -1)
        };
        let start = match op {
            UnaryOp::CutLeft => self.len_map(n, ir::cut_left_start, |t, n| {
                let n1 = t.b.ins().iadd_imm_s(n, 1);
                let half = t.b.ins().ushr_imm_u(n1, 1);
                at_least_one_minus_one(t, half)
            }),
            UnaryOp::CentralThird => self.len_map(n, ir::central_start, |t, n| {
                let th = third(t, n);
                at_least_one_minus_one(t, th)
            }),
            UnaryOp::RightThird => self.len_map(n, ir::right_start, |t, n| {
                let th = third(t, n);
                let r = t.b.ins().isub(n, th);
                at_least_one_minus_one(t, r)
            }),
            _ => Len::Const(0),
        };
        let end = match op {
            UnaryOp::CutRight => self.len_map(n, |n| n / 2, |t, n| t.b.ins().ushr_imm_u(n, 1)),
            UnaryOp::LeftThird => self.len_map(n, ir::third, third),
            UnaryOp::CentralThird => self.len_map(
                n,
                |n| n - ir::third(n),
                |t, n| {
                    let th = third(t, n);
                    t.b.ins().isub(n, th)
                },
            ),
            _ => n,
        };
        let len = self.len_sub(end, start);
        let vec = match (self.vec(a).clone(), start, len) {
            (Vector::Regs(r), Len::Const(st), Len::Const(l)) => {
                Vector::Regs(r[st..st + l].to_vec())
            }
            (Vector::Regs(_), _, _) => unreachable!("register vectors have known lengths"),
            (Vector::Mem(m), Len::Const(st), _) => Vector::Mem(Mem {
                off: m.off + 8 * st as i32,
                len,
                ..m
            }),
            (Vector::Mem(m), Len::Dyn(st), _) => {
                let scaled = self.b.ins().ishl_imm_u(st, 3);
                let base = self.b.ins().iadd(m.base, scaled);
                Vector::Mem(Mem { base, len, ..m })
            }
        };
        self.set(s, len, Some(vec), None);
    }

    fn arith(&mut self, op: BinaryOp, x: Value, y: Value) -> Value {
        use BinaryOp::*;
        match op {
            PlusLong | PlusShort | PlusNumber => self.b.ins().fadd(x, y),
            MinusLong | MinusShort | MinusNumber => self.b.ins().fsub(x, y),
            ProductLong | ProductShort | ProductNumber => self.b.ins().fmul(x, y),
            _ => self.b.ins().fdiv(x, y),
        }
    }

    fn translate_binary(&mut self, s: Slot, op: BinaryOp, a: Slot, b: Slot) {
        use BinaryOp::*;
        if op == MergeFirst {
            // `b` is not computed at all when only `first()` of the result is read.
            let fa = self.first(a);
            let r = if self.demand[s as usize].full {
                let fb = self.first(b);
                Some(Vector::Regs(vec![fa, fb]))
            } else {
                None
            };
            self.set(s, Len::Const(2), r, Some(fa));
            return;
        }
        let (na, nb) = (self.len(a), self.len(b));
        let len = match op {
            PlusLong | MinusLong | ProductLong | RatioLong => self.len_max(na, nb),
            PlusShort | MinusShort | ProductShort | RatioShort => self.len_min(na, nb),
            MergeVectors => self.len_add(na, nb),
            PlusNumber | MinusNumber | ProductNumber | RatioNumber | PlusMinus => na,
            MergeFirst => unreachable!("handled above"),
        };
        if !self.demand[s as usize].full {
            let f = self.binary_first(op, a, b);
            self.set(s, len, None, Some(f));
            return;
        }
        match op {
            PlusLong | MinusLong | ProductLong | RatioLong => self.translate_long(s, op, a, b),
            PlusShort | MinusShort | ProductShort | RatioShort => {
                let mut dest = self.dest(s, self.known(&[a, b]));
                self.emit_range(&mut dest, Len::Const(0), len, &[a, b], |t, i| {
                    let (x, y) = (t.elem(a, i), t.elem(b, i));
                    t.arith(op, x, y)
                });
                self.finish(s, dest, len);
            }
            PlusNumber | MinusNumber | ProductNumber | RatioNumber | PlusMinus => {
                self.translate_number(s, op, a, b)
            }
            MergeVectors => self.translate_merge_vectors(s, a, b),
            MergeFirst => unreachable!("handled above"),
        }
    }

    /// `first()` of a binary op's result, from the arguments' firsts and lengths only.
    fn binary_first(&mut self, op: BinaryOp, a: Slot, b: Slot) -> Value {
        use BinaryOp::*;
        let (na, nb) = (self.len(a), self.len(b));
        let (fa, fb) = (self.first(a), self.first(b));
        let zero = self.fconst(0.0);
        match op {
            PlusLong | MinusLong | ProductLong | RatioLong => {
                let both = self.arith(op, fa, fb);
                let only_b = if op == MinusLong {
                    self.b.ins().fneg(fb)
                } else {
                    fb
                };
                let no_a = self.if_nonempty(nb, only_b, zero);
                let with_a = self.if_nonempty(nb, both, fa);
                self.if_nonempty(na, with_a, no_a)
            }
            PlusShort | MinusShort | ProductShort | RatioShort => {
                let both = self.arith(op, fa, fb);
                let with_a = self.if_nonempty(nb, both, zero);
                self.if_nonempty(na, with_a, zero)
            }
            PlusNumber | MinusNumber | ProductNumber | RatioNumber | PlusMinus => {
                let number = if op == PlusMinus { PlusNumber } else { op };
                let r = self.arith(number, fa, fb);
                self.if_nonempty(na, r, zero)
            }
            MergeVectors => self.if_nonempty(na, fa, fb),
            MergeFirst => fa,
        }
    }

    /// The Long ops: the common prefix combined, then the longer argument's tail (negated
    /// for minusLong's `b`, as `ops::binary` does: a sign flip, not `0 − b`).
    fn translate_long(&mut self, s: Slot, op: BinaryOp, a: Slot, b: Slot) {
        let (na, nb) = (self.len(a), self.len(b));
        let common = self.len_min(na, nb);
        let len = self.len_max(na, nb);
        let mut dest = self.dest(s, self.known(&[a, b]));
        self.emit_range(&mut dest, Len::Const(0), common, &[a, b], |t, i| {
            let (x, y) = (t.elem(a, i), t.elem(b, i));
            t.arith(op, x, y)
        });
        // At most one tail is non-empty; with runtime lengths both loops are emitted and one
        // runs zero times.
        self.emit_range(&mut dest, common, na, &[a], |t, i| t.elem(a, i));
        self.emit_range(&mut dest, common, nb, &[b], |t, i| {
            let y = t.elem(b, i);
            if op == BinaryOp::MinusLong {
                t.b.ins().fneg(y)
            } else {
                y
            }
        });
        self.finish(s, dest, len);
    }

    /// The Number ops and plusMinus: every element of `a` with `first(b)`.
    fn translate_number(&mut self, s: Slot, op: BinaryOp, a: Slot, b: Slot) {
        let na = self.len(a);
        let b1 = self.first(b);
        let mut dest = self.dest(s, self.known(&[a]));
        self.emit_range(&mut dest, Len::Const(0), na, &[a], |t, i| {
            let x = t.elem(a, i);
            if op != BinaryOp::PlusMinus {
                let y = t.broadcast(b1, i);
                return t.arith(op, x, y);
            }
            match i {
                // 1-based odd positions (0-based even) add, the others subtract.
                Idx::Const(k) if k % 2 == 0 => t.b.ins().fadd(x, b1),
                Idx::Const(_) => t.b.ins().fsub(x, b1),
                Idx::Dyn(i) => {
                    let plus = t.b.ins().fadd(x, b1);
                    let minus = t.b.ins().fsub(x, b1);
                    let odd = t.b.ins().band_imm_u(i, 1);
                    t.b.ins().select(odd, minus, plus)
                }
                // Pairs start at even positions: (+b1, −b1). IEEE defines x − y as x + (−y).
                Idx::Pair(_) => {
                    let splat = t.b.ins().splat(types::F64X2, b1);
                    let neg = t.b.ins().fneg(b1);
                    let y = t.b.ins().insertlane(splat, neg, 1);
                    t.b.ins().fadd(x, y)
                }
            }
        });
        self.finish(s, dest, na);
    }

    fn translate_merge_vectors(&mut self, s: Slot, a: Slot, b: Slot) {
        let (na, nb) = (self.len(a), self.len(b));
        let len = self.len_add(na, nb);
        let mut dest = self.dest(s, self.known(&[a, b]));
        self.emit_range(&mut dest, Len::Const(0), na, &[a], |t, i| t.elem(a, i));
        self.emit_range(&mut dest, na, len, &[b], |t, i| {
            let j = t.idx_sub(i, na);
            t.elem(b, j)
        });
        self.finish(s, dest, len);
    }

    /// The ifGreater test `first(a) > first(b)` (false when either is NaN).
    pub(super) fn greater(&mut self, a: Slot, b: Slot) -> Value {
        let (fa, fb) = (self.first(a), self.first(b));
        self.b.ins().fcmp(FloatCC::GreaterThan, fa, fb)
    }

    fn translate_if_greater(&mut self, s: Slot, a: Slot, b: Slot, c: Slot, d: Slot) {
        let cond = self.greater(a, b);
        self.choose(s, cond, c, d);
    }

    /// The value of ifGreater/ifGrDelay: `c` when `cond`, else `d`, without copying either.
    pub(super) fn choose(&mut self, s: Slot, cond: Value, c: Slot, d: Slot) {
        let (lc, ld) = (self.len(c), self.len(d));
        let len = match (lc, ld) {
            (Len::Const(x), Len::Const(y)) if x == y => lc,
            _ => {
                let (x, y) = (self.len_value(lc), self.len_value(ld));
                Len::Dyn(self.b.ins().select(cond, x, y))
            }
        };
        if !self.demand[s as usize].full {
            let (fc, fd) = (self.first(c), self.first(d));
            let f = self.b.ins().select(cond, fc, fd);
            self.set(s, len, None, Some(f));
            return;
        }
        let vec = match len {
            Len::Const(n) if n <= UNROLL => {
                let r = (0..n)
                    .map(|k| {
                        let (x, y) = (self.elem(c, Idx::Const(k)), self.elem(d, Idx::Const(k)));
                        self.b.ins().select(cond, x, y)
                    })
                    .collect();
                Vector::Regs(r)
            }
            _ => {
                let (mc, md) = (self.mem_of(c), self.mem_of(d));
                let (pc, pd) = (self.addr(mc), self.addr(md));
                let base = self.b.ins().select(cond, pc, pd);
                Vector::Mem(Mem { base, off: 0, len })
            }
        };
        self.set(s, len, Some(vec), None);
    }

    /// freeHeading: a call of the native [`super::FREE_HEADING_SYMBOL`] (one scan pass with a
    /// difference array is no gain written out in IR, and one implementation of the rule is
    /// easier to keep bit-identical).
    fn translate_free_heading(
        &mut self,
        s: Slot,
        [scan, l, w, g]: [Slot; 4],
    ) -> Result<(), JitError> {
        let ms = self.mem_of(scan);
        let mg = self.mem_of(g);
        let sp = self.addr(ms);
        let sn = self.len_value(ms.len);
        let gp = self.addr(mg);
        let gn = self.len_value(mg.len);
        let look = self.first(l);
        let width = self.first(w);
        let ptr = self.module.target_config().pointer_type();
        let (f, i) = (types::F64, types::I64);
        let fref = self.import(super::FREE_HEADING_SYMBOL, &[ptr, i, f, f, ptr, i], &[f])?;
        let call = self.b.ins().call(fref, &[sp, sn, look, width, gp, gn]);
        let v = self.b.inst_results(call)[0];
        self.set(s, Len::Const(1), Some(Vector::Regs(vec![v])), Some(v));
        Ok(())
    }

    /// A function the generated code imports by `name`, with these parameter and result types.
    pub(super) fn import(
        &mut self,
        name: &str,
        params: &[types::Type],
        returns: &[types::Type],
    ) -> Result<cranelift_codegen::ir::FuncRef, JitError> {
        let mut sig = self.module.make_signature();
        sig.params.extend(params.iter().map(|&t| AbiParam::new(t)));
        sig.returns
            .extend(returns.iter().map(|&t| AbiParam::new(t)));
        let id = self.module.declare_function(name, Linkage::Import, &sig)?;
        Ok(self.module.declare_func_in_func(id, self.b.func))
    }

    /// rotate: a call of the native [`super::ROTATE_SYMBOL`], which writes the two elements
    /// (the same libm `sin` and `cos` as the interpreter's).
    fn translate_rotate(&mut self, s: Slot, a: Slot, b: Slot) -> Result<(), JitError> {
        let ptr = self.module.target_config().pointer_type();
        let ma = self.mem_of(a);
        let ap = self.addr(ma);
        let an = self.len_value(ma.len);
        let theta = self.first(b);
        let dest = self.dest(s, false);
        let Dest::Mem { base, off } = dest else {
            unreachable!("an unknown-length destination is memory")
        };
        let out = self.addr(Mem {
            base,
            off,
            len: Len::Const(2),
        });
        let fref = self.import(
            super::ROTATE_SYMBOL,
            &[ptr, types::I64, types::F64, ptr],
            &[],
        )?;
        self.b.ins().call(fref, &[ap, an, theta, out]);
        self.finish(s, dest, Len::Const(2));
        Ok(())
    }

    /// Copies the output slot to the caller's `out` buffer, unless it is already there or
    /// (with `view_output`) a window of memory; returns its length and the view cell.
    fn translate_output(&mut self) -> (Value, Option<usize>) {
        let o = self.program.output;
        let len = self.len(o);
        let in_out = matches!(self.vec(o), Vector::Mem(m) if m.base == self.out && m.off == 0);
        let view = match self.vec(o).clone() {
            Vector::Mem(m) if self.view_output && !in_out => Some(self.addr(m)),
            _ => None,
        };
        if view.is_none() && !in_out {
            let mut dest = Dest::Mem {
                base: self.out,
                off: 0,
            };
            self.emit_range(&mut dest, Len::Const(0), len, &[o], |t, i| t.elem(o, i));
        }
        let cell = self.view_output.then(|| {
            let off = self.alloc(1);
            let p = view.unwrap_or(self.out);
            self.b.ins().store(flags(), p, self.scratch, off);
            off as usize / 8
        });
        (self.len_value(len), cell)
    }
}
