//! The laser's scalar maths: the two range formulas every scan agrees on, the sensor frame, and
//! branch-free helpers (atan2, floor, spans of beams) cheap enough for the set-up of every
//! primitive. The AVX2 code (`avx2.rs`) mirrors each of them operation for operation.

use super::{BEAM_STEP, HALF_FOV, LANES};
use crate::inputs::{LASER_RANGE, SCAN_BEAMS};
use crate::sim::geom::P2;
use std::f64::consts::PI;

/// Beams per radian, the other way round from [`BEAM_STEP`].
pub(super) const INV_STEP: f64 = 1.0 / BEAM_STEP;
/// Distance buckets for the near-to-far visiting order (order only affects speed, not results).
pub(super) const NBUCKETS: usize = 32;
pub(super) const BUCKET_SCALE: f64 = NBUCKETS as f64 / LASER_RANGE;

/// Fast atan2 with absolute error below 1e-5 rad (only used to find beam intervals, which are
/// widened by more than the error, so ranges stay exact). Branch-free: the octant choices are
/// data-dependent and would be mispredicted about half the time.
#[inline(always)]
pub(super) fn fast_atan2(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    let mx = fmax(ax, ay);
    let mn = fmin(ax, ay);
    // mx == 0 gives 0/tiny = 0.
    let a = mn / fmax(mx, f64::MIN_POSITIVE);
    let s = a * a;
    let r = ((((-0.011_721_20 * s + 0.052_653_32) * s - 0.116_432_87) * s + 0.193_543_46) * s
        - 0.332_623_47)
        * s
        * a
        + 0.999_977_26 * a;
    let r = select(ay > ax, PI / 2.0 - r, r);
    let r = select(x < 0.0, PI - r, r);
    select(y < 0.0, -r, r)
}

/// `if c { a } else { b }` for cheap operands, written so it compiles to a blend, not a branch.
#[inline(always)]
pub(super) fn select(c: bool, a: f64, b: f64) -> f64 {
    let m = (c as u64).wrapping_neg();
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// `max` / `min` as plain compares (`a > b ? a : b`, as `maxpd` computes it): single
/// instructions, and the same semantics in the AVX2 code.
#[inline(always)]
pub(super) fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}
#[inline(always)]
pub(super) fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// Adding and subtracting 2⁵² rounds a value in [0, 2⁵¹) to an integer (to nearest).
const ROUND: f64 = 4_503_599_627_370_496.0;

/// `x.floor()` for 0 ≤ x < 2⁵¹, in plain arithmetic (`floor` is a libm call on the baseline
/// x86-64 target).
#[inline(always)]
fn floor_pos(x: f64) -> f64 {
    let r = (x + ROUND) - ROUND;
    r - select(r > x, 1.0, 0.0)
}

/// `x.ceil()` for 0 ≤ x < 2⁵¹, like [`floor_pos`].
#[inline(always)]
fn ceil_pos(x: f64) -> f64 {
    let r = (x + ROUND) - ROUND;
    r + select(r < x, 1.0, 0.0)
}

/// `x.floor()` for |x| < 2⁵², without a libm call.
#[inline]
pub(super) fn floor_f(x: f64) -> f64 {
    let i = x as i64 as f64;
    i - (i > x) as i64 as f64
}

/// Beam index span `(lo, hi)` whose angles lie in `[l, h]` (any reals), as integer-valued
/// floats; empty when `lo > hi`.
#[inline(always)]
pub(super) fn beam_span(l: f64, h: f64) -> (f64, f64) {
    let last = (SCAN_BEAMS - 1) as f64;
    let x = fmin(fmax((HALF_FOV - h) * INV_STEP, 0.0), last + 1.0);
    let y = fmax(fmin((HALF_FOV - l) * INV_STEP, last), -1.0);
    (ceil_pos(x), floor_pos(y + 1.0) - 1.0)
}

/// The two beam spans of the unwrapped interval `[l, h]` within `[from, to]`: as is, and shifted
/// by a turn (an interval across the rear ±π shows on both flanks; otherwise the shifted one is
/// empty). Both empty unless `live`.
#[inline(always)]
pub(super) fn spans(l: f64, h: f64, live: bool, from: f64, to: f64) -> [i32; 4] {
    let s = select(h > PI, -2.0 * PI, 2.0 * PI);
    let (lo0, hi0) = beam_span(l, h);
    let (lo1, hi1) = beam_span(l + s, h + s);
    let to = select(live, to, -1.0);
    [
        fmax(lo0, from) as i32,
        fmin(hi0, to) as i32,
        fmax(lo1, from) as i32,
        fmin(hi1, to) as i32,
    ]
}

/// Distance bucket of a lower bound (its visiting order).
#[inline(always)]
pub(super) fn bucket(lb: f64) -> i32 {
    fmin(lb * BUCKET_SCALE, (NBUCKETS - 1) as f64) as i32
}

/// Range along unit direction `d` to segment `(p, e, cpe)` in the sensor frame, or +∞ on a miss:
/// `t = cpe/den`, `u = (p × d)/den` by one reciprocal, a hit when `t ≥ 0` and `0 ≤ u ≤ 1`
/// (`den = 0` gives ±∞ or NaN, which fail); `+ 0.0` turns a −0 into +0, so ties never depend on
/// the order of a `min`. Branch-free, so sweeps vectorise.
// `&` of the comparisons, not `contains`: no branch in the hot loop.
#[allow(clippy::manual_range_contains)]
#[inline(always)]
pub(super) fn seg_t(p: P2, e: P2, cpe: f64, dx: f64, dy: f64) -> f64 {
    let den = dx * e[1] - dy * e[0];
    let nu = p[0] * dy - p[1] * dx;
    let inv = 1.0 / den;
    let t = cpe * inv + 0.0;
    let u = nu * inv;
    select((t >= 0.0) & (u >= 0.0) & (u <= 1.0), t, f64::INFINITY)
}

/// Range along unit direction `d` to disc `(w, cc)` (sensor outside), or +∞ on a miss: the
/// smaller root `t = b − √disc`. Its cancellation costs at most a few ulp of `b` (about 1e-15 m),
/// far below the tolerance, and no division (the slowest operation here); a well-conditioned
/// disc (see `fill_disc`) is at least 5e-6·|w| away, so the distance bound still holds after it.
/// A hit is `t ≥ 0`, the same as `b > 0 and disc ≥ 0`: with the sensor outside (`cc > 0`),
/// `disc < b²` gives `√disc ≤ |b|` after rounding too (short of underflow, which takes a sensor
/// within 1e-150 m of the disc), so `t ≥ 0` exactly when `b > 0`, while
/// `disc < 0` (and `b = 0`, whose `disc` is `−cc`) gives a NaN `t`. (The AVX2 sweep tests the
/// sign bit, which the NaN of a negative root has set; a NaN from a NaN input may pass there,
/// and then loses the `min` to the range already held, as +∞ does.)
#[inline(always)]
pub(super) fn circ_t(w: P2, cc: f64, dx: f64, dy: f64) -> f64 {
    let b = w[0] * dx + w[1] * dy;
    let t = b - (b * b - cc).sqrt();
    select(t >= 0.0, t, f64::INFINITY)
}

/// The minimum of a scan's ranges (5.6 if it has none), sixteen lanes at a time, so no compare
/// waits on the one before (and, ranges holding no NaN and no −0, in any order the same bits).
#[inline(always)]
pub(super) fn min_of(out: &[f64]) -> f64 {
    let mut acc = [LASER_RANGE; 4 * LANES];
    let (blocks, rest) = out.as_chunks::<{ 4 * LANES }>();
    for b in blocks {
        for (a, &r) in acc.iter_mut().zip(b) {
            *a = fmin(r, *a);
        }
    }
    for (a, &r) in acc.iter_mut().zip(rest) {
        *a = fmin(r, *a);
    }
    acc.iter().fold(LASER_RANGE, |m, &a| fmin(a, m))
}

/// The world → sensor frame transform.
#[derive(Clone, Copy)]
pub(super) struct Frame {
    pub o: P2,
    pub cs: f64,
    pub sn: f64,
}

impl Frame {
    #[inline(always)]
    pub fn new(o: P2, heading: f64) -> Self {
        let (sn, cs) = heading.sin_cos();
        Frame { o, cs, sn }
    }
    #[inline(always)]
    pub fn local(&self, p: P2) -> P2 {
        let dx = p[0] - self.o[0];
        let dy = p[1] - self.o[1];
        [self.cs * dx + self.sn * dy, -self.sn * dx + self.cs * dy]
    }
}
