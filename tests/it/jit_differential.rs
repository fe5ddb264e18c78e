//! Differential test of the JIT against the reference interpreter: random IR programs over the
//! Table 3 layout, adversarial inputs, multi-step episodes through the ifGrDelay timers.
//!
//! Seeded (override with `GPC_JIT_SEED`); sized by `GPC_JIT_PROGRAMS` (default 20,000 programs,
//! 5–12 steps each, so well over 100,000 (program, inputs) pairs).

use crate::jit_support;

use gpc::interp::Interpreter;
use gpc::ir::Program;
use gpc::jit::{CompiledController, JitCompiler, JitOptions};
use jit_support::*;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn describe(p: &Program) -> String {
    let mut s = format!("output {} state_len {}\n", p.output, p.state_len);
    for (i, (op, b)) in p.ops.iter().zip(&p.lens).enumerate() {
        s += &format!("  {i:3}: {op:?}  len {}..={}\n", b.min, b.max);
    }
    s
}

/// Runs one episode on both and panics with a reproducible report on the first difference.
fn check_episode(
    program: &Program,
    jit: &mut CompiledController,
    rng: &mut ChaCha8Rng,
    steps: usize,
    tag: &str,
) -> usize {
    let mut interp = Interpreter::new(program.clone());
    jit.reset();
    // Holding one input buffer for several steps lets timers count down with the test
    // unchanged, so both branches and the expiry are exercised.
    let mut inputs = random_inputs(rng);
    for step in 0..steps {
        if rng.random_bool(0.5) {
            inputs = random_inputs(rng);
        }
        let dt = random_dt(rng);
        let want = interp.step(&inputs, dt).to_vec();
        let got = jit.step(&inputs, dt).to_vec();
        if !same_vec(&want, &got) || !same_vec(interp.state(), jit.state()) {
            let diff: Vec<String> = want
                .iter()
                .zip(&got)
                .enumerate()
                .filter(|(_, (x, y))| !same(**x, **y))
                .take(5)
                .map(|(i, (x, y))| format!("[{i}] interp {x:e} jit {y:e}"))
                .collect();
            panic!(
                "{tag} step {step} dt {dt:e}: len interp {} jit {}; {diff:?}\nstate interp {:?} \
                 jit {:?}\n{}",
                want.len(),
                got.len(),
                interp.state(),
                jit.state(),
                describe(program)
            );
        }
    }
    steps
}

#[test]
fn jit_matches_interpreter_on_random_programs() {
    let seed = env_or("GPC_JIT_SEED", 0x6770_6321);
    let programs = env_or("GPC_JIT_PROGRAMS", 20_000);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let options = JitOptions {
        verify: true,
        ..JitOptions::default()
    };
    let mut engine = JitCompiler::with_options(options).expect("host supported");
    let (mut pairs, mut with_timer, mut dynamic) = (0, 0, 0);
    let start = std::time::Instant::now();
    for n in 0..programs {
        let depth = rng.random_range(3..=8);
        let program = ProgramGen::generate(&mut rng, depth);
        with_timer += usize::from(program.state_len > 0);
        dynamic += usize::from(program.lens.iter().any(|b| !b.is_exact()));
        let mut jit = engine
            .compile(&program)
            .unwrap_or_else(|e| panic!("compile: {e}\n{}", describe(&program)));
        let steps = rng.random_range(5..=12);
        let tag = format!("seed {seed:#x} program {n}");
        pairs += check_episode(&program, &mut jit, &mut rng, steps, &tag);
    }
    eprintln!(
        "{programs} programs ({with_timer} with timers, {dynamic} with runtime lengths), \
         {pairs} (program, inputs) pairs in {:.1?}",
        start.elapsed()
    );
    assert!(pairs >= 100_000 || programs < 20_000);
}

/// The thread-local entry point and `reset` behave like a fresh interpreter per episode.
#[test]
fn reset_restarts_the_timers() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut done = 0;
    while done < 200 {
        let program = ProgramGen::generate(&mut rng, 5);
        if program.state_len == 0 {
            continue;
        }
        let mut jit = CompiledController::compile(&program).expect("compiles");
        for episode in 0..3 {
            let tag = format!("reset program {done} episode {episode}");
            check_episode(&program, &mut jit, &mut rng, 8, &tag);
        }
        done += 1;
    }
}
