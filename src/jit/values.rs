//! How the translator represents vectors and lengths while it emits code (the low-level
//! emitters built on them are in `emit.rs`).
//!
//! A length is a compile-time constant wherever the IR's [`LenBound`](crate::ir::LenBound) is
//! exact, and an `i64` SSA value otherwise. A vector is either a handful of SSA registers (exact
//! and at most [`UNROLL`] long: straight-line code, no memory traffic) or a window of memory
//! (the input buffer, a scratch region, a constant data object), addressed as `base + off`.

use cranelift_codegen::ir::{MemFlagsData, Value};

/// Longest exact vector kept in registers, and longest constant range emitted unrolled.
pub(super) const UNROLL: usize = 8;

/// A vector length.
#[derive(Clone, Copy, Debug)]
pub(super) enum Len {
    Const(usize),
    /// An `i64` value, `0 <= len <= bound.max`.
    Dyn(Value),
}

/// An element index, relative to the start of a vector.
#[derive(Clone, Copy, Debug)]
pub(super) enum Idx {
    Const(usize),
    Dyn(Value),
    /// Elements `i` and `i + 1` as one `f64x2`: the body of a vectorised loop. Lane-wise IEEE
    /// arithmetic is bit-identical to the scalar ops, so only the element type changes.
    Pair(Value),
}

/// A vector in memory: element `i` is the `f64` at `base + off + 8 i`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Mem {
    pub base: Value,
    pub off: i32,
    pub len: Len,
}

#[derive(Clone, Debug)]
pub(super) enum Vector {
    Regs(Vec<Value>),
    Mem(Mem),
}

/// Where an op writes its result.
#[derive(Clone, Debug)]
pub(super) enum Dest {
    Regs(Vec<Value>),
    Mem { base: Value, off: i32 },
}

/// What the translator knows about one slot.
#[derive(Clone, Debug, Default)]
pub(super) struct SlotVal {
    pub len: Option<Len>,
    pub vec: Option<Vector>,
    /// Element 1, or 0.0 when the vector is empty (the scalar that `ops::first` reads).
    pub first: Option<Value>,
    /// The vector in memory, when `vec` is registers that a loop had to index.
    pub spilled: Option<Mem>,
}

/// Scratch and input accesses never trap and are 8-byte aligned.
pub(super) fn flags() -> MemFlagsData {
    MemFlagsData::trusted()
}

/// `f64x2` accesses are only 8-byte aligned: windows start at any element.
pub(super) fn vflags() -> MemFlagsData {
    MemFlagsData::new().with_notrap()
}
