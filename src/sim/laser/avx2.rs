//! The laser's hot loops written with AVX2 intrinsics, four lanes of f64: the per-primitive
//! fill (which, where no minimum search follows, also sweeps the discs) here, and the per-chunk
//! sweep (`avx2/sweep.rs`). Each mirrors its portable twin (`prims.rs`, `setup.rs`, `sweep.rs`)
//! operation for operation (the same IEEE operations on the same operands in the same order;
//! min, max, floor and ceil are exact, so only their semantics must match), so both give the
//! same bits. Only called after AVX2 was detected at run time.

mod sweep;

pub(super) use sweep::sweep_all;

use super::cache::{Bounds, DiscGroup, GeomCache, Sector, SegGroup};
use super::maths::{Frame, BUCKET_SCALE, INV_STEP, NBUCKETS};
use super::prims::{Group, Prims, NO_SPANS};
use super::prims::{ANGLE_MARGIN, BLIND_MARGIN, BLIND_SLOPE, DIST_SLACK, WELL_CONDITIONED};
use super::queue::{Kind, Queue};
use super::setup::Setup;
use super::sweep::Beams;
use super::{HALF_FOV, LANES};
use crate::inputs::{LASER_RANGE, SCAN_BEAMS};
use std::arch::x86_64::*;
use std::f64::consts::PI;
use sweep::{in_front, sweep_disc, Disc};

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

/// The indices of the groups of the bounds entries `entries` (of `b`, `n` groups in all) that
/// may be seen, into `live`, in increasing order; branch-free, as whether a group is seen
/// follows the pose. Only the seen groups are set up and queued, so nothing reads the others.
#[inline]
#[target_feature(enable = "avx2")]
fn cull(
    n: usize,
    b: &[Bounds],
    entries: &[u32],
    f: &Frame,
    s: &Sector,
    on: bool,
    live: &mut Vec<u32>,
) {
    live.clear();
    live.resize(LANES * entries.len(), 0);
    let mut at = 0;
    for &e in entries {
        let e = e as usize;
        let m = if on { live4(&b[e], f, s) } else { 0xf };
        for j in 0..(n - LANES * e).min(LANES) {
            live[at] = (LANES * e + j) as u32;
            at += (m >> j & 1) as usize;
        }
    }
    live.truncate(at);
}

/// The angles of a segment group's start and end points (`gr.point` and `gr.tmp[2..4]`),
/// into `l` and `h`. A point's angle is the same bits wherever it is computed, so a closed
/// group's end points take their start points' angles, permuted.
#[inline]
#[target_feature(enable = "avx2")]
fn seg_angles(gr: &mut Group, sgc: &SegGroup) {
    let l = atan2(ld(&gr.point[1]), ld(&gr.point[0]));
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
    let sc = mul(ld(&gr.cpe), ld(&sgc.side));
    let well = gt(ld(&gr.well), zero());
    let outside = _mm256_movemask_pd(and(well, lt(sc, zero()))) != 0;
    let all = _mm256_castsi256_pd(_mm256_set1_epi64x(-i64::from(outside)));
    and(and(well, gt(sc, zero())), all)
}

/// `Prims::fill`: every group of four that passes the bounds test (a last partial group repeats
/// its last primitive in the spare lanes, which nothing reads). Three passes over the segment
/// groups and three over the disc groups, with short dependency chains each, so the processor
/// overlaps groups (one pass doing everything is too long for its reorder window).
#[target_feature(enable = "avx2")]
pub(super) fn fill(p: &mut Prims, q: &mut Queue, c: &GeomCache, s: Setup, beams: &Beams) -> bool {
    let (from, to) = (k(s.from), k(s.to));
    let f = &s.frame;
    let sg = p.disc_start / LANES;
    let dg = (p.disc_start + p.n_discs).div_ceil(LANES);
    let (sgroups, dgroups) = p.groups[..dg].split_at_mut(sg);
    let (slive, dlive) = (&mut p.live_segs, &mut p.live_discs);
    let (se, de) = (&p.seg_entries, &p.disc_entries);
    cull(sg, &c.seg_bounds, se, f, &s.sector, s.cull, slive);
    cull(dg - sg, &c.disc_bounds, de, f, &s.sector, s.cull, dlive);
    for &gi in slive.iter() {
        seg_distances(&mut sgroups[gi as usize], &c.seg_groups[gi as usize], f);
    }
    for &gi in slive.iter() {
        seg_angles(&mut sgroups[gi as usize], &c.seg_groups[gi as usize]);
    }
    for &gi in slive.iter() {
        let (gi, gr) = (gi as usize, &mut sgroups[gi as usize]);
        seg_spans(gr, &c.seg_groups[gi], from, to);
        let lanes = (p.n_segs - LANES * gi).min(LANES);
        q.push_group(gr, LANES * gi, lanes, Kind::Segments);
    }
    let mut inside = zero();
    for &gi in dlive.iter() {
        let (gr, dgc) = (&mut dgroups[gi as usize], &c.disc_groups[gi as usize]);
        inside = _mm256_or_pd(inside, disc_distances(gr, dgc, f));
    }
    for &gi in dlive.iter() {
        let gr = &mut dgroups[gi as usize];
        if !dead(gr) {
            disc_angles(gr);
        }
    }
    // Inside a disc nothing is swept (every cast beam reads 0), and a disc holding the sensor
    // would give negative ranges.
    let mut direct = s.direct.filter(|_| _mm256_movemask_pd(inside) == 0);
    for &gi in dlive.iter() {
        let (gi, gr) = (gi as usize, &mut dgroups[gi as usize]);
        if dead(gr) {
            gr.span = NO_SPANS;
            continue;
        }
        disc_spans(gr, from, to);
        let i = LANES * gi;
        let lanes = (p.n_discs - i).min(LANES);
        match &mut direct {
            Some(d) => sweep_discs(gr, lanes, d.out, beams),
            None => q.push_group(gr, p.disc_start + i, lanes, Kind::Discs),
        }
    }
    _mm256_movemask_pd(inside) != 0
}

/// The segment fill's first pass over group `gr` (`sgc` seen from `f`): the shape in the sensor
/// frame, the nearest point, the lower bound and the conditioning; the end points and the
/// unconditioned bound go to `tmp` for the next passes.
#[inline]
#[target_feature(enable = "avx2")]
fn seg_distances(gr: &mut Group, sgc: &SegGroup, f: &Frame) {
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
    st(&mut gr.point[0], p0);
    st(&mut gr.point[1], p1);
    st(&mut gr.edge[0], e0);
    st(&mut gr.edge[1], e1);
    st(&mut gr.cpe, cpe);
    st(&mut gr.foot[0], f0);
    st(&mut gr.foot[1], f1);
    st(&mut gr.lb, sel(ok, lbr, zero()));
    st(&mut gr.well, sel(ok, k(1.0), zero()));
    for (a, v) in gr.tmp.iter_mut().zip([lbr, near, q0, q1]) {
        st(a, v);
    }
}

/// The segment fill's last pass over group `gr`: the angular interval from the end points'
/// angles, then the spans (empty for a back face) and the bucket.
#[inline]
#[target_feature(enable = "avx2")]
fn seg_spans(gr: &mut Group, sgc: &SegGroup, from: V, to: V) {
    let back = back_faces(gr, sgc);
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
}

/// The disc fill's first pass over group `gr` (`dgc` seen from `f`): the centre in the sensor
/// frame, `cc`, the conditioning and whether the disc is in range and not behind (in `tmp`,
/// with the radius and `|w|²`). Returns the lanes whose disc holds the sensor.
#[inline]
#[target_feature(enable = "avx2")]
fn disc_distances(gr: &mut Group, dgc: &DiscGroup, f: &Frame) -> V {
    let r = ld(&dgc.r);
    let (w0, w1) = local(f, ld(&dgc.c[0]), ld(&dgc.c[1]));
    let dd = add(mul(w0, w0), mul(w1, w1));
    let cc = sub(dd, mul(r, r));
    let ok = le(dd, mul(k(WELL_CONDITIONED), cc));
    let lim = add(k(LASER_RANGE), r);
    let behind = sub(mul(k(-BLIND_SLOPE), w0), mul(k(0.5), abs(w1)));
    let live = _mm256_andnot_pd(ge(behind, add(r, k(BLIND_MARGIN))), lt(dd, mul(lim, lim)));
    st(&mut gr.point[0], w0);
    st(&mut gr.point[1], w1);
    st(&mut gr.cc, cc);
    st(&mut gr.well, sel(ok, k(1.0), zero()));
    st(&mut gr.tmp[0], live);
    st(&mut gr.tmp[1], r);
    st(&mut gr.tmp[3], dd);
    le(cc, zero())
}

/// Whether every disc of group `gr` is out of range or behind (after `disc_distances`): then it
/// needs no interval (nor the root and quotient of `disc_angles`, the fill's slowest
/// operations).
#[inline]
#[target_feature(enable = "avx2")]
fn dead(gr: &Group) -> bool {
    _mm256_movemask_pd(ld(&gr.tmp[0])) == 0
}

/// The disc fill's second pass over group `gr`: the lower bound, `r/d` and the centre's angle
/// (the last two in `tmp`).
#[inline]
#[target_feature(enable = "avx2")]
fn disc_angles(gr: &mut Group) {
    let (r, dd) = (ld(&gr.tmp[1]), ld(&gr.tmp[3]));
    let d = _mm256_sqrt_pd(dd);
    let lbr = mul(sub(d, r), k(1.0 - DIST_SLACK));
    st(&mut gr.lb, sel(gt(ld(&gr.well), zero()), lbr, zero()));
    st(&mut gr.tmp[1], div(r, d));
    st(&mut gr.tmp[2], atan2(ld(&gr.point[1]), ld(&gr.point[0])));
}

/// The disc fill's last pass over group `gr`: the angular interval from the half-width, then
/// the spans and the bucket.
#[inline]
#[target_feature(enable = "avx2")]
fn disc_spans(gr: &mut Group, from: V, to: V) {
    let (live, x, ac) = (ld(&gr.tmp[0]), ld(&gr.tmp[1]), ld(&gr.tmp[2]));
    let poly = mul(x, add(k(1.0), mul(mul(k(0.19), x), x)));
    let half = add(sel(le(x, k(0.5)), poly, k(PI / 2.0)), k(ANGLE_MARGIN));
    let (l, h) = (sub(ac, half), add(ac, half));
    st(&mut gr.l, l);
    st(&mut gr.h, h);
    store_spans(gr, l, h, live, ld(&gr.lb), from, to);
}

/// The direct sweep of the first `lanes` discs of group `gr` (after `disc_spans`) into `out`,
/// without a sign test for those [`in_front`] of the sensor.
#[inline]
#[target_feature(enable = "avx2")]
fn sweep_discs(gr: &Group, lanes: usize, out: &mut [[f64; LANES]], beams: &Beams) {
    let ahead = in_front(ld(&gr.tmp[1]), ld(&gr.tmp[3]));
    for j in 0..lanes {
        let disc = Disc {
            w: [k(gr.point[0][j]), k(gr.point[1][j])],
            cc: k(gr.cc[j]),
        };
        let ahead = ahead >> j & 1 != 0;
        for part in [0, 2] {
            let (lo, hi) = (gr.span[part][j], gr.span[part + 1][j]);
            if lo <= hi {
                let chunks = lo as usize / LANES..hi as usize / LANES + 1;
                if ahead {
                    sweep_disc::<false, false>(&disc, zero(), chunks, out, beams);
                } else {
                    sweep_disc::<false, true>(&disc, zero(), chunks, out, beams);
                }
            }
        }
    }
}
