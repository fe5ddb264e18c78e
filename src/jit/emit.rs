//! The translator's low-level emitters on the representations of `values.rs`: element
//! access, range loops, spills and length arithmetic. The op emitters of `translate.rs` build
//! on them.

use cranelift_codegen::ir::{condcodes::IntCC, BlockArg};
use cranelift_codegen::ir::{types, InstBuilder, Value};
use cranelift_module::Module;

use super::translate::Translator;
use super::values::{flags, vflags, Dest, Idx, Len, Mem, Vector, UNROLL};
use crate::ir::Slot;

impl<M: Module> Translator<'_, M> {
    pub(super) fn len(&self, s: Slot) -> Len {
        self.slots[s as usize]
            .len
            .expect("demand analysis computes the length of every slot it reads")
    }

    pub(super) fn vec(&self, s: Slot) -> &Vector {
        self.slots[s as usize]
            .vec
            .as_ref()
            .expect("demand analysis computes every slot read in full")
    }

    pub(super) fn iconst(&mut self, n: usize) -> Value {
        self.b.ins().iconst(types::I64, n as i64)
    }

    pub(super) fn fconst(&mut self, x: f64) -> Value {
        self.b.ins().f64const(x)
    }

    pub(super) fn len_value(&mut self, l: Len) -> Value {
        match l {
            Len::Const(n) => self.iconst(n),
            Len::Dyn(v) => v,
        }
    }

    /// Applies a length formula: folded when the length is known, emitted otherwise.
    pub(super) fn len_map(
        &mut self,
        l: Len,
        known: impl FnOnce(usize) -> usize,
        emit: impl FnOnce(&mut Self, Value) -> Value,
    ) -> Len {
        match l {
            Len::Const(n) => Len::Const(known(n)),
            Len::Dyn(v) => Len::Dyn(emit(self, v)),
        }
    }

    pub(super) fn len_binop(
        &mut self,
        a: Len,
        b: Len,
        known: impl FnOnce(usize, usize) -> usize,
        emit: impl FnOnce(&mut Self, Value, Value) -> Value,
    ) -> Len {
        match (a, b) {
            (Len::Const(x), Len::Const(y)) => Len::Const(known(x, y)),
            _ => {
                let (x, y) = (self.len_value(a), self.len_value(b));
                Len::Dyn(emit(self, x, y))
            }
        }
    }

    pub(super) fn len_min(&mut self, a: Len, b: Len) -> Len {
        self.len_binop(a, b, usize::min, |t, x, y| t.b.ins().umin(x, y))
    }

    pub(super) fn len_max(&mut self, a: Len, b: Len) -> Len {
        self.len_binop(a, b, usize::max, |t, x, y| t.b.ins().umax(x, y))
    }

    pub(super) fn len_add(&mut self, a: Len, b: Len) -> Len {
        self.len_binop(a, b, |x, y| x + y, |t, x, y| t.b.ins().iadd(x, y))
    }

    pub(super) fn len_sub(&mut self, a: Len, b: Len) -> Len {
        self.len_binop(a, b, |x, y| x - y, |t, x, y| t.b.ins().isub(x, y))
    }

    /// `len != 0` as an `i8` truth value (only for runtime lengths).
    pub(super) fn nonempty(&mut self, l: Value) -> Value {
        self.b.ins().icmp_imm_s(IntCC::NotEqual, l, 0)
    }

    /// Picks `x` when `l` is non-zero, else `y`, folding constant lengths.
    pub(super) fn if_nonempty(&mut self, l: Len, x: Value, y: Value) -> Value {
        match l {
            Len::Const(0) => y,
            Len::Const(_) => x,
            Len::Dyn(v) => {
                let c = self.nonempty(v);
                self.b.ins().select(c, x, y)
            }
        }
    }

    /// A fresh scratch region of `n` f64 (owned by one slot for the whole step).
    pub(super) fn alloc(&mut self, n: usize) -> i32 {
        let at = self.scratch_len;
        self.scratch_len += n;
        i32::try_from(at * 8).expect("validated: scratch fits in i32 byte offsets")
    }

    /// A pointer to an `f64` that holds 0.0: where `first()` of a possibly empty vector in
    /// memory reads, so that it never dereferences past the end of a window.
    pub(super) fn zero_cell(&mut self) -> Value {
        if let Some(z) = self.zero {
            return z;
        }
        // Scratch cell 0 is reserved; the store sits in straight-line code before any use.
        let zero = self.fconst(0.0);
        self.b.ins().store(flags(), zero, self.scratch, 0);
        self.zero = Some(self.scratch);
        self.scratch
    }

    /// The address of a memory vector's first element, as one value.
    pub(super) fn addr(&mut self, m: Mem) -> Value {
        if m.off == 0 {
            m.base
        } else {
            self.b.ins().iadd_imm_s(m.base, i64::from(m.off))
        }
    }

    pub(super) fn load_mem(&mut self, m: Mem, i: Idx) -> Value {
        match i {
            Idx::Const(k) => {
                let off = m.off + 8 * k as i32;
                self.b.ins().load(types::F64, flags(), m.base, off)
            }
            Idx::Dyn(i) => {
                let scaled = self.b.ins().ishl_imm_u(i, 3);
                let p = self.b.ins().iadd(m.base, scaled);
                self.b.ins().load(types::F64, flags(), p, m.off)
            }
            Idx::Pair(i) => {
                let scaled = self.b.ins().ishl_imm_u(i, 3);
                let p = self.b.ins().iadd(m.base, scaled);
                self.b.ins().load(types::F64X2, vflags(), p, m.off)
            }
        }
    }

    /// A scalar used with element `i`: splatted in a vectorised loop.
    pub(super) fn broadcast(&mut self, x: Value, i: Idx) -> Value {
        match i {
            Idx::Pair(_) => self.b.ins().splat(types::F64X2, x),
            _ => x,
        }
    }

    /// `i - n`, for reading the second part of a merge.
    pub(super) fn idx_sub(&mut self, i: Idx, n: Len) -> Idx {
        let dynamic = |t: &mut Self, i: Value| {
            let n = t.len_value(n);
            t.b.ins().isub(i, n)
        };
        match (i, n) {
            (Idx::Const(k), Len::Const(n)) => Idx::Const(k - n),
            (Idx::Const(k), _) => {
                let k = self.iconst(k);
                Idx::Dyn(dynamic(self, k))
            }
            (Idx::Dyn(i), _) => Idx::Dyn(dynamic(self, i)),
            (Idx::Pair(i), _) => Idx::Pair(dynamic(self, i)),
        }
    }

    /// Element `i` of slot `s`. Runtime indices only occur inside loops, which
    /// [`Self::ensure_mem`] every slot they read beforehand.
    pub(super) fn elem(&mut self, s: Slot, i: Idx) -> Value {
        let sv = &self.slots[s as usize];
        match (sv.vec.as_ref(), i) {
            (Some(Vector::Regs(r)), Idx::Const(k)) => r[k],
            (Some(Vector::Mem(m)), _) => {
                let m = *m;
                self.load_mem(m, i)
            }
            (Some(Vector::Regs(_)), _) => {
                let m = sv
                    .spilled
                    .expect("slots indexed in a loop are spilled first");
                self.load_mem(m, i)
            }
            (None, _) => unreachable!("slot {s} is read in full but was not computed in full"),
        }
    }

    /// Gives a register vector a memory home, once, so that loops can index it.
    pub(super) fn ensure_mem(&mut self, s: Slot) {
        let sv = &self.slots[s as usize];
        if sv.spilled.is_some() {
            return;
        }
        let Some(Vector::Regs(r)) = sv.vec.clone() else {
            return;
        };
        let off = self.alloc(r.len().max(1));
        for (k, v) in r.iter().enumerate() {
            self.b
                .ins()
                .store(flags(), *v, self.scratch, off + 8 * k as i32);
        }
        let m = Mem {
            base: self.scratch,
            off,
            len: Len::Const(r.len()),
        };
        self.slots[s as usize].spilled = Some(m);
    }

    /// Slot `s` as a memory vector (spilling registers if need be).
    pub(super) fn mem_of(&mut self, s: Slot) -> Mem {
        self.ensure_mem(s);
        let sv = &self.slots[s as usize];
        match sv.vec.as_ref() {
            Some(Vector::Mem(m)) => *m,
            _ => sv.spilled.expect("ensure_mem spills registers"),
        }
    }

    /// `first()` of slot `s`: element 1, or 0.0 for an empty vector; cached per slot.
    pub(super) fn first(&mut self, s: Slot) -> Value {
        if let Some(f) = self.slots[s as usize].first {
            return f;
        }
        let f = match self.vec(s).clone() {
            Vector::Regs(r) => match r.first() {
                Some(&v) => v,
                None => self.fconst(0.0),
            },
            Vector::Mem(m) => match m.len {
                Len::Const(0) => self.fconst(0.0),
                Len::Const(_) => self.load_mem(m, Idx::Const(0)),
                Len::Dyn(n) => {
                    // Branch-free: an empty window reads the zero cell instead.
                    let c = self.nonempty(n);
                    let p = self.addr(m);
                    let z = self.zero_cell();
                    let p = self.b.ins().select(c, p, z);
                    self.b.ins().load(types::F64, flags(), p, 0)
                }
            },
        };
        self.slots[s as usize].first = Some(f);
        f
    }

    /// Writes element `i` of a destination.
    fn put(&mut self, dest: &mut Dest, i: Idx, v: Value) {
        match (dest, i) {
            (Dest::Regs(r), Idx::Const(k)) => {
                debug_assert_eq!(r.len(), k, "register results are built in order");
                r.push(v);
            }
            (Dest::Mem { base, off }, Idx::Const(k)) => {
                self.b.ins().store(flags(), v, *base, *off + 8 * k as i32);
            }
            (Dest::Mem { base, off }, idx @ (Idx::Dyn(i) | Idx::Pair(i))) => {
                let scaled = self.b.ins().ishl_imm_u(i, 3);
                let p = self.b.ins().iadd(*base, scaled);
                let fl = if matches!(idx, Idx::Pair(_)) {
                    vflags()
                } else {
                    flags()
                };
                self.b.ins().store(fl, v, p, *off);
            }
            (Dest::Regs(_), _) => unreachable!("register results have known lengths"),
        }
    }

    /// Computes `dest[i] = f(i)` for `lo <= i < hi` (nothing when `hi <= lo`): unrolled when
    /// the range is known and short, otherwise a loop over pairs (`Idx::Pair`) and at most one
    /// last single element. `reads` lists the slots that `f` indexes, so that a loop finds
    /// them in memory.
    pub(super) fn emit_range(
        &mut self,
        dest: &mut Dest,
        lo: Len,
        hi: Len,
        reads: &[Slot],
        mut f: impl FnMut(&mut Self, Idx) -> Value,
    ) {
        if let (Len::Const(l), Len::Const(h)) = (lo, hi) {
            if h <= l {
                return;
            }
            if h - l <= UNROLL || matches!(dest, Dest::Regs(_)) {
                for k in l..h {
                    let v = f(self, Idx::Const(k));
                    self.put(dest, Idx::Const(k), v);
                }
                return;
            }
        }
        for &s in reads {
            self.ensure_mem(s);
        }
        // Segments always have `lo <= hi`, so the pair count is `(hi − lo) / 2`.
        let (pairs_end, known_pairs, odd) = match (lo, hi) {
            (Len::Const(l), Len::Const(h)) => {
                let e = l + ((h - l) & !1);
                (Len::Const(e), e > l, Some(h > e))
            }
            _ => {
                let (l, h) = (self.len_value(lo), self.len_value(hi));
                let n = self.b.ins().isub(h, l);
                let even = self.b.ins().band_imm_s(n, -2);
                (Len::Dyn(self.b.ins().iadd(l, even)), false, None)
            }
        };
        match (lo, pairs_end) {
            // Known and long: two pairs per iteration (half the loop overhead), then at most
            // one pair left over.
            (Len::Const(l), Len::Const(e)) if e - l >= 8 => {
                let quads_end = l + ((e - l) & !3);
                let (lv, qv) = (self.iconst(l), self.iconst(quads_end));
                self.emit_loop(lv, qv, 4, true, &[], |t, i, _| {
                    let v = f(t, Idx::Pair(i));
                    t.put(dest, Idx::Pair(i), v);
                    let i2 = t.b.ins().iadd_imm_s(i, 2);
                    let v = f(t, Idx::Pair(i2));
                    t.put(dest, Idx::Pair(i2), v);
                    Vec::new()
                });
                if quads_end < e {
                    let i = self.iconst(quads_end);
                    let v = f(self, Idx::Pair(i));
                    self.put(dest, Idx::Pair(i), v);
                }
            }
            _ => {
                let (l, e) = (self.len_value(lo), self.len_value(pairs_end));
                self.emit_loop(l, e, 2, known_pairs, &[], |t, i, _| {
                    let v = f(t, Idx::Pair(i));
                    t.put(dest, Idx::Pair(i), v);
                    Vec::new()
                });
            }
        }
        match (odd, pairs_end) {
            (Some(false), _) => {}
            (Some(true), Len::Const(k)) => {
                let v = f(self, Idx::Const(k));
                self.put(dest, Idx::Const(k), v);
            }
            _ => {
                // Zero or one element left: a loop that runs at most once.
                let (e, h) = (self.len_value(pairs_end), self.len_value(hi));
                self.emit_loop(e, h, 1, false, &[], |t, i, _| {
                    let v = f(t, Idx::Dyn(i));
                    t.put(dest, Idx::Dyn(i), v);
                    Vec::new()
                });
            }
        }
    }

    /// A counted loop `for (i = lo; i < hi; i += step)` carrying `accs` through block
    /// parameters; returns the accumulators' final values. Rotated (one test per iteration,
    /// at the bottom); `known_nonempty` drops the entry test.
    pub(super) fn emit_loop(
        &mut self,
        lo: Value,
        hi: Value,
        step: i64,
        known_nonempty: bool,
        accs: &[Value],
        mut body: impl FnMut(&mut Self, Value, &[Value]) -> Vec<Value>,
    ) -> Vec<Value> {
        let types: Vec<_> = accs
            .iter()
            .map(|&v| self.b.func.dfg.value_type(v))
            .collect();
        let body_block = self.b.create_block();
        let exit = self.b.create_block();
        self.b.append_block_param(body_block, types::I64);
        for &ty in &types {
            self.b.append_block_param(body_block, ty);
            self.b.append_block_param(exit, ty);
        }
        let args = |i: Value, accs: &[Value]| -> Vec<BlockArg> {
            std::iter::once(i)
                .chain(accs.iter().copied())
                .map(BlockArg::Value)
                .collect()
        };
        let exit_args: Vec<BlockArg> = accs.iter().copied().map(BlockArg::Value).collect();
        if known_nonempty {
            self.b.ins().jump(body_block, &args(lo, accs));
        } else {
            let go = self.b.ins().icmp(IntCC::SignedLessThan, lo, hi);
            self.b
                .ins()
                .brif(go, body_block, &args(lo, accs), exit, &exit_args);
        }
        self.b.switch_to_block(body_block);
        let params = self.b.block_params(body_block).to_vec();
        let next_accs = body(self, params[0], &params[1..]);
        let next = self.b.ins().iadd_imm_s(params[0], step);
        let again = self.b.ins().icmp(IntCC::SignedLessThan, next, hi);
        let exit_args: Vec<BlockArg> = next_accs.iter().copied().map(BlockArg::Value).collect();
        self.b
            .ins()
            .brif(again, body_block, &args(next, &next_accs), exit, &exit_args);
        self.b.switch_to_block(exit);
        self.b.block_params(exit).to_vec()
    }
}
