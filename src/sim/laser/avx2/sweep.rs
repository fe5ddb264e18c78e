//! The AVX2 sweeps: a queued span cast chunk by chunk, the hit tests left out where they
//! provably pass, and a disc's chunks (which the fill also casts directly). Each mirrors
//! `sweep.rs`'s portable sweep.

use super::super::prims::Prims;
use super::super::queue::{Item, Queue};
use super::super::sweep::Beams;
use super::super::LANES;
use super::{add, and, div, ge, gt, k, ld, le, min, mul, st, sub, zero, V};
use std::arch::x86_64::*;
use std::ops::Range;

/// The sweep of every queued span (`sweep::sweep_all` in the AVX2 build).
#[target_feature(enable = "avx2")]
pub(in super::super) fn sweep_all(p: &Prims, q: &Queue, out: &mut [[f64; LANES]], b: &Beams) {
    for it in q.order() {
        sweep(p, it, out, b);
    }
}

/// `Prims::sweep` of item `it`: its primitive over its beams `lo..=hi` (whole chunks), but a
/// chunk is passed over when none of its beams holds more than `lb` (then no range of this primitive can be
/// below them) by testing the beams themselves, which keeps no per-chunk maximum to update.
/// (Only the minimum search's scans queue discs: there most chunks of a span are not cast, and
/// the test passes over them.)
///
/// A well-conditioned segment's chunks between the span's first and last are cast without
/// `seg_t`'s tests, which all pass there. Every beam of such a chunk is a beam or more inside
/// the span `lo..=hi`, which holds the beams whose angles lie in `[l, h]`: the angles of the
/// segment's end points, widened by `ANGLE_MARGIN` (more than `fast_atan2`'s error). So the beam
/// is at least a beam step less 2·`ANGLE_MARGIN` (6e-3 rad) inside the angle the segment
/// subtends, and crosses it between its ends, in front: the exact `u` is at least
/// `|p|·sin(6e-3)/|e|` from 0, and as far (with `|q|`) from 1. Well conditioned
/// (`2·(|p|² + |e|²) ≤ 1e5·|p × e|`, so `p × e` is exact in sign), the beam meets the segment
/// at an angle whose sine is at least 4e-5: `d × e` and `p × d` carry relative errors of a few
/// ulp over that, about 1e-11, so the computed `u` is inside `[0, 1]` and `t = (p × e)/(d × e)`
/// positive, by margins of millions of ulp.
#[inline]
#[target_feature(enable = "avx2")]
fn sweep(p: &Prims, it: &Item, out: &mut [[f64; LANES]], b: &Beams) {
    let (i, lb, lo, hi) = (it.idx as usize, it.lb, it.lo as usize, it.hi as usize);
    let (c0, c1) = (lo / LANES, hi / LANES);
    let (gr, j) = p.at(i);
    let lbv = k(lb);
    let w = [k(gr.point[0][j]), k(gr.point[1][j])];
    if i >= p.disc_start {
        let disc = Disc { w, cc: k(gr.cc[j]) };
        sweep_disc::<true, true>(&disc, lbv, c0..c1 + 1, out, b);
        return;
    }
    let seg = Seg {
        w,
        e: [k(gr.edge[0][j]), k(gr.edge[1][j])],
        cpe: k(gr.cpe[j]),
    };
    let inner = if gr.well[j] > 0.0 && c1 > c0 + 1 {
        c0 + 1..c1
    } else {
        c1 + 1..c1 + 1
    };
    for (oc, x, y) in chunks(out, b, c0..inner.start) {
        seg_chunk::<true>(&seg, lbv, oc, x, y);
    }
    for (oc, x, y) in chunks(out, b, inner.clone()) {
        seg_chunk::<false>(&seg, lbv, oc, x, y);
    }
    for (oc, x, y) in chunks(out, b, inner.end..c1 + 1) {
        seg_chunk::<true>(&seg, lbv, oc, x, y);
    }
}

/// A segment in the sensor frame, broadcast: `p`, `e` and `p × e` (`Group::point`, `edge`,
/// `cpe`).
struct Seg {
    w: [V; 2],
    e: [V; 2],
    cpe: V,
}

/// One chunk of a segment's sweep: `seg_t` against the chunk's beams, lane-wise, unless none of
/// them holds more than `lbv`; without `TESTS` (only where `sweep` shows every test passes),
/// the hit tests are left out.
#[inline]
#[target_feature(enable = "avx2")]
fn seg_chunk<const TESTS: bool>(
    s: &Seg,
    lbv: V,
    oc: &mut [f64; LANES],
    x: &[f64; LANES],
    y: &[f64; LANES],
) {
    let o = ld(oc);
    if _mm256_movemask_pd(gt(o, lbv)) == 0 {
        return;
    }
    let (x, y) = (ld(x), ld(y));
    let ([w0, w1], [e0, e1]) = (s.w, s.e);
    let den = sub(mul(x, e1), mul(y, e0));
    let inv = div(k(1.0), den);
    if !TESTS {
        // Every test passes and `t > 0`, so this is `seg_t`'s `t`, `+ 0` and all.
        st(oc, min(mul(s.cpe, inv), o));
        return;
    }
    let nu = sub(mul(w0, y), mul(w1, x));
    let t = add(mul(s.cpe, inv), zero());
    let u = mul(nu, inv);
    // `seg_t`'s test by sign bits: `t ≥ 0`, `u ≥ 0` and `u ≤ 1` are `t`, `u + 0` and `1 − u`
    // having theirs clear (`+ 0` turns a −0 into +0, `1 − u` is never −0). A NaN may pass, and
    // then loses the `min` to the range held, as +∞ does.
    let miss = _mm256_or_pd(t, _mm256_or_pd(add(u, zero()), sub(k(1.0), u)));
    let t = _mm256_blendv_pd(t, k(f64::INFINITY), miss);
    // `vminpd` is `t < o ? t : o`, and opaque enough that the store is not turned into a
    // masked one (slow on some CPUs).
    st(oc, min(t, o));
}

/// Chunks `r` of `out` with their beams' directions (as slices zipped: one bounds check a
/// range, none a chunk).
#[inline(always)]
fn chunks<'a>(
    out: &'a mut [[f64; LANES]],
    b: &'a Beams,
    r: Range<usize>,
) -> impl Iterator<Item = (&'a mut [f64; LANES], &'a [f64; LANES], &'a [f64; LANES])> {
    out[r.clone()]
        .iter_mut()
        .zip(&b.dx[r.clone()])
        .zip(&b.dy[r])
        .map(|((o, x), y)| (o, x, y))
}

/// Bit `j` set where every beam disc `j`'s sweep casts (whole chunks) meets it ahead of the
/// sensor, from `x = r/d` and `dd = d²` (the fill's): then each such beam's `b = w·dir` is
/// positive, so `circ_t`'s `t = b − √(b² − cc)` is never negative (see `sweep_disc`).
///
/// With `x ≤ 0.5` the span's half-width is at most `0.5·(1 + 0.19·0.25) + ANGLE_MARGIN`, under
/// 0.525 rad; a chunk adds at most three beam steps beyond it and `fast_atan2` errs by under
/// 1e-5, so every beam cast is within 0.55 rad (32°) of the centre's true direction, where
/// `b ≥ 0.85·d`, far above its rounding. `dd ≥ 1e-100` keeps `b²` a normal number.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn in_front(x: V, dd: V) -> i32 {
    _mm256_movemask_pd(and(le(x, k(0.5)), ge(dd, k(1e-100))))
}

/// A disc in the sensor frame, broadcast: its centre `w` and `cc = |w|² − r²` (`Group::point`,
/// `cc`).
pub(super) struct Disc {
    pub w: [V; 2],
    pub cc: V,
}

/// The sweep of disc `d` (`circ_t`, lane-wise) over chunks `r` of `out`; with
/// `SKIP`, passing over chunks no beam of which holds more than `lbv`. Without it every chunk is
/// cast, which is faster where most are cast: a disc's span is a chunk or three, and whether a
/// chunk is already nearer is close to a coin toss, so the branch costs more than the root it
/// saves (casting a pair that cannot lower a range leaves it as it is: `min(t, o)` is `o`).
///
/// Without `SIGN`, a negative `t` is not masked: only for a disc [`in_front`] of the sensor
/// outside it (`cc > 0`), where no `t` is negative. There `b > 0` and `b²` is normal, so
/// `b² − cc` rounds to at most `fl(b²)`, whose root rounds to `b` exactly; so `√(b² − cc) ≤ b`
/// and `t ≥ +0`. A miss (`b² < cc`) gives a NaN root and `t`, and `vminpd` then keeps `o`,
/// as the masked `+∞` would.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn sweep_disc<const SKIP: bool, const SIGN: bool>(
    d: &Disc,
    lbv: V,
    r: Range<usize>,
    out: &mut [[f64; LANES]],
    b: &Beams,
) {
    let inf = k(f64::INFINITY);
    for (oc, x, y) in chunks(out, b, r) {
        let o = ld(oc);
        if SKIP && _mm256_movemask_pd(gt(o, lbv)) == 0 {
            continue;
        }
        let (x, y) = (ld(x), ld(y));
        let bb = add(mul(d.w[0], x), mul(d.w[1], y));
        let disc = sub(mul(bb, bb), d.cc);
        // `circ_t`: a negative `t` or a negative root's NaN has its sign bit set.
        let t = sub(bb, _mm256_sqrt_pd(disc));
        let t = if SIGN { _mm256_blendv_pd(t, inf, t) } else { t };
        st(oc, min(t, o));
    }
}
