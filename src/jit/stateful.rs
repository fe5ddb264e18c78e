//! The translator's ops with state cells in the caller's state block (ifGrDelay's timer,
//! sinceBest's record, hold's register): each runs at every step, also where its value is
//! not used, so the state sees every step as the interpreter's does.

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{types, InstBuilder, Value};
use cranelift_module::Module;

use super::translate::Translator;
use super::values::{flags, Len, Vector};
use super::JitError;
use crate::ir::Slot;

impl<M: Module> Translator<'_, M> {
    /// ifGrDelay: [`crate::ir::semantics::delay_step`] on the timer in the caller's state block, branch-free.
    pub(super) fn translate_if_gr_delay(
        &mut self,
        s: Slot,
        [a, b, c, d, e]: [Slot; 5],
        state: u32,
    ) {
        let off = (state * 8) as i32;
        let hold = self.b.ins().load(types::F64, flags(), self.state, off);
        let zero = self.fconst(0.0);
        // `hold > 0.0` is false for a NaN hold, so its negation is "unordered or ≤".
        let holding = self.b.ins().fcmp(FloatCC::GreaterThan, hold, zero);
        let idle = self
            .b
            .ins()
            .fcmp(FloatCC::UnorderedOrLessThanOrEqual, hold, zero);
        let test = self.greater(a, b);
        let d1 = self.first(d);
        let one = self.fconst(1.0);
        let counted = self.b.ins().fsub(hold, one);
        let steps = self.delay_steps(d1);
        let started = self.b.ins().fsub(steps, one);
        let idle_hold = self.b.ins().select(test, hold, started);
        let next = self.b.ins().select(holding, counted, idle_hold);
        self.b.ins().store(flags(), next, self.state, off);
        let cond = self.b.ins().band(idle, test);
        if self.demand[s as usize].any() {
            self.choose(s, cond, c, e);
        }
    }

    /// [`crate::ir::semantics::delay_steps`]: the steps a manoeuvre of `d1` seconds lasts,
    /// with the same saturating conversion and selects.
    fn delay_steps(&mut self, d1: Value) -> Value {
        use crate::ir::semantics::{STEP_NOISE, TWO_POW_52};
        let q = self.b.ins().fdiv(d1, self.dt);
        let noise = self.fconst(STEP_NOISE);
        let x = self.b.ins().fsub(q, noise);
        let int = self.b.ins().fcvt_to_sint_sat(types::I64, x);
        let t = self.b.ins().fcvt_from_sint(types::F64, int);
        let one = self.fconst(1.0);
        let t1 = self.b.ins().fadd(t, one);
        let below = self.b.ins().fcmp(FloatCC::LessThan, t, x);
        let ceil = self.b.ins().select(below, t1, t);
        let big = self.fconst(TWO_POW_52);
        let whole = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, x, big);
        let k = self.b.ins().select(whole, x, ceil);
        let enough = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, k, one);
        self.b.ins().select(enough, k, one)
    }

    /// sinceBest: a call of the native [`super::SINCE_BEST_SYMBOL`] on the record's cells in
    /// the caller's state block (run every step, as the record must see every value).
    pub(super) fn translate_since_best(
        &mut self,
        s: Slot,
        a: Slot,
        m: Slot,
        state: u32,
    ) -> Result<(), JitError> {
        let ptr = self.module.target_config().pointer_type();
        let cells = self.b.ins().iadd_imm_s(self.state, i64::from(state) * 8);
        let a1 = self.first(a);
        let m1 = self.first(m);
        let f = types::F64;
        let fref = self.import(super::SINCE_BEST_SYMBOL, &[ptr, f, f, f], &[f])?;
        let call = self.b.ins().call(fref, &[cells, a1, m1, self.dt]);
        let v = self.b.inst_results(call)[0];
        self.set(s, Len::Const(1), Some(Vector::Regs(vec![v])), Some(v));
        Ok(())
    }

    /// hold: [`crate::ir::semantics::hold_step`] on the register in the caller's state block,
    /// branch-free (run every step, as the register must see every condition).
    pub(super) fn translate_hold(&mut self, s: Slot, a: Slot, c: Slot, state: u32) {
        let off = (state * 8) as i32;
        let r = self.b.ins().load(types::F64, flags(), self.state, off);
        let a1 = self.first(a);
        let c1 = self.first(c);
        let zero = self.fconst(0.0);
        // Ordered: a NaN condition keeps the register.
        let set = self.b.ins().fcmp(FloatCC::GreaterThan, c1, zero);
        let next = self.b.ins().select(set, a1, r);
        self.b.ins().store(flags(), next, self.state, off);
        self.set(s, Len::Const(1), Some(Vector::Regs(vec![next])), Some(next));
    }
}
