//! The Cranelift JIT: compiles an [`ir::Program`] to one native step function per controller.
//!
//! # Pipeline
//! [`JitCompiler::compile`] is translate → declare → define → finalize, like cranelift-jit-demo:
//! the translator (`translate.rs`, one `translate_<op>` method per IR op) builds the function
//! body, the module declares and defines it, and finalizing makes it executable. Each
//! [`CompiledController`] owns its own `JITModule`, so dropping it frees the code memory.
//! The in-process JIT compiles with `opt_level = none` by default ([`JitOptions::optimize`]):
//! Cranelift's fixed per-function cost dominates these small functions, and the mid-end finds
//! little that the translator has not already folded.
//!
//! # The native function
//! ```text
//! extern "C" fn step(inputs: *const f64, state: *mut f64, dt: f64,
//!                    scratch: *mut f64, out: *mut f64) -> u64   // output length
//! ```
//! `inputs` is the flat [`crate::inputs`] buffer (at least [`Layout::inputs_len`] values),
//! read in place; `state` holds the [`Layout::state_len`] state cells (ifGrDelay timers,
//! sinceBest records and hold registers, 0.0 at the start of an episode); `scratch` is
//! [`Layout::scratch_len`] f64 of working memory whose contents do not matter between calls; `out` receives the output vector (room for [`Layout::out_len`]).
//! The code generation is generic over [`cranelift_module::Module`]: [`define_controller`]
//! emits the same function into an `ObjectModule` for a standalone controller, where a C
//! wrapper can keep `state` and `scratch` in one block (`state` first).
//!
//! # Semantics
//! Every op computes what [`crate::ir::semantics`] computes, bit for bit, with one exception:
//! the payload (and sign) of a NaN result is unspecified, as in IEEE 754 — min/max of long
//! windows run in `f64x2` lanes, and Cranelift's vector `fmin`/`fmax` return the canonical NaN.
//! Compare results with "both NaN" rather than by bits. −0.0, ±inf, subnormals, the
//! NaN-propagating min/max with −0 < +0, the left-to-right mean, `first()` of an empty vector
//! and the ifGrDelay timer all match exactly.
//!
//! # What the code looks like
//! Lengths known when compiling (all of them, unless ifGreater/ifGrDelay choose between branches
//! of different lengths) are constants; short exact vectors (≤ 8) live in registers in
//! straight-line code; long ones are loops over memory. Slices and the chosen branch of a
//! conditional are views (pointer + length), never copies. Only slots that reach the output
//! or a timer are computed, and a slot read only through `first()` computes only its first
//! element.

mod demand;
mod emit;
mod reduce;
mod stateful;
mod translate;
mod values;

use std::cell::RefCell;

use cranelift_codegen::ir::{types, AbiParam, Signature, UserFuncName};
use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_codegen::Context;
use cranelift_frontend::FunctionBuilderContext;
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, FuncId, Linkage, Module, ModuleError};

use crate::ir::{Op, Program};

/// The symbol the generated code calls for freeHeading: [`gpc_free_heading`] in the JIT, the
/// C runtime's copy (`src/compile/glue.c`) in compiled controllers.
pub const FREE_HEADING_SYMBOL: &str = "gpc_free_heading";

/// freeHeading for generated code: [`crate::ir::semantics::free_heading`] on raw parts.
///
/// # Safety
/// `s` must point to `n` readable `f64` and `g` to `gn` (either may be dangling when its
/// count is 0), valid for the duration of the call.
pub unsafe extern "C" fn gpc_free_heading(
    s: *const f64,
    n: u64,
    look: f64,
    width: f64,
    g: *const f64,
    gn: u64,
) -> f64 {
    // SAFETY: the caller's contract above.
    let (s, g) = unsafe { (vector(s, n), vector(g, gn)) };
    crate::ir::semantics::free_heading(s, look, width, g)
}

/// A vector the generated code passes as a pointer and a length.
///
/// # Safety
/// `p` must point to `n` readable `f64` for `'a` (it may be dangling when `n` is 0: an empty
/// slice is built without it).
unsafe fn vector<'a>(p: *const f64, n: u64) -> &'a [f64] {
    if n == 0 {
        &[]
    } else {
        // SAFETY: the contract above.
        unsafe { std::slice::from_raw_parts(p, n as usize) }
    }
}

/// The symbol the generated code calls for sinceBest: [`gpc_since_best`] in the JIT, the C
/// runtime's copy in compiled controllers.
pub const SINCE_BEST_SYMBOL: &str = "gpc_since_best";

/// sinceBest for generated code: [`crate::ir::semantics::since_best_step`] on the record's
/// cells.
///
/// # Safety
/// `cells` must point to [`crate::ir::semantics::SINCE_BEST_CELLS`] writable `f64`, not
/// aliased during the call.
pub unsafe extern "C" fn gpc_since_best(cells: *mut f64, a1: f64, m1: f64, dt: f64) -> f64 {
    use crate::ir::semantics::{since_best_step, SINCE_BEST_CELLS};
    // SAFETY: the caller's contract above.
    let c = unsafe { std::slice::from_raw_parts_mut(cells, SINCE_BEST_CELLS) };
    since_best_step(c, a1, m1, dt)
}

/// The symbol the generated code calls for rotate: [`gpc_rotate`] in the JIT, the C runtime's
/// copy in compiled controllers.
pub const ROTATE_SYMBOL: &str = "gpc_rotate";

/// rotate for generated code: [`crate::ir::semantics::rotate`] of `a`'s first two elements
/// (missing ones read 0), written to `out[0..2]`.
///
/// # Safety
/// `a` must point to `n` readable `f64` (dangling when `n` is 0) and `out` to two writable
/// `f64` that do not overlap them.
pub unsafe extern "C" fn gpc_rotate(a: *const f64, n: u64, theta: f64, out: *mut f64) {
    // SAFETY: the caller's contract above.
    let r = crate::ir::semantics::rotate(unsafe { vector(a, n) }, theta);
    // SAFETY: the caller's contract above.
    unsafe { std::ptr::copy_nonoverlapping(r.as_ptr(), out, 2) };
}

/// A JIT builder that resolves the natives generated code may call.
fn jit_builder(isa: OwnedTargetIsa) -> JITBuilder {
    let mut b = JITBuilder::with_isa(isa, default_libcall_names());
    b.symbol(FREE_HEADING_SYMBOL, gpc_free_heading as *const u8);
    b.symbol(SINCE_BEST_SYMBOL, gpc_since_best as *const u8);
    b.symbol(ROTATE_SYMBOL, gpc_rotate as *const u8);
    b
}

/// The native step function; see the [module docs](self) for the contract.
pub type StepFn = unsafe extern "C" fn(
    inputs: *const f64,
    state: *mut f64,
    dt: f64,
    scratch: *mut f64,
    out: *mut f64,
) -> u64;

/// Buffer sizes (in `f64`) a caller of the native step function must provide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Smallest input buffer the program may read.
    pub inputs_len: usize,
    /// ifGrDelay timers, zeroed per episode.
    pub state_len: usize,
    /// Working memory, never read before written (cell 0 is written first of all).
    pub scratch_len: usize,
    /// Longest possible output.
    pub out_len: usize,
}

impl Layout {
    fn of(program: &Program, scratch_len: usize) -> Layout {
        let inputs_len = program
            .ops
            .iter()
            .filter_map(|op| match *op {
                Op::Input { offset, len } => Some((offset + len) as usize),
                _ => None,
            })
            .max()
            .unwrap_or(0);
        Layout {
            inputs_len,
            state_len: program.state_len,
            scratch_len,
            out_len: program.lens[program.output as usize].max,
        }
    }
}

#[derive(thiserror::Error, Debug)]
pub enum JitError {
    #[error("Cranelift does not support this host: {0}")]
    UnsupportedHost(String),
    #[error("Cranelift setting: {0}")]
    Settings(#[from] settings::SetError),
    #[error("Cranelift code generation: {0}")]
    Codegen(#[from] cranelift_codegen::CodegenError),
    #[error("Cranelift module: {0}")]
    Module(Box<ModuleError>),
    #[error("invalid program: {0}")]
    InvalidProgram(String),
}

impl From<ModuleError> for JitError {
    fn from(e: ModuleError) -> Self {
        JitError::Module(Box::new(e))
    }
}

/// The largest offsets and sizes the generated code addresses with 32-bit displacements.
const MAX_ELEMS: usize = 1 << 24;

/// Rejects programs whose code would not be memory-safe: the generated code trusts the length
/// bounds to size its buffers, so they must be exactly what [`Program::new`] computes.
pub fn validate(program: &Program) -> Result<(), JitError> {
    let bad = |m: String| Err(JitError::InvalidProgram(m));
    let n = program.ops.len();
    if n == 0 || program.output as usize >= n || program.lens.len() != n {
        return bad(format!(
            "{n} ops, {} bounds, output {}",
            program.lens.len(),
            program.output
        ));
    }
    for (i, op) in program.ops.iter().enumerate() {
        if let Some(a) = op.args().into_iter().find(|&a| a as usize >= i) {
            return bad(format!("op {i} reads slot {a}, which is not before it"));
        }
        match *op {
            Op::Input { offset, len } if offset as usize + len as usize > MAX_ELEMS => {
                return bad(format!("op {i} reads input window {offset}+{len}"));
            }
            Op::IfGrDelay { state, .. } | Op::SinceBest { state, .. }
                if state as usize >= MAX_ELEMS =>
            {
                return bad(format!("op {i} uses state cell {state}"));
            }
            _ => {}
        }
    }
    let fresh = Program::new(program.ops.clone(), program.output);
    if fresh.lens != program.lens || fresh.state_len > program.state_len {
        return bad("length bounds or state size differ from Program::new".into());
    }
    // Each slot owns at most its bound plus one spill of ≤ 8 values.
    let scratch: usize = program.lens.iter().map(|b| b.max + 9).sum();
    if scratch > MAX_ELEMS {
        return bad(format!("needs {scratch} scratch values"));
    }
    Ok(())
}

/// The native step function's signature in `module`'s calling convention.
pub fn step_signature<M: Module>(module: &M) -> Signature {
    let ptr = module.target_config().pointer_type();
    let mut sig = module.make_signature();
    sig.params.extend([
        AbiParam::new(ptr),
        AbiParam::new(ptr),
        AbiParam::new(types::F64),
        AbiParam::new(ptr),
        AbiParam::new(ptr),
    ]);
    sig.returns.push(AbiParam::new(types::I64));
    sig
}

/// Translates `program` and defines it as function `name` in any Cranelift module (a
/// `JITModule`, or an `ObjectModule` for `gpc compile`). The caller finalizes or emits the
/// module. Returns the function and the buffer sizes its callers must provide.
pub fn define_controller<M: Module>(
    module: &mut M,
    program: &Program,
    name: &str,
    linkage: Linkage,
) -> Result<(FuncId, Layout), JitError> {
    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    define_controller_with(module, &mut ctx, &mut fctx, program, name, linkage)
}

/// [`define_controller`] reusing the caller's contexts (saves allocations per compile).
pub fn define_controller_with<M: Module>(
    module: &mut M,
    ctx: &mut Context,
    fctx: &mut FunctionBuilderContext,
    program: &Program,
    name: &str,
    linkage: Linkage,
) -> Result<(FuncId, Layout), JitError> {
    validate(program)?;
    module.clear_context(ctx);
    ctx.func.signature = step_signature(module);
    let layout = translate::translate(module, ctx, fctx, program, false)?.layout;
    let id = module.declare_function(name, linkage, &ctx.func.signature)?;
    ctx.func.name = UserFuncName::user(0, id.as_u32());
    let defined = module.define_function(id, ctx);
    module.clear_context(ctx);
    defined?;
    Ok((id, layout))
}

/// The Cranelift IR of `program`'s step function, before optimisation (for debugging and for
/// reading what the translator emits).
pub fn clif_text(program: &Program) -> Result<String, JitError> {
    validate(program)?;
    let isa = host_isa(JitOptions::default())?;
    let mut module = JITModule::new(jit_builder(isa));
    let mut ctx = module.make_context();
    ctx.func.signature = step_signature(&module);
    let translated = translate::translate(
        &mut module,
        &mut ctx,
        &mut FunctionBuilderContext::new(),
        program,
        false,
    );
    let text = ctx.func.display().to_string();
    // SAFETY: nothing was finalized, so no pointer into the module exists.
    unsafe { module.free_memory() };
    translated.map(|_| text)
}

/// Code generation settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JitOptions {
    /// Run Cranelift's IR verifier on every function (slower compiles; for tests).
    pub verify: bool,
    /// Cranelift's mid-end optimiser (`opt_level = speed`). Off (the default) compiles ~25%
    /// faster (fewer instructions); the translator already folds lengths and constants, so the
    /// code runs as fast (measured: under 1% more instructions per step on random programs).
    pub optimize: bool,
    /// Position-independent code (for object files).
    pub pic: bool,
}

// Derivable only in release builds, where `verify` defaults to false as well.
#[allow(clippy::derivable_impls)]
impl Default for JitOptions {
    fn default() -> Self {
        JitOptions {
            verify: cfg!(debug_assertions),
            optimize: false,
            pic: false,
        }
    }
}

/// The host ISA with `options`.
pub fn host_isa(options: JitOptions) -> Result<OwnedTargetIsa, JitError> {
    let yes_no = |b: bool| if b { "true" } else { "false" };
    let mut flags = settings::builder();
    flags.set("opt_level", if options.optimize { "speed" } else { "none" })?;
    flags.set("is_pic", yes_no(options.pic))?;
    flags.set("enable_verifier", yes_no(options.verify))?;
    let isa = cranelift_native::builder().map_err(|e| JitError::UnsupportedHost(e.into()))?;
    Ok(isa.finish(settings::Flags::new(flags))?)
}

/// Compiles programs for this host; holds the target ISA and reusable compilation contexts.
pub struct JitCompiler {
    isa: OwnedTargetIsa,
    ctx: Context,
    fctx: FunctionBuilderContext,
}

impl JitCompiler {
    /// An engine for the host with [`JitOptions::default`] (the verifier runs in debug
    /// builds only).
    pub fn new() -> Result<JitCompiler, JitError> {
        Self::with_options(JitOptions::default())
    }

    pub fn with_options(options: JitOptions) -> Result<JitCompiler, JitError> {
        Ok(JitCompiler {
            isa: host_isa(JitOptions {
                pic: false,
                ..options
            })?,
            ctx: Context::new(),
            fctx: FunctionBuilderContext::new(),
        })
    }

    pub fn isa(&self) -> &OwnedTargetIsa {
        &self.isa
    }

    /// Compiles `program` into its own code memory.
    pub fn compile(&mut self, program: &Program) -> Result<CompiledController, JitError> {
        validate(program)?;
        let module = JITModule::new(jit_builder(self.isa.clone()));
        // From here on the code memory is freed on every exit, error or not.
        let mut code = Code(Some(module));
        let module = code.0.as_mut().expect("just created");
        module.clear_context(&mut self.ctx);
        self.ctx.func.signature = step_signature(module);
        let translated = translate::translate(module, &mut self.ctx, &mut self.fctx, program, true);
        let defined = translated.and_then(|t| {
            let sig = &self.ctx.func.signature;
            let id = module.declare_function("gpc_controller_step", Linkage::Export, sig)?;
            self.ctx.func.name = UserFuncName::user(0, id.as_u32());
            module.define_function(id, &mut self.ctx)?;
            module.finalize_definitions()?;
            Ok((id, t))
        });
        module.clear_context(&mut self.ctx);
        let (id, translate::Translated { layout, view_cell }) = defined?;
        let ptr = module.get_finalized_function(id);
        // SAFETY: `ptr` is the entry of a function just finalized with `step_signature`, which
        // is `StepFn`'s signature in the host's C calling convention; it stays valid until
        // `code` frees the module, which happens only when the controller holding both drops.
        let func = unsafe { std::mem::transmute::<*const u8, StepFn>(ptr) };
        Ok(CompiledController {
            code,
            func,
            state: vec![0.0; layout.state_len],
            scratch: vec![0.0; layout.scratch_len],
            out: vec![0.0; layout.out_len],
            view_cell: view_cell.expect("JIT functions store a view"),
            layout,
        })
    }
}

/// A module whose code and data memory is freed when it drops.
struct Code(Option<JITModule>);

impl Drop for Code {
    fn drop(&mut self) {
        if let Some(module) = self.0.take() {
            // SAFETY: only the owning `CompiledController` holds pointers into this module, and
            // it is being dropped, so no function of the module runs or is called again.
            unsafe { module.free_memory() };
        }
    }
}

/// One compiled controller: its native code, its ifGrDelay timers and its working memory.
pub struct CompiledController {
    code: Code,
    func: StepFn,
    layout: Layout,
    state: Vec<f64>,
    scratch: Vec<f64>,
    out: Vec<f64>,
    /// The scratch cell where the step function leaves the output's address.
    view_cell: usize,
}

thread_local! {
    static ENGINE: RefCell<Option<JitCompiler>> = const { RefCell::new(None) };
}

impl CompiledController {
    /// Compiles `program` with this thread's [`JitCompiler`].
    pub fn compile(program: &crate::ir::Program) -> Result<CompiledController, JitError> {
        ENGINE.with(|engine| {
            let mut engine = engine.borrow_mut();
            if engine.is_none() {
                *engine = Some(JitCompiler::new()?);
            }
            engine.as_mut().expect("just set").compile(program)
        })
    }

    /// Clears the ifGrDelay timers (start of an episode).
    pub fn reset(&mut self) {
        self.state.fill(0.0);
    }

    /// Evaluates one control step of `dt` seconds; the same output as
    /// [`crate::interp::Interpreter::step`].
    ///
    /// # Panics
    /// If `inputs` is shorter than the windows the program reads.
    pub fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        assert!(
            inputs.len() >= self.layout.inputs_len,
            "the program reads {} inputs, got {}",
            self.layout.inputs_len,
            inputs.len()
        );
        debug_assert!(self.code.0.is_some());
        // SAFETY: the buffers have the sizes `layout` asks for (inputs checked above), and
        // the function stays alive as long as `self.code`.
        let n = unsafe {
            (self.func)(
                inputs.as_ptr(),
                self.state.as_mut_ptr(),
                dt,
                self.scratch.as_mut_ptr(),
                self.out.as_mut_ptr(),
            )
        };
        let n = n as usize;
        if n == 0 {
            return &[];
        }
        // SAFETY: the function stored the address of its `n`-element output in the view cell
        // (in bounds: `layout.scratch_len` counts it). The output is one of `inputs`, `scratch`,
        // `out` or the module's constant data, each holding `n` initialised values there.
        let view = unsafe {
            let p = self
                .scratch
                .as_ptr()
                .add(self.view_cell)
                .cast::<*const f64>()
                .read();
            std::slice::from_raw_parts(p, n)
        };
        let start = inputs.as_ptr() as usize;
        let at = view.as_ptr() as usize;
        if at >= start && at < start + std::mem::size_of_val(inputs) {
            // A window of the caller's inputs: copied, so the result borrows only `self`.
            self.out[..n].copy_from_slice(view);
            &self.out[..n]
        } else {
            // Memory owned by `self` (scratch, out or constant data): returned in place.
            view
        }
    }

    /// The ifGrDelay timers.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }
}
