//! ifGrDelay's manoeuvre lasts exactly `ceil(d / dt)` control steps (at least one) for every
//! duration and period on a grid, in the interpreter, the JIT and a compiled controller.
//! Counting seconds down by repeated `timer -= dt` was one step too long for 24 of 66 pairs.

use gpc::inputs;
use gpc::interp::Interpreter;
use gpc::ir::{Op, Program};
use gpc::jit::CompiledController;
use std::io::Write;
use std::process::{Command, Stdio};

const B: u32 = 1000;

/// ifGrDelay(a, b, c = [1], d, e = [-1]) with a, b and d read from the input buffer.
fn delay_program() -> Program {
    let ops = vec![
        Op::Input { offset: 0, len: 1 },
        Op::Input { offset: 1, len: 1 },
        Op::Const(vec![1.0].into()),
        Op::Input { offset: B, len: 1 },
        Op::Const(vec![-1.0].into()),
        Op::IfGrDelay {
            a: 0,
            b: 1,
            c: 2,
            d: 3,
            e: 4,
            state: 0,
        },
    ];
    Program::new(ops, 5)
}

/// Steps `step` runs with the test failing once and then holding, until the output is `c`.
fn manoeuvre_steps(mut step: impl FnMut(&[f64], f64) -> f64, d: f64, dt: f64) -> usize {
    let mut inputs = vec![0.0; B as usize + 1];
    inputs[B as usize] = d;
    inputs[0] = 0.0; // a = 0 > b = 0 fails: the manoeuvre starts
    assert_eq!(step(&inputs, dt), -1.0);
    inputs[0] = 1.0;
    let mut n = 1;
    while step(&inputs, dt) == -1.0 {
        n += 1;
        assert!(n < 10_000, "d = {d}, dt = {dt} never ends");
    }
    n
}

/// The grid: periods and durations in hundredths of a second, so the expected count is exact
/// integer arithmetic.
const PERIODS: [u32; 9] = [1, 2, 5, 10, 12, 20, 25, 50, 100];

fn expected(d: u32, dt: u32) -> usize {
    d.div_ceil(dt).max(1) as usize
}

#[test]
fn interpreter_and_jit_hold_ceil_d_over_dt_steps() {
    let program = delay_program();
    let mut jit = CompiledController::compile(&program).unwrap();
    let mut interp = Interpreter::new(program);
    let mut checked = 0;
    for dt in PERIODS {
        for d in 1..=300 {
            let (df, dtf) = (f64::from(d) / 100.0, f64::from(dt) / 100.0);
            interp.reset();
            jit.reset();
            let want = expected(d, dt);
            let i = manoeuvre_steps(|x, t| interp.step(x, t)[0], df, dtf);
            let j = manoeuvre_steps(|x, t| jit.step(x, t)[0], df, dtf);
            assert_eq!((i, j), (want, want), "d = {df} s, dt = {dtf} s");
            checked += 1;
        }
    }
    assert_eq!(checked, 2700);
}

#[test]
fn edge_durations() {
    let program = delay_program();
    let mut jit = CompiledController::compile(&program).unwrap();
    let mut interp = Interpreter::new(program);
    for (d, want) in [
        (0.0, 1),
        (-3.0, 1),
        (f64::NAN, 1),
        (1e-12, 1),
        (0.1, 1),
        (0.1000001, 2),
    ] {
        interp.reset();
        jit.reset();
        assert_eq!(
            manoeuvre_steps(|x, t| interp.step(x, t)[0], d, 0.1),
            want,
            "d = {d}"
        );
        assert_eq!(
            manoeuvre_steps(|x, t| jit.step(x, t)[0], d, 0.1),
            want,
            "d = {d}"
        );
    }
    // +inf never ends: the timer stays infinite in both.
    let mut inputs = vec![0.0; B as usize + 1];
    inputs[B as usize] = f64::INFINITY;
    interp.reset();
    jit.reset();
    for k in 0..1000 {
        inputs[0] = if k == 0 { 0.0 } else { 1.0 };
        assert_eq!(interp.step(&inputs, 0.1)[0], -1.0);
        assert_eq!(jit.step(&inputs, 0.1)[0], -1.0);
    }
    assert_eq!(jit.state()[0], f64::INFINITY);
}

/// The compiled controller: `ifGrDelay(goal_dist, danger, ones, goal_tan, zeros)` outputs
/// `zeros` for `goal_tan` seconds once the goal is nearer than `danger` (0.2 m).
#[test]
fn compiled_controller_holds_ceil_d_over_dt_steps() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("delay.tree");
    std::fs::write(
        &tree,
        "# gpc tree\ngrammar = \"nav\"\n---\nifGrDelay(goal_dist, danger, ones, goal_tan, zeros)\n",
    )
    .unwrap();
    let exe = dir.path().join("delay");
    let root = env!("CARGO_MANIFEST_DIR");
    let status = Command::new(env!("CARGO_BIN_EXE_gpc"))
        .args(["compile", tree.to_str().unwrap(), "-g"])
        .arg(format!("{root}/grammars/nav.cfg"))
        .args(["-o", exe.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let scan = vec!["5.6"; inputs::SCAN_BEAMS].join(",");
    let line = |dist: f64, d: f64, dt: f64, reset: bool| {
        format!(
            "{{\"reset\":{reset},\"wheels\":[0,0],\"goal\":[1,0],\"goal_dist\":{dist},\
             \"goal_tan\":{d},\"scan\":[{scan}],\"dt\":{dt}}}\n"
        )
    };
    // Per pair: one line that starts the manoeuvre, then enough lines to see it end.
    let mut input = String::new();
    let mut pairs = Vec::new();
    for dt in [5u32, 10, 20, 25] {
        for d in (5..=200).step_by(5) {
            let (df, dtf) = (f64::from(d) / 100.0, f64::from(dt) / 100.0);
            let lines = expected(d, dt) + 2;
            input.push_str(&line(0.1, df, dtf, true));
            for _ in 1..lines {
                input.push_str(&line(1.0, df, dtf, false));
            }
            pairs.push((d, dt, lines));
        }
    }
    let mut child = Command::new(&exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    let out = String::from_utf8(out.stdout).unwrap();
    let mut lines = out.lines();
    for (d, dt, n) in pairs {
        let outs: Vec<&str> = (0..n)
            .map(|_| lines.next().expect("one output per input"))
            .collect();
        let held = outs.iter().take_while(|l| l.starts_with("[0.0")).count();
        assert_eq!(held, expected(d, dt), "d = {d}/100 s, dt = {dt}/100 s");
    }
}
