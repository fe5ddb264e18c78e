//! The laser's hot loops written with AVX2 intrinsics, four lanes of f64: the per-primitive
//! fill (which, where no minimum search follows, also sweeps the discs) and the per-chunk sweep.
//! Each mirrors its portable twin in `laser.rs` operation for
//! operation (the same IEEE operations on the same operands in the same order; min, max, floor
//! and ceil are exact, so only their semantics must match), so both give the same bits. Only
//! called after AVX2 was detected at run time.

use super::cache::{Bounds, GeomCache, Sector, SegGroup};
use super::{
    Beams, Direct, Frame, Group, Prims, Queue, ANGLE_MARGIN, BLIND_MARGIN, BLIND_SLOPE,
    BUCKET_SCALE, DIST_SLACK, HALF_FOV, INV_STEP, LANES, LASER_RANGE, NBUCKETS, NO_SPANS,
    SCAN_BEAMS, WELL_CONDITIONED,
};
use std::arch::x86_64::*;
use std::f64::consts::PI;

type V = __m256d;

#[inline]
#[target_feature(enable = "avx2")]
fn ld(a: &[f64; LANES]) -> V {
    // SAFETY: `a` is a valid, readable [f64; 4]; the load is unaligned.
    unsafe { _mm256_loadu_pd(a.as_ptr()) }
}

#[inline]
#[target_feature(enable = "avx2")]
fn st(a: &mut [f64; LANES], v: V) {
    // SAFETY: `a` is a valid, writable [f64; 4]; the store is unaligned.
    unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) }
}

/// Stores the lanes of integer-valued `v` (|v| < 2³¹) as i32.
#[inline]
#[target_feature(enable = "avx2")]
fn sti(a: &mut [i32; LANES], v: V) {
    // SAFETY: `a` is a valid, writable [i32; 4] (16 bytes); the store is unaligned.
    unsafe { _mm_storeu_si128(a.as_mut_ptr().cast(), _mm256_cvttpd_epi32(v)) }
}

#[inline]
#[target_feature(enable = "avx2")]
fn k(x: f64) -> V {
    _mm256_set1_pd(x)
}

#[inline]
#[target_feature(enable = "avx2")]
fn zero() -> V {
    _mm256_setzero_pd()
}

/// `select(c, a, b)` lane-wise.
#[inline]
#[target_feature(enable = "avx2")]
fn sel(c: V, a: V, b: V) -> V {
    _mm256_blendv_pd(b, a, c)
}

#[inline]
#[target_feature(enable = "avx2")]
fn lt(a: V, b: V) -> V {
    _mm256_cmp_pd::<_CMP_LT_OQ>(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn le(a: V, b: V) -> V {
    _mm256_cmp_pd::<_CMP_LE_OQ>(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn gt(a: V, b: V) -> V {
    _mm256_cmp_pd::<_CMP_GT_OQ>(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn ge(a: V, b: V) -> V {
    _mm256_cmp_pd::<_CMP_GE_OQ>(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn and(a: V, b: V) -> V {
    _mm256_and_pd(a, b)
}

/// `fmax`: `a > b ? a : b`, as `vmaxpd` computes it.
#[inline]
#[target_feature(enable = "avx2")]
fn max(a: V, b: V) -> V {
    _mm256_max_pd(a, b)
}

/// `fmin`: `a < b ? a : b`, as `vminpd` computes it.
#[inline]
#[target_feature(enable = "avx2")]
fn min(a: V, b: V) -> V {
    _mm256_min_pd(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn add(a: V, b: V) -> V {
    _mm256_add_pd(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn sub(a: V, b: V) -> V {
    _mm256_sub_pd(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn mul(a: V, b: V) -> V {
    _mm256_mul_pd(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn div(a: V, b: V) -> V {
    _mm256_div_pd(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
fn abs(a: V) -> V {
    _mm256_andnot_pd(k(-0.0), a)
}

#[inline]
#[target_feature(enable = "avx2")]
fn neg(a: V) -> V {
    _mm256_xor_pd(k(-0.0), a)
}

/// `fast_atan2` lane-wise.
#[inline]
#[target_feature(enable = "avx2")]
fn atan2(y: V, x: V) -> V {
    let ax = abs(x);
    let ay = abs(y);
    let mx = max(ax, ay);
    let mn = min(ax, ay);
    let a = div(mn, max(mx, k(f64::MIN_POSITIVE)));
    let s = mul(a, a);
    let mut r = add(mul(k(-0.011_721_20), s), k(0.052_653_32));
    r = sub(mul(r, s), k(0.116_432_87));
    r = add(mul(r, s), k(0.193_543_46));
    r = sub(mul(r, s), k(0.332_623_47));
    r = add(mul(mul(r, s), a), mul(k(0.999_977_26), a));
    let r = sel(gt(ay, ax), sub(k(PI / 2.0), r), r);
    let r = sel(lt(x, zero()), sub(k(PI), r), r);
    sel(lt(y, zero()), neg(r), r)
}

/// `beam_span` lane-wise (`vroundpd` gives the same floor and ceil; the `+ 1`, `− 1` around the
/// floor are kept, as its rounding could matter).
#[inline]
#[target_feature(enable = "avx2")]
fn beam_span(l: V, h: V) -> (V, V) {
    let last = (SCAN_BEAMS - 1) as f64;
    let x = min(
        max(mul(sub(k(HALF_FOV), h), k(INV_STEP)), zero()),
        k(last + 1.0),
    );
    let y = max(min(mul(sub(k(HALF_FOV), l), k(INV_STEP)), k(last)), k(-1.0));
    (
        _mm256_round_pd::<{ _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC }>(x),
        sub(
            _mm256_round_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(add(y, k(1.0))),
            k(1.0),
        ),
    )
}

/// `spans` and `bucket` lane-wise, stored into `gr`. The shifted span is only computed when a
/// lane's interval crosses ±π; otherwise it is the empty `(from, −1)` that computing it gives.
#[inline]
#[target_feature(enable = "avx2")]
fn store_spans(gr: &mut Group, l: V, h: V, live: V, lb: V, from: V, to: V) {
    let to = sel(live, to, k(-1.0));
    let (lo0, hi0) = beam_span(l, h);
    sti(&mut gr.span[0], max(lo0, from));
    sti(&mut gr.span[1], min(hi0, to));
    let above = gt(h, k(PI));
    if _mm256_movemask_pd(_mm256_or_pd(above, lt(l, k(-PI)))) != 0 {
        let s = sel(above, k(-2.0 * PI), k(2.0 * PI));
        let (lo1, hi1) = beam_span(add(l, s), add(h, s));
        sti(&mut gr.span[2], max(lo1, from));
        sti(&mut gr.span[3], min(hi1, to));
    } else {
        sti(&mut gr.span[2], from);
        sti(&mut gr.span[3], min(k(-1.0), to));
    }
    sti(
        &mut gr.key,
        min(mul(lb, k(BUCKET_SCALE)), k((NBUCKETS - 1) as f64)),
    );
}

/// The sensor-frame transform of points `(x, y)`, lane-wise (`Frame::local`).
#[inline]
#[target_feature(enable = "avx2")]
fn local(f: &Frame, x: V, y: V) -> (V, V) {
    let dx = sub(x, k(f.o[0]));
    let dy = sub(y, k(f.o[1]));
    (
        add(mul(k(f.cs), dx), mul(k(f.sn), dy)),
        add(mul(neg(k(f.sn)), dx), mul(k(f.cs), dy)),
    )
}

/// `Sector::live` of four groups at once (the same operations lane-wise): bit `k` of the result
/// is set when group `k` of `b` may be seen.
#[inline]
#[target_feature(enable = "avx2")]
fn live4(b: &Bounds, f: &Frame, s: &Sector) -> i32 {
    let (w0, w1) = local(f, ld(&b.c[0]), ld(&b.c[1]));
    let d2 = add(mul(w0, w0), mul(w1, w1));
    let sl = sub(mul(k(s.l[0]), w1), mul(k(s.l[1]), w0));
    let sr = sub(mul(k(s.r[1]), w0), mul(k(s.r[0]), w1));
    let reach = ld(&b.reach);
    let (ol, or) = (ge(sl, reach), ge(sr, reach));
    let outside = if s.wide {
        and(ol, or)
    } else {
        _mm256_or_pd(ol, or)
    };
    !_mm256_movemask_pd(_mm256_or_pd(ge(d2, ld(&b.far2)), outside)) & 0xf
}

/// The indices of the groups of `groups` (bounds `b`) that may be seen, into `live`. Every
/// group gets empty spans, which is all that is read of the others (the fill overwrites the
/// spans of the seen ones); branch-free, as whether a group is seen follows the pose.
#[inline]
#[target_feature(enable = "avx2")]
fn cull(groups: &mut [Group], b: &[Bounds], f: &Frame, s: &Sector, on: bool, live: &mut Vec<u32>) {
    live.clear();
    live.resize(groups.len(), 0);
    let mut n = 0;
    for (e, gs) in groups.chunks_mut(LANES).enumerate() {
        let m = if on { live4(&b[e], f, s) } else { 0xf };
        for (j, gr) in gs.iter_mut().enumerate() {
            gr.span = NO_SPANS;
            live[n] = (LANES * e + j) as u32;
            n += (m >> j & 1) as usize;
        }
    }
    live.truncate(n);
}

/// The angles of a segment group's start and end points (`gr.g[0..2]` and `gr.tmp[2..4]`),
/// into `l` and `h`. A point's angle is the same bits wherever it is computed, so a closed
/// group's end points take their start points' angles, permuted.
#[inline]
#[target_feature(enable = "avx2")]
fn seg_angles(gr: &mut Group, sgc: &SegGroup) {
    let l = atan2(ld(&gr.g[1]), ld(&gr.g[0]));
    st(&mut gr.l, l);
    let h = if sgc.closed {
        // SAFETY: `perm` is a valid, readable [i32; 8] (32 bytes); the load is unaligned.
        let idx = unsafe { _mm256_loadu_si256(sgc.perm.as_ptr().cast()) };
        _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(l), idx))
    } else {
        atan2(ld(&gr.tmp[3]), ld(&gr.tmp[2]))
    };
    st(&mut gr.h, h);
}

/// `Prims::drop_back_faces`' lanes, as a mask: well-conditioned faces with the sensor on their
/// inner side, of a convex quadrilateral with a well-conditioned face that has it outside.
#[inline]
#[target_feature(enable = "avx2")]
fn back_faces(gr: &Group, sgc: &SegGroup) -> V {
    let sc = mul(ld(&gr.g[4]), ld(&sgc.side));
    let well = gt(ld(&gr.well), zero());
    let outside = _mm256_movemask_pd(and(well, lt(sc, zero()))) != 0;
    let all = _mm256_castsi256_pd(_mm256_set1_epi64x(-i64::from(outside)));
    and(and(well, gt(sc, zero())), all)
}

/// `Prims::fill`: every group of four that passes the bounds test (a last partial group repeats
/// its last primitive in the spare lanes, which nothing reads). Three passes with short
/// dependency chains each, so the processor overlaps groups (one pass doing everything is too
/// long for its reorder window).
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(super) fn fill(
    p: &mut Prims,
    q: &mut Queue,
    c: &GeomCache,
    f: &Frame,
    s: &Sector,
    on: bool,
    from: f64,
    to: f64,
    direct: Option<Direct>,
    beams: &Beams,
) -> bool {
    let (from, to) = (k(from), k(to));
    let (sg, dg) = (p.ds / LANES, (p.ds + p.nc).div_ceil(LANES));
    let (sgroups, dgroups) = p.groups[..dg].split_at_mut(sg);
    let [slive, dlive] = &mut p.live;
    cull(sgroups, &c.sb, f, s, on, slive);
    cull(dgroups, &c.db, f, s, on, dlive);
    for &gi in slive.iter() {
        let (gr, sgc) = (&mut sgroups[gi as usize], &c.sg[gi as usize]);
        let (p0, p1) = local(f, ld(&sgc.a[0]), ld(&sgc.a[1]));
        let (q0, q1) = local(f, ld(&sgc.b[0]), ld(&sgc.b[1]));
        let e0 = sub(q0, p0);
        let e1 = sub(q1, p1);
        let ee = add(mul(e0, e0), mul(e1, e1));
        let pe = add(mul(p0, e0), mul(p1, e1));
        let t = min(
            max(div(neg(pe), max(ee, k(f64::MIN_POSITIVE))), zero()),
            k(1.0),
        );
        let f0 = add(p0, mul(t, e0));
        let f1 = add(p1, mul(t, e1));
        let dmin = _mm256_sqrt_pd(add(mul(f0, f0), mul(f1, f1)));
        let cpe = sub(mul(p0, e1), mul(p1, e0));
        let pp = max(add(mul(p0, p0), mul(p1, p1)), add(mul(q0, q0), mul(q1, q1)));
        let near = le(dmin, k(1e-9));
        let cond = le(mul(k(2.0), add(pp, ee)), mul(k(WELL_CONDITIONED), abs(cpe)));
        let ok = _mm256_andnot_pd(near, cond);
        let lbr = mul(dmin, k(1.0 - DIST_SLACK));
        for (a, v) in gr.g.iter_mut().zip([p0, p1, e0, e1, cpe]) {
            st(a, v);
        }
        st(&mut gr.foot[0], f0);
        st(&mut gr.foot[1], f1);
        st(&mut gr.lb, sel(ok, lbr, zero()));
        st(&mut gr.well, sel(ok, k(1.0), zero()));
        for (a, v) in gr.tmp.iter_mut().zip([lbr, near, q0, q1]) {
            st(a, v);
        }
    }
    for &gi in slive.iter() {
        seg_angles(&mut sgroups[gi as usize], &c.sg[gi as usize]);
    }
    for &gi in slive.iter() {
        let (gi, gr) = (gi as usize, &mut sgroups[gi as usize]);
        let back = back_faces(gr, &c.sg[gi]);
        let (a0, a1) = (ld(&gr.l), ld(&gr.h));
        let (lbr, near) = (ld(&gr.tmp[0]), ld(&gr.tmp[1]));
        let d = sub(a1, a0);
        let wrapped = sel(le(d, k(-PI)), add(d, k(2.0 * PI)), d);
        let d = sel(gt(d, k(PI)), sub(d, k(2.0 * PI)), wrapped);
        let lo = add(a0, min(d, zero()));
        let l = sel(near, k(-PI), sub(lo, k(ANGLE_MARGIN)));
        let h = sel(near, k(PI), add(add(lo, abs(d)), k(ANGLE_MARGIN)));
        st(&mut gr.l, l);
        st(&mut gr.h, h);
        let live = _mm256_andnot_pd(back, lt(lbr, k(LASER_RANGE)));
        store_spans(gr, l, h, live, ld(&gr.lb), from, to);
        q.push_group(gr, LANES * gi, (p.ns - LANES * gi).min(LANES), 0);
    }
    let mut inside = zero();
    for &gi in dlive.iter() {
        let (gr, dgc) = (&mut dgroups[gi as usize], &c.dg[gi as usize]);
        let r = ld(&dgc.r);
        let (w0, w1) = local(f, ld(&dgc.c[0]), ld(&dgc.c[1]));
        let dd = add(mul(w0, w0), mul(w1, w1));
        let cc = sub(dd, mul(r, r));
        let ok = le(dd, mul(k(WELL_CONDITIONED), cc));
        let lim = add(k(LASER_RANGE), r);
        let behind = sub(mul(k(-BLIND_SLOPE), w0), mul(k(0.5), abs(w1)));
        let live = _mm256_andnot_pd(ge(behind, add(r, k(BLIND_MARGIN))), lt(dd, mul(lim, lim)));
        inside = _mm256_or_pd(inside, le(cc, zero()));
        st(&mut gr.g[0], w0);
        st(&mut gr.g[1], w1);
        st(&mut gr.g[2], cc);
        st(&mut gr.well, sel(ok, k(1.0), zero()));
        st(&mut gr.tmp[0], live);
        st(&mut gr.tmp[1], r);
        st(&mut gr.tmp[3], dd);
    }
    // Groups of discs all out of range or behind need no interval (nor the root and quotient
    // below, the fill's slowest operations).
    let dead = |gr: &Group| _mm256_movemask_pd(ld(&gr.tmp[0])) == 0;
    for &gi in dlive.iter() {
        let gr = &mut dgroups[gi as usize];
        if dead(gr) {
            continue;
        }
        let (r, dd) = (ld(&gr.tmp[1]), ld(&gr.tmp[3]));
        let d = _mm256_sqrt_pd(dd);
        let lbr = mul(sub(d, r), k(1.0 - DIST_SLACK));
        st(&mut gr.lb, sel(gt(ld(&gr.well), zero()), lbr, zero()));
        st(&mut gr.tmp[1], div(r, d));
        st(&mut gr.tmp[2], atan2(ld(&gr.g[1]), ld(&gr.g[0])));
    }
    // Inside a disc nothing is swept (every cast beam reads 0), and a disc holding the sensor
    // would give negative ranges.
    let mut direct = direct.filter(|_| _mm256_movemask_pd(inside) == 0);
    for &gi in dlive.iter() {
        let (gi, gr) = (gi as usize, &mut dgroups[gi as usize]);
        if dead(gr) {
            gr.span = NO_SPANS;
            continue;
        }
        let (live, x, ac) = (ld(&gr.tmp[0]), ld(&gr.tmp[1]), ld(&gr.tmp[2]));
        let poly = mul(x, add(k(1.0), mul(mul(k(0.19), x), x)));
        let half = add(sel(le(x, k(0.5)), poly, k(PI / 2.0)), k(ANGLE_MARGIN));
        let (l, h) = (sub(ac, half), add(ac, half));
        st(&mut gr.l, l);
        st(&mut gr.h, h);
        store_spans(gr, l, h, live, ld(&gr.lb), from, to);
        let i = LANES * gi;
        let lanes = (p.nc - i).min(LANES);
        let Some(d) = &mut direct else {
            q.push_group(gr, p.ds + i, lanes, 1);
            continue;
        };
        let ahead = in_front(x, ld(&gr.tmp[3]));
        for j in 0..lanes {
            let (w0, w1, cc) = (k(gr.g[0][j]), k(gr.g[1][j]), k(gr.g[2][j]));
            let ahead = ahead >> j & 1 != 0;
            for part in [0, 2] {
                let (lo, hi) = (gr.span[part][j], gr.span[part + 1][j]);
                if lo <= hi {
                    let (c0, c1) = (lo as usize / LANES, hi as usize / LANES);
                    if ahead {
                        sweep_disc::<false, false>(w0, w1, cc, zero(), c0, c1, d.out, beams);
                    } else {
                        sweep_disc::<false, true>(w0, w1, cc, zero(), c0, c1, d.out, beams);
                    }
                }
            }
        }
    }
    _mm256_movemask_pd(inside) != 0
}

/// The sweep of every queued span (`Laser::scan_impl`'s loop).
#[target_feature(enable = "avx2")]
pub(super) fn sweep_all(p: &Prims, q: &Queue, out: &mut [[f64; LANES]], b: &Beams) {
    for it in q.order() {
        sweep(
            p,
            it.idx as usize,
            it.lb,
            it.lo as usize,
            it.hi as usize,
            out,
            b,
        );
    }
}

/// `Prims::sweep` of primitive `i` over beams `lo..=hi` (whole chunks), but a chunk is passed
/// over when none of its beams holds more than `lb` (then no range of this primitive can be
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
fn sweep(p: &Prims, i: usize, lb: f64, lo: usize, hi: usize, out: &mut [[f64; LANES]], b: &Beams) {
    let (c0, c1) = (lo / LANES, hi / LANES);
    let (gr, j) = p.at(i);
    let g = &gr.g;
    let lbv = k(lb);
    let (w0, w1, g2) = (k(g[0][j]), k(g[1][j]), k(g[2][j]));
    if i >= p.ds {
        sweep_disc::<true, true>(w0, w1, g2, lbv, c0, c1, out, b);
        return;
    }
    let seg = Seg {
        w: [w0, w1],
        e: [g2, k(g[3][j])],
        cpe: k(g[4][j]),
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

/// A segment in the sensor frame, broadcast: `p`, `e` and `p × e` (`Group::g`).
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
    r: std::ops::Range<usize>,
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
fn in_front(x: V, dd: V) -> i32 {
    _mm256_movemask_pd(and(le(x, k(0.5)), ge(dd, k(1e-100))))
}

/// The sweep of disc `(w, cc)` (`circ_t`, lane-wise) over chunks `c0..=c1` of `out`; with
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
#[allow(clippy::too_many_arguments)]
fn sweep_disc<const SKIP: bool, const SIGN: bool>(
    w0: V,
    w1: V,
    cc: V,
    lbv: V,
    c0: usize,
    c1: usize,
    out: &mut [[f64; LANES]],
    b: &Beams,
) {
    let inf = k(f64::INFINITY);
    for (oc, x, y) in chunks(out, b, c0..c1 + 1) {
        let o = ld(oc);
        if SKIP && _mm256_movemask_pd(gt(o, lbv)) == 0 {
            continue;
        }
        let (x, y) = (ld(x), ld(y));
        let bb = add(mul(w0, x), mul(w1, y));
        let disc = sub(mul(bb, bb), cc);
        // `circ_t`: a negative `t` or a negative root's NaN has its sign bit set.
        let t = sub(bb, _mm256_sqrt_pd(disc));
        let t = if SIGN { _mm256_blendv_pd(t, inf, t) } else { t };
        st(oc, min(t, o));
    }
}
