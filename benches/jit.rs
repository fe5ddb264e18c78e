//! Benchmarks of the JIT: per-evaluation time against the interpreter and hand-written Rust,
//! compile time, and the break-even number of evaluations.
//!
//! First prints per-program medians over random programs (depth 3–6), then runs criterion
//! groups. Suggested: `cargo bench --bench jit -- --warm-up-time 1 --measurement-time 3`.

#[path = "../tests/it/jit_support/mod.rs"]
mod jit_support;

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use gpc::inputs::{self, terminal_slot};
use gpc::interp::Interpreter;
use gpc::ir::semantics as ops;
use gpc::ir::{BinaryOp, Op, Program, Slot, UnaryOp};
use gpc::jit::{CompiledController, JitCompiler, JitOptions};
use jit_support::ProgramGen;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

const DT: f64 = 0.1;

/// A sensor reading like the simulator's: ranges in (0.05, 5.6) m, a goal ahead-left.
fn realistic_inputs(rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut buf = inputs::new_buffer();
    buf[inputs::WHEELS] = 0.3;
    buf[inputs::WHEELS + 1] = 0.25;
    inputs::fill_goal(&mut buf, 2.0, 0.7);
    for x in &mut buf[inputs::SCAN..] {
        *x = rng.random_range(0.05..inputs::LASER_RANGE);
    }
    buf
}

/// Builds a program from nested calls, post-order.
struct Builder(Vec<Op>);

impl Builder {
    fn push(&mut self, op: Op) -> Slot {
        self.0.push(op);
        (self.0.len() - 1) as Slot
    }
    fn input(&mut self, k: usize) -> Slot {
        let (offset, len) = terminal_slot(k).expect("terminal");
        self.push(Op::Input {
            offset: offset as u32,
            len: len as u32,
        })
    }
    fn un(&mut self, op: UnaryOp, a: Slot) -> Slot {
        self.push(Op::Unary { op, a })
    }
    fn bin(&mut self, op: BinaryOp, a: Slot, b: Slot) -> Slot {
        self.push(Op::Binary { op, a, b })
    }
    fn program(self) -> Program {
        let out = (self.0.len() - 1) as Slot;
        Program::new(self.0, out)
    }
}

/// `ifGrDelay(min(centralThird(in12)), 0.5, plusLong(in1, in2), in7, mergeFirst(in3, in4))`.
fn avoid_controller() -> Program {
    let mut b = Builder(Vec::new());
    let in12 = b.input(12);
    let central = b.un(UnaryOp::CentralThird, in12);
    let a = b.un(UnaryOp::Min, central);
    let half = b.push(Op::Const(vec![0.5].into()));
    let in1 = b.input(1);
    let in2 = b.input(2);
    let c = b.bin(BinaryOp::PlusLong, in1, in2);
    let d = b.input(7);
    let in3 = b.input(3);
    let in4 = b.input(4);
    let e = b.bin(BinaryOp::MergeFirst, in3, in4);
    b.push(Op::IfGrDelay {
        a,
        b: half,
        c,
        d,
        e,
        state: 0,
    });
    b.program()
}

/// Hand-written [`avoid_controller`]: the same expression, in Rust.
fn avoid_rust(inputs: &[f64], hold: &mut f64, dt: f64, out: &mut [f64; 3]) -> usize {
    let (o12, _) = terminal_slot(12).unwrap();
    let central = &inputs[o12 + 45..o12 + 91];
    let m = central[1..]
        .iter()
        .fold(central[0], |m, &x| ops::fmin(m, x));
    if ops::delay_step(hold, m > 0.5, inputs[inputs::RANGE], dt) {
        out[0] = inputs[0] + inputs[2];
        out[1] = inputs[1] + inputs[3];
        out[2] = inputs[4];
        3
    } else {
        out[0] = inputs[inputs::GOAL_TAN];
        out[1] = inputs[inputs::GOAL_DIST];
        2
    }
}

/// `mergeFirst(minusNumber(min(leftThird(in9)), in8), minusNumber(min(rightThird(in9)), in8))`.
fn scan_controller() -> Program {
    let mut b = Builder(Vec::new());
    let in9 = b.input(9);
    let in8 = b.input(8);
    let left = b.un(UnaryOp::LeftThird, in9);
    let lmin = b.un(UnaryOp::Min, left);
    let l = b.bin(BinaryOp::MinusNumber, lmin, in8);
    let right = b.un(UnaryOp::RightThird, in9);
    let rmin = b.un(UnaryOp::Min, right);
    let r = b.bin(BinaryOp::MinusNumber, rmin, in8);
    b.bin(BinaryOp::MergeFirst, l, r);
    b.program()
}

fn scan_rust(inputs: &[f64], out: &mut [f64; 2]) {
    let scan = &inputs[inputs::SCAN..inputs::SCAN + 680];
    let min = |s: &[f64]| s[1..].iter().fold(s[0], |m, &x| ops::fmin(m, x));
    out[0] = min(&scan[..227]) - inputs[inputs::DANGER];
    out[1] = min(&scan[452..]) - inputs[inputs::DANGER];
}

/// Mean time of one call of `f`, over at least ~1 ms of calls.
fn time_per_call(mut f: impl FnMut()) -> Duration {
    let mut n = 16u32;
    loop {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        let e = t.elapsed();
        if e >= Duration::from_millis(1) {
            return e / n;
        }
        n *= 4;
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn random_programs(n: usize) -> Vec<Program> {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    (0..n)
        .map(|_| {
            let depth = rng.random_range(3..=6);
            ProgramGen::generate(&mut rng, depth)
        })
        .collect()
}

/// Per-program medians: the numbers the targets are stated in.
fn report_random_programs(programs: &[Program], inputs: &[f64], optimize: bool) {
    let options = JitOptions {
        optimize,
        ..JitOptions::default()
    };
    let mut engine = JitCompiler::with_options(options).expect("host supported");
    // Warm-up: the process's first compiles pay for heap growth and lazy initialisation,
    // which would otherwise bias whichever report runs first.
    for p in programs {
        black_box(engine.compile(p).expect("compiles"));
    }
    let (mut speedup, mut compile_us, mut interp_ns, mut jit_ns, mut breakeven) =
        (vec![], vec![], vec![], vec![], vec![]);
    for p in programs {
        let t = Instant::now();
        let mut jit = engine.compile(p).expect("compiles");
        let c = t.elapsed().as_secs_f64();
        let mut interp = Interpreter::new(p.clone());
        let ti = time_per_call(|| {
            black_box(interp.step(black_box(inputs), DT));
        })
        .as_secs_f64();
        let tj = time_per_call(|| {
            black_box(jit.step(black_box(inputs), DT));
        })
        .as_secs_f64();
        speedup.push(ti / tj);
        compile_us.push(c * 1e6);
        interp_ns.push(ti * 1e9);
        jit_ns.push(tj * 1e9);
        breakeven.push(if ti > tj {
            c / (ti - tj)
        } else {
            f64::INFINITY
        });
    }
    println!(
        "random programs (n = {}, depth 3-6, optimize {optimize}), medians per program:\n  interpreter {:.0} ns/eval, \
         JIT {:.0} ns/eval, speedup {:.1}x (min {:.1}x)\n  compile {:.0} us (max {:.0} us), \
         break-even {:.0} evaluations",
        programs.len(),
        median(&mut interp_ns),
        median(&mut jit_ns),
        median(&mut speedup.clone()),
        speedup.iter().copied().fold(f64::INFINITY, f64::min),
        median(&mut compile_us.clone()),
        compile_us.iter().copied().fold(0.0, f64::max),
        median(&mut breakeven),
    );
}

fn bench_controllers(c: &mut Criterion, inputs: &[f64]) {
    let mut g = c.benchmark_group("avoid");
    let p = avoid_controller();
    let mut interp = Interpreter::new(p.clone());
    g.bench_function("interp", |b| {
        b.iter(|| black_box(interp.step(black_box(inputs), DT).len()))
    });
    let mut jit = CompiledController::compile(&p).expect("compiles");
    g.bench_function("jit", |b| {
        b.iter(|| black_box(jit.step(black_box(inputs), DT).len()))
    });
    let (mut hold, mut out) = (0.0, [0.0; 3]);
    g.bench_function("rust", |b| {
        b.iter(|| black_box(avoid_rust(black_box(inputs), &mut hold, DT, &mut out)))
    });
    g.finish();

    let mut g = c.benchmark_group("scan");
    let p = scan_controller();
    let mut interp = Interpreter::new(p.clone());
    g.bench_function("interp", |b| {
        b.iter(|| black_box(interp.step(black_box(inputs), DT).len()))
    });
    let mut jit = CompiledController::compile(&p).expect("compiles");
    g.bench_function("jit", |b| {
        b.iter(|| black_box(jit.step(black_box(inputs), DT).len()))
    });
    let mut out = [0.0; 2];
    g.bench_function("rust", |b| {
        b.iter(|| {
            scan_rust(black_box(inputs), &mut out);
            black_box(out[0])
        })
    });
    g.finish();
}

fn bench_random(c: &mut Criterion, programs: &[Program], inputs: &[f64]) {
    let mut g = c.benchmark_group("random_set");
    let mut interps: Vec<_> = programs
        .iter()
        .map(|p| Interpreter::new(p.clone()))
        .collect();
    g.bench_function("interp_all", |b| {
        b.iter(|| {
            for i in &mut interps {
                black_box(i.step(black_box(inputs), DT).len());
            }
        })
    });
    let mut jits: Vec<_> = programs
        .iter()
        .map(|p| CompiledController::compile(p).expect("compiles"))
        .collect();
    g.bench_function("jit_all", |b| {
        b.iter(|| {
            for j in &mut jits {
                black_box(j.step(black_box(inputs), DT).len());
            }
        })
    });
    let mut engine = JitCompiler::new().expect("host supported");
    let mut k = 0;
    g.bench_function("compile_one", |b| {
        b.iter(|| {
            k = (k + 1) % programs.len();
            black_box(engine.compile(&programs[k]).expect("compiles"));
        })
    });
    g.finish();
}

/// `GPC_JIT_PROFILE=compile|jit|interp`: a fixed amount of one kind of work and nothing else,
/// for `perf stat -e instructions` or callgrind (robust against a loaded machine).
fn profile(kind: &str, programs: &[Program], inputs: &[f64]) {
    let rounds: usize = std::env::var("GPC_JIT_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    let t = Instant::now();
    match kind {
        "compile" => {
            for _ in 0..rounds {
                for p in programs {
                    black_box(CompiledController::compile(p).expect("compiles"));
                }
            }
        }
        "jit" | "interp" => {
            let mut jits: Vec<_> = programs
                .iter()
                .map(|p| CompiledController::compile(p).expect("compiles"))
                .collect();
            let mut interps: Vec<_> = programs
                .iter()
                .map(|p| Interpreter::new(p.clone()))
                .collect();
            let t = Instant::now();
            for _ in 0..rounds * 1000 {
                if kind == "jit" {
                    for j in &mut jits {
                        black_box(j.step(black_box(inputs), DT).len());
                    }
                } else {
                    for i in &mut interps {
                        black_box(i.step(black_box(inputs), DT).len());
                    }
                }
            }
            let per = t.elapsed().as_secs_f64() / (rounds * 1000 * programs.len()) as f64;
            println!("{kind}: {:.1} ns per evaluation (mean)", per * 1e9);
        }
        "each" => {
            let mut rows = vec![];
            for (k, p) in programs.iter().enumerate() {
                let mut jit = CompiledController::compile(p).expect("compiles");
                let mut interp = Interpreter::new(p.clone());
                let best = |f: &mut dyn FnMut()| {
                    (0..3)
                        .map(|_| time_per_call(&mut *f).as_secs_f64())
                        .fold(f64::INFINITY, f64::min)
                };
                let ti = best(&mut || {
                    black_box(interp.step(black_box(inputs), DT));
                });
                let tj = best(&mut || {
                    black_box(jit.step(black_box(inputs), DT));
                });
                let n = jit.step(inputs, DT).len();
                rows.push((ti / tj, k, ti * 1e9, tj * 1e9, n, p.ops.len()));
            }
            rows.sort_by(|a, b| a.0.total_cmp(&b.0));
            for r in &rows {
                println!(
                    "{:6.2}x  #{:<3} interp {:7.0} ns  jit {:6.1} ns  out {:4}  ops {}",
                    r.0, r.1, r.2, r.3, r.4, r.5
                );
            }
        }
        "clif" => {
            let mut sizes: Vec<f64> = programs
                .iter()
                .map(|p| {
                    let text = gpc::jit::clif_text(p).expect("translates");
                    text.lines()
                        .filter(|l| {
                            l.contains(" = ")
                                || l.trim_start().starts_with("store")
                                || l.trim_start().starts_with("brif")
                                || l.trim_start().starts_with("jump")
                        })
                        .count() as f64
                })
                .collect();
            if let Ok(k) = std::env::var("GPC_JIT_DUMP") {
                let k: usize = k.parse().unwrap();
                println!(
                    "{:?}\n{}",
                    programs[k],
                    gpc::jit::clif_text(&programs[k]).unwrap()
                );
            }
            let total: f64 = sizes.iter().sum();
            println!(
                "clif: median {} mean {:.0} instructions",
                median(&mut sizes),
                total / programs.len() as f64
            );
        }
        _ => panic!("GPC_JIT_PROFILE is compile, jit or interp"),
    }
    let per = t.elapsed().as_secs_f64() / (rounds * programs.len()) as f64;
    println!("{kind}: {rounds} rounds, {:.1} us per program", per * 1e6);
}

fn main() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let inputs = realistic_inputs(&mut rng);
    let mut programs = random_programs(200);
    if let Ok(k) = std::env::var("GPC_JIT_ONLY") {
        let p = programs[k.parse::<usize>().expect("index")].clone();
        programs = vec![p; 200];
    }
    if let Ok(kind) = std::env::var("GPC_JIT_PROFILE") {
        profile(&kind, &programs, &inputs);
        return;
    }
    // The default first (`CompiledController::compile` uses it), then the other setting.
    let default = JitOptions::default().optimize;
    report_random_programs(&programs, &inputs, default);
    report_random_programs(&programs, &inputs, !default);
    let mut c = Criterion::default().configure_from_args();
    bench_controllers(&mut c, &inputs);
    bench_random(&mut c, &programs, &inputs);
    c.final_summary();
}
