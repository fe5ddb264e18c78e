//! Per-op tests of the JIT against hand-computed vectors (Table 4), including the edge cases:
//! empty vectors, ±0 in min/max, NaN, long windows (the vector loops) and runtime lengths.

use crate::jit_support;

use gpc::ir::{BinaryOp::*, Op, Program, UnaryOp::*};
use gpc::jit::CompiledController;
use jit_support::same_vec;

const B: u32 = 1000;

/// Runs `ops` (output = last op) with `a` at input offset 0 and `b` at offset `B`.
fn run(ops: Vec<Op>, a: &[f64], b: &[f64], dt: f64, steps: usize) -> Vec<Vec<f64>> {
    let mut inputs = vec![f64::NAN; 2 * B as usize];
    inputs[..a.len()].copy_from_slice(a);
    inputs[B as usize..B as usize + b.len()].copy_from_slice(b);
    let out = (ops.len() - 1) as u32;
    let program = Program::new(ops, out);
    let mut jit = CompiledController::compile(&program).expect("compiles");
    (0..steps).map(|_| jit.step(&inputs, dt).to_vec()).collect()
}

fn inputs_ab(a: &[f64], b: &[f64]) -> Vec<Op> {
    vec![
        Op::Input {
            offset: 0,
            len: a.len() as u32,
        },
        Op::Input {
            offset: B,
            len: b.len() as u32,
        },
    ]
}

fn un(op: gpc::ir::UnaryOp, a: &[f64]) -> Vec<f64> {
    let mut ops = inputs_ab(a, &[]);
    ops.push(Op::Unary { op, a: 0 });
    run(ops, a, &[], 0.1, 1).remove(0)
}

fn bin(op: gpc::ir::BinaryOp, a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut ops = inputs_ab(a, b);
    ops.push(Op::Binary { op, a: 0, b: 1 });
    run(ops, a, b, 0.1, 1).remove(0)
}

#[track_caller]
fn check(got: Vec<f64>, want: &[f64]) {
    assert!(same_vec(&got, want), "got {got:?}, want {want:?}");
}

#[test]
fn reductions() {
    check(un(Min, &[3.0, -1.0, 2.0]), &[-1.0]);
    check(un(Max, &[3.0, -1.0, 2.0]), &[3.0]);
    check(un(Mean, &[3.0, -1.0, 4.0]), &[2.0]);
    check(un(Min, &[]), &[]);
    check(un(Mean, &[]), &[]);
    check(un(Min, &[1.0, f64::NAN, 0.0]), &[f64::NAN]);
    check(un(Max, &[f64::NAN, 1.0]), &[f64::NAN]);
    assert!(un(Min, &[0.0, -0.0])[0].is_sign_negative());
    assert!(un(Max, &[-0.0, 0.0])[0].is_sign_positive());
    check(un(Mean, &[f64::INFINITY, f64::NEG_INFINITY]), &[f64::NAN]);
    check(un(Mean, &[1e308, 1e308, -1e308]), &[f64::INFINITY]);
}

#[test]
fn long_reductions_use_every_element() {
    // 680 beams: the f64x2 loop plus a scalar tail. Put the extreme in every position class.
    for n in [9, 16, 17, 23, 136, 227, 680] {
        for at in [0, 1, n / 2, n - 2, n - 1] {
            let mut a: Vec<f64> = (0..n).map(|i| 1.0 + i as f64 * 0.25).collect();
            a[at] = -7.0;
            check(un(Min, &a), &[-7.0]);
            a[at] = 1e9;
            check(un(Max, &a), &[1e9]);
            a[at] = f64::NAN;
            check(un(Min, &a), &[f64::NAN]);
            check(un(Max, &a), &[f64::NAN]);
            let zeros: Vec<f64> = (0..n).map(|i| if i == at { -0.0 } else { 0.0 }).collect();
            assert!(un(Min, &zeros)[0].is_sign_negative(), "n {n} at {at}");
            let zeros: Vec<f64> = zeros.iter().map(|z| -z).collect();
            assert!(un(Max, &zeros)[0].is_sign_positive(), "n {n} at {at}");
        }
        // Left to right: (1e308 + 1e308) overflows before −1e308 could bring it back.
        let mut a = vec![0.0; n];
        a[0] = 1e308;
        a[1] = 1e308;
        a[n - 1] = -1e308;
        check(un(Mean, &a), &[f64::INFINITY]);
        let a: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
        let want = a[1..].iter().fold(a[0], |s, x| s + x) / n as f64;
        check(un(Mean, &a), &[want]);
    }
}

#[test]
fn slices_follow_the_one_based_table() {
    let a: Vec<f64> = (1..=7).map(f64::from).collect();
    check(un(CutLeft, &a), &[4.0, 5.0, 6.0, 7.0]);
    check(un(CutRight, &a), &[1.0, 2.0, 3.0]);
    check(un(LeftThird, &a), &[1.0, 2.0]);
    check(un(CentralThird, &a), &[2.0, 3.0, 4.0, 5.0]);
    check(un(RightThird, &a), &[5.0, 6.0, 7.0]);
    check(un(CutRight, &[9.0]), &[]);
    check(un(CutLeft, &[9.0]), &[9.0]);
    check(un(CentralThird, &[9.0]), &[9.0]);
    check(un(LeftThird, &[9.0]), &[]);
    check(un(CutLeft, &[]), &[]);
    check(un(Double, &[1.5, -2.0, -0.0]), &[3.0, -4.0, -0.0]);
    let scan: Vec<f64> = (0..680).map(f64::from).collect();
    assert_eq!(un(CentralThird, &scan), scan[226..453].to_vec());
    assert_eq!(un(RightThird, &scan), scan[452..].to_vec());
    assert_eq!(un(CutLeft, &scan), scan[339..].to_vec());
    let doubled: Vec<f64> = scan.iter().map(|x| 2.0 * x).collect();
    assert_eq!(un(Double, &scan), doubled);
}

#[test]
fn long_and_short() {
    let a = [1.0, 2.0, 3.0];
    let b = [10.0];
    check(bin(PlusLong, &a, &b), &[11.0, 2.0, 3.0]);
    check(bin(PlusLong, &b, &a), &[11.0, 2.0, 3.0]);
    check(bin(MinusLong, &a, &b), &[-9.0, 2.0, 3.0]);
    check(bin(MinusLong, &b, &a), &[9.0, -2.0, -3.0]);
    // The negated tail is a sign flip: −(+0.0) is −0.0 (0 − 0.0 would be +0.0).
    check(
        bin(MinusLong, &[], &[0.0, f64::INFINITY]),
        &[-0.0, f64::NEG_INFINITY],
    );
    check(bin(ProductLong, &b, &a), &[10.0, 2.0, 3.0]);
    check(bin(RatioLong, &b, &a), &[10.0, 2.0, 3.0]);
    check(bin(RatioLong, &a, &b), &[0.1, 2.0, 3.0]);
    check(bin(MinusShort, &b, &a), &[9.0]);
    check(
        bin(RatioShort, &[1.0, 1.0], &[0.0, -0.0]),
        &[f64::INFINITY, f64::NEG_INFINITY],
    );
    check(bin(MinusLong, &[1.0, 2.0], &[3.0, 5.0]), &[-2.0, -3.0]);
    check(bin(PlusShort, &a, &[]), &[]);
    // Long vectors: loops for the common part and the tail.
    let long: Vec<f64> = (0..136).map(f64::from).collect();
    let mut want = long.clone();
    want[0] -= 1.0;
    want[1] -= 2.0;
    check(bin(MinusLong, &long, &[1.0, 2.0]), &want);
    let neg: Vec<f64> = long.iter().map(|x| -x).collect();
    let mut want = neg.clone();
    want[0] = 5.0;
    check(bin(MinusLong, &[5.0], &long), &want);
    let sq: Vec<f64> = long.iter().map(|x| x * x).collect();
    check(bin(ProductShort, &long, &long), &sq);
}

#[test]
fn number_ops_and_merges() {
    check(bin(PlusNumber, &[1.0, 2.0], &[10.0, 20.0]), &[11.0, 12.0]);
    check(
        bin(RatioNumber, &[1.0, 2.0], &[]),
        &[f64::INFINITY, f64::INFINITY],
    );
    check(bin(MinusNumber, &[1.0], &[f64::NAN]), &[f64::NAN]);
    check(bin(ProductNumber, &[], &[3.0]), &[]);
    check(bin(MergeVectors, &[1.0], &[2.0, 3.0]), &[1.0, 2.0, 3.0]);
    check(bin(MergeFirst, &[1.0, 5.0], &[]), &[1.0, 0.0]);
    check(bin(MergeFirst, &[], &[-0.0]), &[0.0, -0.0]);
    check(bin(PlusMinus, &[1.0, 1.0, 1.0], &[0.5]), &[1.5, 0.5, 1.5]);
    check(bin(PlusMinus, &[1.0, 1.0], &[0.5, 9.0]), &[1.5, 0.5]);
    let long = vec![1.0; 41];
    let want: Vec<f64> = (0..41)
        .map(|i| if i % 2 == 0 { 3.0 } else { -1.0 })
        .collect();
    check(bin(PlusMinus, &long, &[2.0]), &want);
    let merged: Vec<f64> = long.iter().chain(&want).copied().collect();
    check(bin(MergeVectors, &long, &want), &merged);
}

#[test]
fn constants() {
    let short = Op::Const(vec![1.0, -0.0].into());
    let long = Op::Const((0..20).map(f64::from).collect());
    let ops = vec![
        short,
        long,
        Op::Binary {
            op: MergeVectors,
            a: 0,
            b: 1,
        },
    ];
    let mut want = vec![1.0, -0.0];
    want.extend((0..20).map(f64::from));
    check(run(ops, &[], &[], 0.1, 1).remove(0), &want);
}

/// ifGreater between branches of different lengths: the result's length is only known at run
/// time, and everything downstream (slices, Long ops, reductions) works on it.
#[test]
fn runtime_lengths() {
    for (a1, want_len) in [(1.0, 3), (-1.0, 5)] {
        let mut ops = inputs_ab(&[a1, 7.0, 8.0], &[0.0, 1.0, 2.0, 3.0, 4.0]);
        ops.push(Op::IfGreater {
            a: 0,
            b: 1,
            c: 0,
            d: 1,
        });
        let picked = run(
            ops.clone(),
            &[a1, 7.0, 8.0],
            &[0.0, 1.0, 2.0, 3.0, 4.0],
            0.1,
            1,
        );
        assert_eq!(picked[0].len(), want_len);
        ops.push(Op::Unary {
            op: CentralThird,
            a: 2,
        });
        ops.push(Op::Binary {
            op: MinusLong,
            a: 1,
            b: 3,
        });
        ops.push(Op::Unary { op: Mean, a: 4 });
        let got = run(ops, &[a1, 7.0, 8.0], &[0.0, 1.0, 2.0, 3.0, 4.0], 0.1, 1);
        // centralThird of 3: round(3/3) = 1, a1..a2; of 5: round(5/3) = 2, b2..b3.
        let third: Vec<f64> = if want_len == 3 {
            vec![a1, 7.0]
        } else {
            vec![1.0, 2.0]
        };
        let b = [0.0, 1.0, 2.0, 3.0, 4.0];
        let diff: Vec<f64> = (0..5)
            .map(|i| b[i] - third.get(i).copied().unwrap_or(0.0))
            .collect();
        let mean = diff[1..].iter().fold(diff[0], |s, x| s + x) / 5.0;
        check(got[0].clone(), &[mean]);
    }
}

/// ifGrDelay: `c` while the test holds; when it fails, `e` for `d1` seconds, then the test
/// again. With d = 0.35 s and dt = 0.1 s the avoidance lasts 4 steps.
#[test]
fn if_gr_delay_holds_for_d_seconds() {
    let ops = vec![
        Op::Input { offset: 0, len: 1 },  // a: the test's left side
        Op::Input { offset: B, len: 1 },  // b
        Op::Const(vec![1.0, 1.0].into()), // c
        Op::Const(vec![0.35].into()),     // d
        Op::Const(vec![-1.0].into()),     // e (shorter: a runtime length)
        Op::IfGrDelay {
            a: 0,
            b: 1,
            c: 2,
            d: 3,
            e: 4,
            state: 0,
        },
    ];
    let program = Program::new(ops, 5);
    let mut jit = CompiledController::compile(&program).expect("compiles");
    let mut inputs = vec![0.0; 2 * B as usize];
    inputs[B as usize] = 0.5;
    let mut outs = Vec::new();
    for step in 0..7 {
        inputs[0] = if step == 0 { 0.0 } else { 1.0 }; // test false once, then true
        outs.push(jit.step(&inputs, 0.1).to_vec());
    }
    let e = vec![-1.0];
    let c = vec![1.0, 1.0];
    assert_eq!(
        outs,
        vec![e.clone(), e.clone(), e.clone(), e, c.clone(), c.clone(), c]
    );
    assert!(jit.state()[0] <= 0.0);
    jit.reset();
    assert_eq!(jit.state(), &[0.0]);
}

/// Controllers move between threads (a population evaluated with rayon).
#[test]
fn controllers_are_send() {
    fn is_send<T: Send>() {}
    is_send::<CompiledController>();
    is_send::<gpc::jit::JitCompiler>();
}
