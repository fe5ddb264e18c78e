//! Dropping a compiled controller frees its code memory: compiling and dropping 20,000
//! programs keeps the resident set flat.

use crate::jit_support;

use gpc::jit::JitCompiler;
use jit_support::ProgramGen;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

/// `VmRSS` / `VmHWM` of this process in KiB (Linux only).
fn status_kib(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
fn compile_and_drop_keeps_rss_flat() {
    let Some(_) = status_kib("VmRSS:") else {
        eprintln!("no /proc/self/status; skipped");
        return;
    };
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let programs: Vec<_> = (0..500)
        .map(|_| {
            let depth = rng.random_range(3..=6);
            ProgramGen::generate(&mut rng, depth)
        })
        .collect();
    let mut engine = JitCompiler::new().expect("host supported");
    let inputs = gpc::inputs::new_buffer();
    let mut round = |n: usize| {
        for i in 0..n {
            let mut c = engine
                .compile(&programs[i % programs.len()])
                .expect("compiles");
            std::hint::black_box(c.step(&inputs, 0.1));
        }
    };
    // Warm up allocator pools and the engine's contexts before the baseline.
    round(2_000);
    let before = status_kib("VmRSS:").unwrap();
    round(20_000);
    let after = status_kib("VmRSS:").unwrap();
    let peak = status_kib("VmHWM:").unwrap_or(0);
    eprintln!("RSS after warm-up {before} KiB, after 20,000 more {after} KiB, peak {peak} KiB");
    // Leaking one 4 KiB code page per controller would add ~80 MB.
    assert!(
        after < before + 8 * 1024,
        "RSS grew from {before} KiB to {after} KiB"
    );
}
