//! The numeric meaning of every Table 4 operation (`docs/semantics.md` in executable form), one
//! function per rule, on slices. Each writes its result to the front of `out`
//! (which is long enough by the length bounds of `ir`) and returns the result's length.

use super::{self as ir, BinaryOp, UnaryOp};

pub use super::free_heading::{free_heading, FREE_HEADING_FOV};

/// Element 1 of a vector as the scalar-reading rules see it: an empty vector reads 0.0.
#[inline]
pub fn first(a: &[f64]) -> f64 {
    a.first().copied().unwrap_or(0.0)
}

/// IEEE 754-2019 `minimum`: NaN if either is NaN, and −0.0 below +0.0.
#[inline]
pub fn fmin(x: f64, y: f64) -> f64 {
    if x.is_nan() || y.is_nan() {
        f64::NAN
    } else if x == y {
        // Equal non-NaNs differ only for ±0.0: OR-ing the sign bits picks −0.0.
        f64::from_bits(x.to_bits() | y.to_bits())
    } else if x < y {
        x
    } else {
        y
    }
}

/// IEEE 754-2019 `maximum`: NaN if either is NaN, and +0.0 above −0.0.
#[inline]
pub fn fmax(x: f64, y: f64) -> f64 {
    if x.is_nan() || y.is_nan() {
        f64::NAN
    } else if x == y {
        f64::from_bits(x.to_bits() & y.to_bits())
    } else if x > y {
        x
    } else {
        y
    }
}

pub fn unary(op: UnaryOp, a: &[f64], out: &mut [f64]) -> usize {
    let n = a.len();
    let copy = |out: &mut [f64], s: &[f64]| {
        out[..s.len()].copy_from_slice(s);
        s.len()
    };
    match op {
        UnaryOp::Min | UnaryOp::Max | UnaryOp::Mean => {
            let Some((&a0, rest)) = a.split_first() else {
                return 0;
            };
            out[0] = match op {
                UnaryOp::Min => rest.iter().fold(a0, |m, &x| fmin(m, x)),
                UnaryOp::Max => rest.iter().fold(a0, |m, &x| fmax(m, x)),
                // Summed left to right, then divided: the JIT keeps this order.
                _ => rest.iter().fold(a0, |s, &x| s + x) / n as f64,
            };
            1
        }
        UnaryOp::Double => {
            for (o, &x) in out.iter_mut().zip(a) {
                *o = 2.0 * x;
            }
            n
        }
        UnaryOp::CutLeft => copy(out, &a[ir::cut_left_start(n)..]),
        UnaryOp::CutRight => copy(out, &a[..n / 2]),
        UnaryOp::LeftThird => copy(out, &a[..ir::third(n)]),
        UnaryOp::CentralThird => copy(out, &a[ir::central_start(n)..n - ir::third(n)]),
        UnaryOp::RightThird => copy(out, &a[ir::right_start(n)..]),
    }
}

#[inline]
fn arith(op: BinaryOp, x: f64, y: f64) -> f64 {
    use BinaryOp::*;
    match op {
        PlusLong | PlusShort | PlusNumber => x + y,
        MinusLong | MinusShort | MinusNumber => x - y,
        ProductLong | ProductShort | ProductNumber => x * y,
        _ => x / y,
    }
}

pub fn binary(op: BinaryOp, a: &[f64], b: &[f64], out: &mut [f64]) -> usize {
    use BinaryOp::*;
    let (na, nb) = (a.len(), b.len());
    match op {
        PlusLong | MinusLong | ProductLong | RatioLong => {
            let n = na.min(nb);
            for i in 0..n {
                out[i] = arith(op, a[i], b[i]);
            }
            if na > nb {
                out[n..na].copy_from_slice(&a[n..]);
            } else if op == MinusLong {
                // The tail of b enters negated: 0 − b_i, written as −b_i (sign flip).
                for i in n..nb {
                    out[i] = -b[i];
                }
            } else {
                out[n..nb].copy_from_slice(&b[n..]);
            }
            na.max(nb)
        }
        PlusShort | MinusShort | ProductShort | RatioShort => {
            let n = na.min(nb);
            for i in 0..n {
                out[i] = arith(op, a[i], b[i]);
            }
            n
        }
        PlusNumber | MinusNumber | ProductNumber | RatioNumber => {
            let b1 = first(b);
            for i in 0..na {
                out[i] = arith(op, a[i], b1);
            }
            na
        }
        MergeVectors => {
            out[..na].copy_from_slice(a);
            out[na..na + nb].copy_from_slice(b);
            na + nb
        }
        MergeFirst => {
            out[0] = first(a);
            out[1] = first(b);
            2
        }
        PlusMinus => {
            let b1 = first(b);
            for i in 0..na {
                out[i] = if i % 2 == 0 { a[i] + b1 } else { a[i] - b1 };
            }
            na
        }
    }
}

/// The ifGreater test: `a1 > b1`, false when either is NaN.
#[inline]
pub fn greater(a: &[f64], b: &[f64]) -> bool {
    first(a) > first(b)
}

/// Float noise below this many steps is ignored when a duration is turned into steps
/// (0.7 s / 0.1 s is 6.999999999999999, and 7 steps are meant).
pub const STEP_NOISE: f64 = 1e-9;

/// The number of control steps a manoeuvre of `d1` seconds lasts at period `dt`:
/// `ceil(d1 / dt)` with [`STEP_NOISE`] ignored, at least 1 (a NaN or non-positive `d1` gives
/// 1); `+inf` (or `dt = 0`) never ends. Computed with a saturating integer conversion, as the
/// JIT does, so both agree bit for bit.
#[inline]
pub fn delay_steps(d1: f64, dt: f64) -> f64 {
    let x = d1 / dt - STEP_NOISE;
    let t = (x as i64) as f64;
    let ceil = if t < x { t + 1.0 } else { t };
    // From 2^52 on every f64 is whole (and the conversion would saturate): x is the count.
    let k = if x >= TWO_POW_52 { x } else { ceil };
    if k >= 1.0 {
        k
    } else {
        1.0
    }
}

/// 2^52: the smallest f64 from which every value is a whole number.
pub const TWO_POW_52: f64 = 4_503_599_627_370_496.0;

/// One step of ifGrDelay's timer. `hold` is the state cell: control steps of the manoeuvre
/// still to come (a whole number, or +inf). Returns true when the output is `c`, false when
/// it is `e`.
#[inline]
pub fn delay_step(hold: &mut f64, test: bool, d1: f64, dt: f64) -> bool {
    if *hold > 0.0 {
        *hold -= 1.0;
        false
    } else if test {
        true
    } else {
        *hold = delay_steps(d1, dt) - 1.0;
        false
    }
}

/// State cells of one sinceBest: `[steps since the record, the record, 1 once there is one]`.
pub const SINCE_BEST_CELLS: usize = 3;

/// One step of sinceBest(a, m) (nav-plus, `docs/semantics.md`) on its cells `c`: `a1` sets a
/// new record when it is the first non-NaN value of the episode or lies more than `m1` below
/// the record (`a1 < record − m1`, false for NaN). A record restarts the count; any other step
/// adds one. Returns `[count · dt]`, the seconds since the last record.
#[inline]
pub fn since_best_step(c: &mut [f64], a1: f64, m1: f64, dt: f64) -> f64 {
    let record = if c[2] == 0.0 {
        !a1.is_nan()
    } else {
        a1 < c[1] - m1
    };
    if record {
        c[0] = 0.0;
        c[1] = a1;
        c[2] = 1.0;
    } else {
        c[0] += 1.0;
    }
    c[0] * dt
}

/// One step of hold(a, c) (nav-plus, `docs/semantics.md`) on its register `r`: `r ← a1` when
/// `c1 > 0` (false for NaN), unchanged otherwise. Returns `r` after the step.
#[inline]
pub fn hold_step(r: &mut f64, a1: f64, c1: f64) -> f64 {
    if c1 > 0.0 {
        *r = a1;
    }
    *r
}

/// rotate(a, b) (nav-plus, `docs/semantics.md`): `[a1 cos θ − a2 sin θ, a1 sin θ + a2 cos θ]`
/// with `θ = b1` (counter-clockwise, towards the robot's left, for a vector in its frame);
/// missing elements of `a` read 0, and the result always has two elements.
#[inline]
pub fn rotate(a: &[f64], theta: f64) -> [f64; 2] {
    let (a1, a2) = (first(a), a.get(1).copied().unwrap_or(0.0));
    let (s, c) = (theta.sin(), theta.cos());
    [a1 * c - a2 * s, a1 * s + a2 * c]
}

#[cfg(test)]
mod memory_tests {
    use super::*;

    /// Runs sinceBest over `xs` with margin `m` at 0.1 s; returns the outputs.
    fn since_best(xs: &[f64], m: f64) -> Vec<f64> {
        let mut c = [0.0; SINCE_BEST_CELLS];
        xs.iter()
            .map(|&x| since_best_step(&mut c, x, m, 0.1))
            .collect()
    }

    #[test]
    fn since_best_counts_the_steps_since_a_record_by_the_margin() {
        // 5 is the first record; 4.9 is not 0.2 below it, 4.7 is; 4.6 is not below 4.7 − 0.2.
        let got = since_best(&[5.0, 4.9, 4.9, 4.7, 4.6, 6.0, 4.4], 0.2);
        let want = [0.0, 0.1, 0.2, 0.0, 0.1, 0.2, 0.0];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        // Counted in whole steps: 30 steps are 30 · 0.1, not a sum of thirty 0.1s.
        let flat = since_best(&[1.0; 31], 0.0);
        assert_eq!(flat[30], 30.0 * 0.1);
    }

    #[test]
    fn hold_keeps_the_value_of_the_last_step_whose_condition_was_positive() {
        let mut r = 0.0;
        let steps = [
            (5.0, 0.0, 0.0),      // never set yet: 0
            (6.0, 1.0, 6.0),      // set
            (7.0, -1.0, 6.0),     // kept
            (8.0, f64::NAN, 6.0), // a NaN condition keeps it
            (f64::NAN, 2.0, f64::NAN),
            (9.0, f64::INFINITY, 9.0),
            (-0.0, 1e-300, -0.0), // any positive condition, and the sign of zero kept
        ];
        for (a, c, want) in steps {
            let got = hold_step(&mut r, a, c);
            assert_eq!(got.to_bits(), want.to_bits(), "hold({a}, {c})");
            assert_eq!(r.to_bits(), want.to_bits());
        }
    }

    #[test]
    fn since_best_edge_cases() {
        // NaN before the first value is no record: the count runs from the episode's start.
        assert_eq!(
            since_best(&[f64::NAN, f64::NAN, 2.0, 3.0], 0.0)[1..],
            [0.2, 0.0, 0.1][..]
        );
        // A NaN after it is never a record.
        assert_eq!(since_best(&[2.0, f64::NAN, 1.0], 0.5)[1..], [0.1, 0.0][..]);
        // A NaN margin allows no record after the first; a negative one re-records values
        // up to |m| above the record.
        assert_eq!(since_best(&[2.0, 1.0, 0.0], f64::NAN), vec![0.0, 0.1, 0.2]);
        assert_eq!(
            since_best(&[2.0, 2.5, 3.4, 4.5], -1.0),
            vec![0.0, 0.0, 0.0, 0.1]
        );
        // -inf is a record once; nothing lies below it.
        assert_eq!(
            since_best(&[f64::NEG_INFINITY, -1e308], 0.0),
            vec![0.0, 0.1]
        );
    }

    #[test]
    fn rotate_turns_left_by_the_angle() {
        let [x, y] = rotate(&[1.0, 0.0], std::f64::consts::FRAC_PI_2);
        assert!(x.abs() < 1e-15 && y == 1.0);
        assert_eq!(rotate(&[3.0, -2.0], 0.0), [3.0, -2.0]);
        let [x, y] = rotate(&[3.0, 4.0], 1.2);
        assert!((x.hypot(y) - 5.0).abs() < 1e-12);
        assert!(rotate(&[1.0, 0.0], f64::NAN).iter().all(|v| v.is_nan()));
        assert!(rotate(&[1.0, 0.0], f64::INFINITY)
            .iter()
            .all(|v| v.is_nan()));
    }
}
