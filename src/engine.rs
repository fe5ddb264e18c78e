//! Running a program as the simulator's `Controller`: the reference interpreter or the JIT
//! (the user's `engine` choice), with the JIT falling back to the interpreter. The simulator
//! sees controllers, never programs or trees.

use crate::inputs;
use crate::interp::Interpreter;
use crate::ir::Program;
use crate::sim::Controller;
use serde::{Deserialize, Serialize};

/// Which engine evaluates controllers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The reference interpreter.
    Interp,
    /// Native code from Cranelift; falls back to the interpreter for a program it cannot
    /// compile.
    #[default]
    Jit,
    /// The JIT where a program will run long enough to repay its compilation
    /// ([`JIT_BREAK_EVEN_STEPS`] control steps), else the interpreter.
    Auto,
}

/// Evaluations after which compiling pays off: a compile (~145 µs) costs about as much as
/// this many interpreted steps saved (measured with `cargo bench --bench jit`).
pub const JIT_BREAK_EVEN_STEPS: usize = 1_500;

impl Engine {
    /// The engine that runs a program expected to take `steps` control steps: `Auto` becomes
    /// the JIT at or past the break-even, the interpreter below it.
    pub fn resolve(self, steps: usize) -> Engine {
        match self {
            Engine::Auto if steps >= JIT_BREAK_EVEN_STEPS => Engine::Jit,
            Engine::Auto => Engine::Interp,
            e => e,
        }
    }
}

impl std::str::FromStr for Engine {
    type Err = String;
    /// The names of the experiment file (`engine = "jit"`), so the two never disagree.
    fn from_str(s: &str) -> Result<Engine, String> {
        crate::syntax::parse_name(s, "engine")
    }
}

/// The beams of the scan a program can read: the laser casts only these.
pub fn beam_mask(p: &Program) -> Vec<bool> {
    p.inputs_read(inputs::INPUT_LEN)[inputs::SCAN..].to_vec()
}

/// Whether a program keeps no state between steps: it has no state cells (ifGrDelay timers,
/// sinceBest records and hold registers are the only state a program has).
pub fn stateless(p: &Program) -> bool {
    p.state_len == 0
}

/// The interpreter as a simulator controller.
pub struct InterpController {
    interp: Interpreter,
    beams: Vec<bool>,
    stateless: bool,
}

impl InterpController {
    pub fn new(p: Program) -> InterpController {
        InterpController {
            beams: beam_mask(&p),
            stateless: stateless(&p),
            interp: Interpreter::new(p),
        }
    }
}

impl Controller for InterpController {
    fn reset(&mut self) {
        self.interp.reset();
    }
    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        self.interp.step(inputs, dt)
    }
    fn beams_needed(&self) -> Option<&[bool]> {
        Some(&self.beams)
    }
    fn stateless(&self) -> bool {
        self.stateless
    }
}

/// Compiled code as a simulator controller.
pub struct JitController {
    code: crate::jit::CompiledController,
    beams: Vec<bool>,
    stateless: bool,
}

impl JitController {
    pub fn new(p: &Program) -> Result<JitController, crate::jit::JitError> {
        Ok(JitController {
            code: crate::jit::CompiledController::compile(p)?,
            beams: beam_mask(p),
            stateless: stateless(p),
        })
    }
}

impl Controller for JitController {
    fn reset(&mut self) {
        self.code.reset();
    }
    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        self.code.step(inputs, dt)
    }
    fn beams_needed(&self) -> Option<&[bool]> {
        Some(&self.beams)
    }
    fn stateless(&self) -> bool {
        self.stateless
    }
}

/// A controller for `p` on `engine`, expected to run `steps` control steps before it is
/// dropped. A JIT failure is reported once through `on_fallback` and the interpreter takes
/// over, so a run never stops for it.
pub fn controller(
    p: &Program,
    engine: Engine,
    steps: usize,
    on_fallback: &dyn Fn(&str),
) -> Box<dyn Controller> {
    match engine.resolve(steps) {
        Engine::Interp | Engine::Auto => Box::new(InterpController::new(p.clone())),
        Engine::Jit => match JitController::new(p) {
            Ok(c) => Box::new(c),
            Err(e) => {
                on_fallback(&format!("JIT failed ({e}); using the interpreter"));
                Box::new(InterpController::new(p.clone()))
            }
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_compiles_only_past_break_even() {
        assert_eq!(Engine::Auto.resolve(600), Engine::Interp);
        assert_eq!(Engine::Auto.resolve(JIT_BREAK_EVEN_STEPS), Engine::Jit);
        assert_eq!(Engine::Jit.resolve(1), Engine::Jit);
        assert_eq!(Engine::Interp.resolve(1 << 20), Engine::Interp);
        for name in ["interp", "jit", "auto"] {
            assert!(name.parse::<Engine>().is_ok());
        }
        let err = "llvm".parse::<Engine>().unwrap_err();
        assert!(err.contains("`interp`, `jit`"), "{err}");
    }
}
