//! The Hokuyo URG-04LX laser model: 680 beams over 240°, range 5.6 m, exact f64 ray casts by an
//! angular sweep (each primitive only meets the beams inside its angular interval, nearest
//! primitives first, beam chunks already nearer skipped; whole groups of primitives out of range
//! or outside the cast beams' sector skipped before any set-up, by bounds computed once per
//! geometry in `laser/cache.rs`; the AVX2 scans cast a disc's few chunks outright, so where no
//! minimum search follows they sweep discs as soon as they are set up, before any segment),
//! a box's faces turned away from the sensor dropped, the laser minimum alone (`scan_min`), and
//! the brute-force reference cast both are tested against.
//!
//! Exactness contract. Every (beam, primitive) pair has one fixed formula (`seg_t`, `circ_t`),
//! and a beam's range is the minimum of 5.6 and that formula over every primitive it hits (less
//! a box's back faces, below). All
//! culling is conservative: a pair is skipped only when its computed value provably cannot be
//! below what the beam already holds. So the result does not depend on the order primitives are
//! visited in, and `scan_min` (which visits far fewer pairs) returns bit for bit the minimum of
//! `scan`. On x86-64 CPUs with AVX2 the hot loops run as AVX2 code (`laser/avx2.rs`) doing the
//! same IEEE operations, so every CPU gets the same bits. Where a test provably passes for every
//! beam of a chunk, the AVX2 code may leave it out (a disc ahead of the sensor, whose ranges are
//! never negative; a well-conditioned segment's chunks inside its span, which every beam hits),
//! as the result is then the same bits.
//!
//! Back faces. A group of four segments that is a convex quadrilateral (a box; see
//! `laser/cache.rs`) loses the faces with the sensor on their inner side whenever another of its
//! faces has the sensor on its outer side, both well conditioned (so both signs are exact): the
//! sensor is then outside the box, and a beam reaching one of those faces crosses a near face
//! first, at the same range or nearer, in exact arithmetic. Every scan drops them alike (full,
//! masked, minimum, either build), so all still agree bit for bit. Only `scan_reference` casts
//! them; the two agree to 1e-9 m except on a beam that grazes a box's corner within rounding,
//! where hit or miss was always the rounding's choice (and now is the near faces' alone).

use super::geom::{Circle, Geometry, Segment, P2};
use crate::inputs::{LASER_RANGE, SCAN_BEAMS};
use std::f64::consts::PI;

#[cfg(target_arch = "x86_64")]
mod avx2;
mod cache;

use cache::{Bounds, GeomCache, Sector};

/// Field of view in radians (240°).
pub const FOV: f64 = 4.0 * PI / 3.0;
/// Angle of beam 0 (the leftmost), relative to the heading: +120°.
pub const HALF_FOV: f64 = FOV / 2.0;
/// Angular spacing of the beams: 240° / 679.
pub const BEAM_STEP: f64 = FOV / (SCAN_BEAMS as f64 - 1.0);
const INV_STEP: f64 = 1.0 / BEAM_STEP;
/// Beams are swept in aligned chunks of 4 (the vector width), each with the largest range it
/// holds, so a primitive skips chunks already nearer than it; primitives are processed in
/// groups of 4 (the same width), stored lane by lane.
const LANES: usize = 4;
const NCHUNKS: usize = SCAN_BEAMS / LANES;
const _: () = assert!(SCAN_BEAMS.is_multiple_of(LANES));
/// Upper bound of `fast_atan2`'s error, plus slack, used to widen angular intervals.
const ANGLE_MARGIN: f64 = 1e-4;
/// Relative slack between a primitive's computed distance and any range computed against it.
/// Rounding moves both by far less (see `WELL_CONDITIONED`), so `dmin·(1 − DIST_SLACK)` is a
/// lower bound of every computed range, and culling against it never drops a pair that matters.
const DIST_SLACK: f64 = 1e-9;
/// Largest condition number (relative rounding error of a range over the unit roundoff, up to a
/// small constant) for which `DIST_SLACK` holds with a wide margin: 1e5 · 16 ulp ≈ 2e-10. A
/// primitive worse than this (the sensor almost on a segment's line, or almost touching a disc)
/// gets no distance culling at all.
const WELL_CONDITIONED: f64 = 1e5;
/// A disc is behind the sensor, in the 120° no beam sees, when its centre `w` has
/// `−(√3/2)·w.x − |w.y|/2 ≥ r + BLIND_MARGIN` (its distance inside both edges of that wedge; the
/// margin is far above rounding, so no beam could hit it).
const BLIND_SLOPE: f64 = 0.866_025_403_784_438_6;
const BLIND_MARGIN: f64 = 1e-6;
/// Distance buckets for the near-to-far visiting order (order only affects speed, not results).
const NBUCKETS: usize = 32;
const BUCKET_SCALE: f64 = NBUCKETS as f64 / LASER_RANGE;

/// Angle of beam `i` relative to the robot's heading: `+120° − i·240°/679` (beam 0 leftmost,
/// beam 679 rightmost, beam 339.5 straight ahead).
#[inline]
pub fn beam_angle(i: usize) -> f64 {
    HALF_FOV - i as f64 * BEAM_STEP
}

/// Fast atan2 with absolute error below 1e-5 rad (only used to find beam intervals, which are
/// widened by more than the error, so ranges stay exact). Branch-free: the octant choices are
/// data-dependent and would be mispredicted about half the time.
#[inline(always)]
pub(crate) fn fast_atan2(y: f64, x: f64) -> f64 {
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
fn select(c: bool, a: f64, b: f64) -> f64 {
    let m = (c as u64).wrapping_neg();
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// `max` / `min` as plain compares (`a > b ? a : b`, as `maxpd` computes it): single
/// instructions, and the same semantics in the AVX2 code.
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

#[cfg(test)]
fn wrap(a: f64) -> f64 {
    let mut a = a;
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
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
fn floor_f(x: f64) -> f64 {
    let i = x as i64 as f64;
    i - (i > x) as i64 as f64
}

/// Beam index span `(lo, hi)` whose angles lie in `[l, h]` (any reals), as integer-valued
/// floats; empty when `lo > hi`.
#[inline(always)]
fn beam_span(l: f64, h: f64) -> (f64, f64) {
    let last = (SCAN_BEAMS - 1) as f64;
    let x = fmin(fmax((HALF_FOV - h) * INV_STEP, 0.0), last + 1.0);
    let y = fmax(fmin((HALF_FOV - l) * INV_STEP, last), -1.0);
    (ceil_pos(x), floor_pos(y + 1.0) - 1.0)
}

/// Beam index range `[lo, hi]` whose angles lie in `[l, h]` (any reals), if any.
#[cfg(test)]
fn beam_range(l: f64, h: f64) -> Option<(usize, usize)> {
    let (lo, hi) = beam_span(l, h);
    (lo <= hi).then_some((lo as usize, hi as usize))
}

/// The two beam spans of the unwrapped interval `[l, h]` within `[from, to]`: as is, and shifted
/// by a turn (an interval across the rear ±π shows on both flanks; otherwise the shifted one is
/// empty). Both empty unless `live`.
#[inline(always)]
fn spans(l: f64, h: f64, live: bool, from: f64, to: f64) -> [i32; 4] {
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
fn bucket(lb: f64) -> i32 {
    fmin(lb * BUCKET_SCALE, (NBUCKETS - 1) as f64) as i32
}

/// Range along unit direction `d` to segment `(p, e, cpe)` in the sensor frame, or +∞ on a miss:
/// `t = cpe/den`, `u = (p × d)/den` by one reciprocal, a hit when `t ≥ 0` and `0 ≤ u ≤ 1`
/// (`den = 0` gives ±∞ or NaN, which fail); `+ 0.0` turns a −0 into +0, so ties never depend on
/// the order of a `min`. Branch-free, so sweeps vectorise.
// `&` of the comparisons, not `contains`: no branch in the hot loop.
#[allow(clippy::manual_range_contains)]
#[inline(always)]
fn seg_t(p: P2, e: P2, cpe: f64, dx: f64, dy: f64) -> f64 {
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
fn circ_t(w: P2, cc: f64, dx: f64, dy: f64) -> f64 {
    let b = w[0] * dx + w[1] * dy;
    let t = b - (b * b - cc).sqrt();
    select(t >= 0.0, t, f64::INFINITY)
}

/// The world → sensor frame transform.
#[derive(Clone, Copy)]
struct Frame {
    o: P2,
    cs: f64,
    sn: f64,
}

impl Frame {
    #[inline(always)]
    fn new(o: P2, heading: f64) -> Self {
        let (sn, cs) = heading.sin_cos();
        Frame { o, cs, sn }
    }
    #[inline(always)]
    fn local(&self, p: P2) -> P2 {
        let dx = p[0] - self.o[0];
        let dy = p[1] - self.o[1];
        [self.cs * dx + self.sn * dy, -self.sn * dx + self.cs * dy]
    }
}

/// Four primitives seen from the sensor, one array per quantity (lane `j` is primitive
/// `4·group + j`), as the vectorised fill writes them.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
struct Group {
    /// Segment `p`, `e`, `cpe = p × e`; disc `w`, `cc = |w|² − r²` (and two unused).
    g: [[f64; LANES]; 5],
    /// A lower bound of every range computed against the primitive: its distance less the slack,
    /// or 0 where it is ill-conditioned.
    lb: [f64; LANES],
    /// 1 where well conditioned: `lb` is the distance less the slack, and `scan_min` may walk it.
    well: [f64; LANES],
    /// A segment's nearest point (a disc's is its centre, `g[0..2]`).
    foot: [[f64; LANES]; 2],
    /// Unwrapped angular interval, widened by the margin; holds the nearest point's angle.
    l: [f64; LANES],
    h: [f64; LANES],
    /// Scratch for the AVX2 fill's intermediate results.
    tmp: [[f64; LANES]; 4],
    /// The beam spans (`spans`: `lo, hi` twice), clipped to the beams cast; empty (`lo > hi`)
    /// when out of range or behind (and then, like every other field here, possibly different
    /// between the two builds: nothing reads them).
    span: [[i32; LANES]; 4],
    /// Distance bucket of `lb`.
    key: [i32; LANES],
}

/// The spans of a group no cast beam sees.
const NO_SPANS: [[i32; LANES]; 4] = [[0; LANES], [-1; LANES], [0; LANES], [-1; LANES]];

/// Primitives in the sensor frame: segments at indices `0..ns`, discs at `ds..ds + nc` (`ds` is
/// `ns` rounded up to a whole group, so no group mixes the two), in the order of the
/// [`GeomCache`] they were filled from.
#[derive(Debug, Clone, Default)]
struct Prims {
    ns: usize,
    ds: usize,
    nc: usize,
    groups: Vec<Group>,
    /// Scratch of the AVX2 fill: the segment and disc groups that passed the bounds test.
    live: [Vec<u32>; 2],
}

/// Whether group `k` (of `b`'s groups) may be seen from `f` by a beam of `s`; every group is
/// when not culling (`cull` is only false in the tests comparing culled and unculled scans).
#[inline(always)]
fn group_live(b: &[Bounds], k: usize, f: &Frame, s: &Sector, cull: bool) -> bool {
    !cull || s.live(&b[k / LANES], k % LANES, f)
}

impl Prims {
    /// Fills the groups for the geometry of `c` seen from `f`, spans clipped to `[from, to]`
    /// (the beams of `s`); a group whose bounds fail `s` (when `cull`) gets empty spans and
    /// nothing else. Returns whether the sensor is inside a disc. `avx` is true only in the
    /// AVX2 builds of the scans; there, given `direct`, the discs are swept into it (along
    /// `beams`) at once instead of queued (the portable build queues them all the same).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn fill(
        &mut self,
        q: &mut Queue,
        c: &GeomCache,
        f: &Frame,
        s: &Sector,
        cull: bool,
        from: f64,
        to: f64,
        avx: bool,
        direct: Option<Direct>,
        beams: &Beams,
    ) -> bool {
        self.ns = c.segments().len();
        self.nc = c.discs.len();
        self.ds = self.ns.next_multiple_of(LANES);
        let ng = (self.ds + self.nc).div_ceil(LANES);
        if self.groups.len() < ng {
            self.groups.resize(ng, Group::default());
        }
        q.reset(2 * (self.ds + self.nc) + 2 * LANES);
        #[cfg(target_arch = "x86_64")]
        if avx {
            // SAFETY: `avx` is only true in the AVX2 builds of the scans, which run only after
            // AVX2 was detected.
            return unsafe { avx2::fill(self, q, c, f, s, cull, from, to, direct, beams) };
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = avx;
        let _ = (direct, beams);
        let sg = self.ds / LANES;
        for gi in 0..sg {
            if !group_live(&c.sb, gi, f, s, cull) {
                self.groups[gi].span = NO_SPANS;
                continue;
            }
            for (i, seg) in c.segments().iter().enumerate().skip(LANES * gi).take(LANES) {
                self.fill_segment(i, f, seg, from, to);
            }
            self.drop_back_faces(gi, &c.sg[gi].side);
        }
        let mut inside = false;
        for gi in 0..ng - sg {
            if !group_live(&c.db, gi, f, s, cull) {
                self.groups[sg + gi].span = NO_SPANS;
                continue;
            }
            for (i, d) in c.discs.iter().enumerate().skip(LANES * gi).take(LANES) {
                inside |= self.fill_disc(self.ds + i, f, d, from, to);
            }
        }
        for (gi, gr) in self.groups[..ng].iter().enumerate() {
            let (kind, base, n) = if gi < sg {
                (0, 0, self.ns)
            } else {
                (1, self.ds, self.nc)
            };
            let start = LANES * gi - base;
            q.push_group(gr, LANES * gi, (n - start).min(LANES), kind);
        }
        inside
    }

    #[inline(always)]
    fn fill_segment(&mut self, i: usize, f: &Frame, s: &Segment, from: f64, to: f64) {
        let p = f.local(s.a);
        let q = f.local(s.b);
        let e = [q[0] - p[0], q[1] - p[1]];
        let ee = e[0] * e[0] + e[1] * e[1];
        let pe = p[0] * e[0] + p[1] * e[1];
        let t = fmin(fmax(-pe / fmax(ee, f64::MIN_POSITIVE), 0.0), 1.0);
        let foot = [p[0] + t * e[0], p[1] + t * e[1]];
        let dmin = (foot[0] * foot[0] + foot[1] * foot[1]).sqrt();
        let cpe = p[0] * e[1] - p[1] * e[0];
        // A range against the segment has relative rounding error of a few ulp times
        // (|p| + |e|)² / (d⊥·|e|) at worst (near-parallel beams), with d⊥ = |cpe| / |e| the
        // distance to its line and |p| the farther end point's; (a + b)² ≤ 2(a² + b²).
        let pp = fmax(p[0] * p[0] + p[1] * p[1], q[0] * q[0] + q[1] * q[1]);
        let near = dmin <= 1e-9;
        let ok = (2.0 * (pp + ee) <= WELL_CONDITIONED * cpe.abs()) & !near;
        let a0 = fast_atan2(p[1], p[0]);
        let a1 = fast_atan2(q[1], q[0]);
        let d = a1 - a0;
        let d = select(d > PI, d - 2.0 * PI, select(d <= -PI, d + 2.0 * PI, d));
        let lo = a0 + fmin(d, 0.0);
        // On (or within 1e-9 of) the segment every beam may hit it.
        let lo_a = select(near, -PI, lo - ANGLE_MARGIN);
        let hi_a = select(near, PI, lo + d.abs() + ANGLE_MARGIN);
        let lbr = dmin * (1.0 - DIST_SLACK);
        let lb = select(ok, lbr, 0.0);
        let (gr, j) = (&mut self.groups[i / LANES], i % LANES);
        for (a, v) in gr.g.iter_mut().zip([p[0], p[1], e[0], e[1], cpe]) {
            a[j] = v;
        }
        gr.foot[0][j] = foot[0];
        gr.foot[1][j] = foot[1];
        gr.lb[j] = lb;
        gr.well[j] = select(ok, 1.0, 0.0);
        gr.l[j] = lo_a;
        gr.h[j] = hi_a;
        for (a, v) in gr
            .span
            .iter_mut()
            .zip(spans(lo_a, hi_a, lbr < LASER_RANGE, from, to))
        {
            a[j] = v;
        }
        gr.key[j] = bucket(lb);
    }

    /// Empties the spans of group `gi`'s back faces, where `side` says it is a convex
    /// quadrilateral (see `back_faces`).
    #[inline(always)]
    fn drop_back_faces(&mut self, gi: usize, side: &[f64; LANES]) {
        let gr = &mut self.groups[gi];
        let sc: [f64; LANES] = std::array::from_fn(|j| gr.g[4][j] * side[j]);
        let well: [bool; LANES] = std::array::from_fn(|j| gr.well[j] > 0.0);
        let outside = (0..LANES).any(|j| well[j] & (sc[j] < 0.0));
        for j in 0..LANES {
            if outside & well[j] & (sc[j] > 0.0) {
                gr.span[1][j] = -1;
                gr.span[3][j] = -1;
            }
        }
    }

    /// Returns whether the sensor is inside the disc.
    #[inline(always)]
    fn fill_disc(&mut self, i: usize, f: &Frame, c: &Circle, from: f64, to: f64) -> bool {
        let r = c.r;
        let w = f.local(c.c);
        let dd = w[0] * w[0] + w[1] * w[1];
        let cc = dd - r * r;
        let d = dd.sqrt();
        // Relative rounding error of a range is a few ulp times |w|² / cc; and then
        // d − r = cc / (d + r) ≥ d / 2e5, far above `circ_t`'s cancellation.
        let ok = dd <= WELL_CONDITIONED * cc;
        // Half-width asin(r/d): asin x ≤ x·(1 + 0.19x²) for x ≤ 0.5 ((asin x / x − 1)/x² grows
        // with x, to 0.18879 at 0.5); π/2 beyond.
        let x = r / d;
        let half = select(x <= 0.5, x * (1.0 + 0.19 * x * x), PI / 2.0) + ANGLE_MARGIN;
        let ac = fast_atan2(w[1], w[0]);
        let lbr = (d - r) * (1.0 - DIST_SLACK);
        let lb = select(ok, lbr, 0.0);
        let behind = -BLIND_SLOPE * w[0] - 0.5 * w[1].abs();
        let lim = LASER_RANGE + r;
        // Not `behind < …`: a NaN `behind` keeps the disc live.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let live = (dd < lim * lim) & !(behind >= r + BLIND_MARGIN);
        let (l, h) = (ac - half, ac + half);
        let (gr, j) = (&mut self.groups[i / LANES], i % LANES);
        gr.g[0][j] = w[0];
        gr.g[1][j] = w[1];
        gr.g[2][j] = cc;
        gr.lb[j] = lb;
        gr.well[j] = select(ok, 1.0, 0.0);
        gr.l[j] = l;
        gr.h[j] = h;
        for (a, v) in gr.span.iter_mut().zip(spans(l, h, live, from, to)) {
            a[j] = v;
        }
        gr.key[j] = bucket(lb);
        cc <= 0.0
    }

    /// Indices of every primitive.
    #[cfg(test)]
    fn indices(&self) -> impl Iterator<Item = usize> {
        (0..self.ns).chain(self.ds..self.ds + self.nc)
    }

    #[inline(always)]
    fn at(&self, i: usize) -> (&Group, usize) {
        (&self.groups[i / LANES], i % LANES)
    }

    /// Range of primitive `i` on the beam with direction `(dx, dy)`.
    #[inline(always)]
    fn t(&self, i: usize, dx: f64, dy: f64) -> f64 {
        let (gr, j) = self.at(i);
        let g = &gr.g;
        if i < self.ds {
            seg_t([g[0][j], g[1][j]], [g[2][j], g[3][j]], g[4][j], dx, dy)
        } else {
            circ_t([g[0][j], g[1][j]], g[2][j], dx, dy)
        }
    }

    /// The angle of primitive `i`'s nearest point, in the same turn as its interval (it lies
    /// inside up to the atan2 error).
    #[inline(always)]
    fn foot_angle(&self, i: usize) -> f64 {
        let (gr, j) = self.at(i);
        let f = if i < self.ds {
            &gr.foot
        } else {
            &[gr.g[0], gr.g[1]]
        };
        let ft = fast_atan2(f[1][j], f[0][j]);
        if ft < gr.l[j] - PI {
            ft + 2.0 * PI
        } else if ft > gr.h[j] + PI {
            ft - 2.0 * PI
        } else {
            ft
        }
    }

    /// Lowers `out[k]` to primitive `i`'s range on beam `k` for every beam of chunks `c0..=c1`
    /// whose largest range is above `lb`, and updates those chunks' largest ranges. Beams of a
    /// chunk outside the primitive's span are cast too: any (beam, primitive) pair is a true
    /// range, so extra pairs change nothing.
    #[inline(always)]
    // Chunk `c` indexes several parallel arrays (out, ranges, beam directions).
    #[allow(clippy::needless_range_loop)]
    fn sweep(
        &self,
        i: usize,
        lb: f64,
        c0: usize,
        c1: usize,
        out: &mut [[f64; LANES]],
        b: &mut Beams,
    ) {
        let (gr, j) = self.at(i);
        let g = &gr.g;
        let (w, e, cpe) = ([g[0][j], g[1][j]], [g[2][j], g[3][j]], g[4][j]);
        let seg = i < self.ds;
        for c in c0..=c1 {
            if b.cmax[c] <= lb {
                continue;
            }
            let (o, x, y) = (&mut out[c], &b.dx[c], &b.dy[c]);
            let mut v = [0.0; LANES];
            for k in 0..LANES {
                let t = if seg {
                    seg_t(w, e, cpe, x[k], y[k])
                } else {
                    circ_t(w, e[0], x[k], y[k])
                };
                // `+ 0.0` (a no-op on these values) keeps the store unconditional: a masked
                // store is slow on some CPUs.
                v[k] = select(t < o[k], t, o[k]) + 0.0;
            }
            *o = v;
            b.cmax[c] = fmax(fmax(v[0], v[1]), fmax(v[2], v[3]));
        }
    }
}

/// Where the AVX2 fill sweeps the discs itself, as soon as their spans are known, instead of
/// queueing them: the ranges, in chunks. Only for scans that need no minimum search (which
/// walks the queue), and only worth it because the AVX2 sweep tests no chunk of a disc: then
/// the order discs are swept in changes no work, and sweeping them first only lets the
/// segments skip more.
struct Direct<'a> {
    out: &'a mut [[f64; LANES]],
}

/// One beam range of one primitive, queued for the sweep.
#[derive(Debug, Clone, Copy, Default)]
struct Item {
    lb: f64,
    idx: u32,
    lo: i32,
    hi: i32,
    /// `2·bucket + kind`: its place in the visiting order.
    slot: u32,
}

/// Visiting-order slots: a kind (segments, discs) in each distance bucket.
const NSLOTS: usize = 2 * NBUCKETS;

/// The spans to sweep: `items` as pushed, counted by slot (`count`), then put in slot order
/// by a counting sort (`sorted`, by `Queue::sort`): near buckets first, and within a bucket
/// segments then discs (so the kind of the next primitive is predictable); the order only
/// affects speed. The sweeps walk one flat array, with no list to chase and no empty bucket
/// to test.
#[derive(Debug, Clone)]
struct Queue {
    items: Vec<Item>,
    sorted: Vec<Item>,
    len: usize,
    count: [u32; NSLOTS],
}

impl Queue {
    fn new() -> Self {
        Queue {
            items: Vec::new(),
            sorted: Vec::new(),
            len: 0,
            count: [0; NSLOTS],
        }
    }

    #[inline(always)]
    fn reset(&mut self, cap: usize) {
        if self.items.len() < cap {
            self.items.resize(cap, Item::default());
            self.sorted.resize(cap, Item::default());
        }
        self.len = 0;
        self.count = [0; NSLOTS];
    }

    /// Queues the non-empty spans of the first `lanes` primitives of `gr` (index `base + j`,
    /// `kind` 0 for segments, 1 for discs).
    #[inline(always)]
    fn push_group(&mut self, gr: &Group, base: usize, lanes: usize, kind: usize) {
        for part in [0, 2] {
            let (lo, hi) = (&gr.span[part], &gr.span[part + 1]);
            if (0..lanes).all(|j| lo[j] > hi[j]) {
                continue;
            }
            // Branch-free within the group: every lane is written, only kept ones advance.
            for j in 0..lanes {
                let (k, slot) = (self.len, 2 * gr.key[j] as usize + kind);
                let keep = lo[j] <= hi[j];
                self.items[k] = Item {
                    lb: gr.lb[j],
                    idx: (base + j) as u32,
                    lo: lo[j],
                    hi: hi[j],
                    slot: slot as u32,
                };
                self.count[slot] += keep as u32;
                self.len += keep as usize;
            }
        }
    }

    /// Puts the queued items in slot order (stable).
    #[inline(always)]
    fn sort(&mut self) {
        let mut at = [0u32; NSLOTS];
        let mut n = 0;
        for (a, &c) in at.iter_mut().zip(&self.count) {
            *a = n;
            n += c;
        }
        for it in &self.items[..self.len] {
            let a = &mut at[it.slot as usize];
            self.sorted[*a as usize] = *it;
            *a += 1;
        }
    }

    /// The queued items in visiting order (after `sort`).
    #[inline(always)]
    fn order(&self) -> &[Item] {
        &self.sorted[..self.len]
    }
}

/// Per-beam state of a scan, in chunks.
#[derive(Debug, Clone)]
struct Beams {
    /// Beam directions in the sensor frame, by coordinate.
    dx: [[f64; LANES]; NCHUNKS],
    dy: [[f64; LANES]; NCHUNKS],
    /// Largest range of each chunk (−1 marks a beam not cast: no range is below it, so it is
    /// never written and never keeps a chunk open).
    cmax: [f64; NCHUNKS],
}

/// The minimum of a scan's ranges (5.6 if it has none), sixteen lanes at a time, so no compare
/// waits on the one before (and, ranges holding no NaN and no −0, in any order the same bits).
#[inline(always)]
fn min_of(out: &[f64]) -> f64 {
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

/// Whether this CPU runs the AVX2 builds of the scans (`std` caches the answer).
#[cfg(target_arch = "x86_64")]
#[inline]
fn avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// Which beams a scan casts (all for `None`) and whether it returns the minimum over every
/// beam anyway.
type Mode<'a> = (Option<&'a [bool]>, bool);

/// The laser, with its precomputed beam directions and scratch buffers (reuse one per thread).
#[derive(Debug, Clone)]
pub struct Laser {
    beams: Box<Beams>,
    cache: GeomCache,
    prims: Prims,
    queue: Queue,
    /// Fill every group, culling none (the tests' unculled scans).
    #[cfg(test)]
    no_cull: bool,
}

impl Default for Laser {
    fn default() -> Self {
        Self::new()
    }
}

impl Laser {
    /// A laser with 680 beams over 240°.
    pub fn new() -> Self {
        let mut beams = Box::new(Beams {
            dx: [[0.0; LANES]; NCHUNKS],
            dy: [[0.0; LANES]; NCHUNKS],
            cmax: [0.0; NCHUNKS],
        });
        for i in 0..SCAN_BEAMS {
            let (s, c) = beam_angle(i).sin_cos();
            beams.dx[i / LANES][i % LANES] = c;
            beams.dy[i / LANES][i % LANES] = s;
        }
        Laser {
            beams,
            cache: GeomCache::default(),
            prims: Prims::default(),
            queue: Queue::new(),
            #[cfg(test)]
            no_cull: false,
        }
    }

    /// Fast exact scan from sensor position `o` with heading `heading` into `out` (680 values,
    /// leftmost beam first). Beams with `mask[i] == false` are not cast and read 5.6.
    /// Returns the minimum over the cast beams (5.6 if none hit).
    pub fn scan(
        &mut self,
        geom: &Geometry,
        o: P2,
        heading: f64,
        mask: Option<&[bool]>,
        out: &mut [f64],
    ) -> f64 {
        self.scan_dispatch(geom, o, heading, (mask, false), out)
    }

    /// [`Laser::scan`] of the beams in `mask` (the others read 5.6), returning the minimum over
    /// **all** 680 beams: bit for bit what `scan` without a mask returns, at the cost of the
    /// masked scan plus [`Laser::scan_min`]'s few extra beams (one set-up of the primitives
    /// serves both). For a fitness that reads the laser minimum and a controller that reads a
    /// few beams.
    pub fn scan_masked_min(
        &mut self,
        geom: &Geometry,
        o: P2,
        heading: f64,
        mask: &[bool],
        out: &mut [f64],
    ) -> f64 {
        self.scan_dispatch(geom, o, heading, (Some(mask), true), out)
    }

    /// `scan_impl` in the AVX2 build where the CPU has it, else the portable one.
    #[inline(always)]
    fn scan_dispatch(&mut self, g: &Geometry, o: P2, th: f64, m: Mode, out: &mut [f64]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: `scan_avx2` only requires AVX2, and the CPU has it (checked just above).
            return unsafe { self.scan_avx2(g, o, th, m, out) };
        }
        self.scan_impl(g, o, th, m.0, out, m.1, false)
    }

    /// [`Laser::scan`] compiled for AVX2 (same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn scan_avx2(&mut self, g: &Geometry, o: P2, th: f64, m: Mode, out: &mut [f64]) -> f64 {
        self.scan_impl(g, o, th, m.0, out, m.1, true)
    }

    /// The scan; with `min_all` the result is the minimum over every beam, not only the cast
    /// ones. `avx` is true only in the AVX2 build.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn scan_impl(
        &mut self,
        geom: &Geometry,
        o: P2,
        heading: f64,
        mask: Option<&[bool]>,
        out: &mut [f64],
        min_all: bool,
        avx: bool,
    ) -> f64 {
        let out = &mut out[..SCAN_BEAMS];
        let bm = &mut *self.beams;
        // Beams not cast hold −1 while sweeping. `[from, to]` spans the cast beams.
        let (from, to) = match mask {
            None => {
                out.fill(LASER_RANGE);
                // Only the portable sweep keeps chunk maxima.
                if !avx {
                    bm.cmax.fill(LASER_RANGE);
                }
                (0, SCAN_BEAMS - 1)
            }
            Some(m) => {
                let m = &m[..m.len().min(SCAN_BEAMS)];
                for (r, &need) in out.iter_mut().zip(m) {
                    *r = select(need, LASER_RANGE, -1.0);
                }
                out[m.len()..].fill(-1.0);
                let (chunks, _) = out.as_chunks::<LANES>();
                for (c, v) in bm.cmax.iter_mut().zip(chunks) {
                    *c = fmax(fmax(v[0], v[1]), fmax(v[2], v[3]));
                }
                // Chunk-aligned bounds of the cast beams are tight enough to clip spans with.
                let (Some(first), Some(last)) = (
                    bm.cmax.iter().position(|&c| c >= 0.0),
                    bm.cmax.iter().rposition(|&c| c >= 0.0),
                ) else {
                    out.fill(LASER_RANGE);
                    return if min_all {
                        self.scan_min_impl(geom, o, heading, avx)
                    } else {
                        LASER_RANGE
                    };
                };
                // The minimum over every beam needs every beam's span.
                if min_all {
                    (0, SCAN_BEAMS - 1)
                } else {
                    (first * LANES, last * LANES + LANES - 1)
                }
            }
        };
        let frame = Frame::new(o, heading);
        let sector = self.sector(from, to);
        let (from, to) = (from as f64, to as f64);
        // Only the minimum search needs the discs queued.
        let search = min_all && mask.is_some();
        let direct = (avx && !search).then_some(Direct {
            out: out.as_chunks_mut::<LANES>().0,
        });
        if self.fill(geom, &frame, &sector, from, to, avx, direct) {
            // Inside a disc every cast beam reads 0, the disc's range in every direction.
            for r in out.iter_mut() {
                *r = select(*r >= 0.0, 0.0, -1.0);
            }
        } else {
            let (chunks, _) = out.as_chunks_mut::<LANES>();
            let (p, q, b) = (&self.prims, &self.queue, &mut *self.beams);
            #[cfg(target_arch = "x86_64")]
            if avx {
                // SAFETY: as in `Prims::fill`.
                unsafe { avx2::sweep_all(p, q, chunks, b) };
            }
            if !avx {
                for it in q.order() {
                    let (c0, c1) = (it.lo as usize / LANES, it.hi as usize / LANES);
                    p.sweep(it.idx as usize, it.lb, c0, c1, chunks, b);
                }
            }
        }
        if mask.is_some() {
            for r in out.iter_mut() {
                // `+ 0.0` keeps the store unconditional.
                *r = select(*r < 0.0, LASER_RANGE, *r) + 0.0;
            }
        }
        // Beams not cast now read 5.6, which is never below a cast beam's minimum.
        let m = min_of(out);
        // A cast beam's range is a true range, so starting the search from the cast beams'
        // minimum only culls more; the disc case (0) is already the minimum.
        if search && m > 0.0 {
            self.min_search(m)
        } else {
            m
        }
    }

    /// The laser minimum over all 680 beams: bit for bit the value [`Laser::scan`] returns
    /// without a mask, while casting only a few beams. Primitives are visited nearest first
    /// until none can beat the running minimum; within one, beams are walked outward from its
    /// nearest point, where the range only grows, and each walk stops once the range exceeds
    /// the minimum (or the beams miss, after which all further ones miss too).
    pub fn scan_min(&mut self, geom: &Geometry, o: P2, heading: f64) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: `scan_min_avx2` only requires AVX2, and the CPU has it (checked just above).
            return unsafe { self.scan_min_avx2(geom, o, heading) };
        }
        self.scan_min_impl(geom, o, heading, false)
    }

    /// [`Laser::scan_min`] compiled for AVX2 (same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn scan_min_avx2(&mut self, geom: &Geometry, o: P2, heading: f64) -> f64 {
        self.scan_min_impl(geom, o, heading, true)
    }

    /// `scan_min`; `avx` is true only in the AVX2 build.
    #[inline(always)]
    fn scan_min_impl(&mut self, geom: &Geometry, o: P2, heading: f64, avx: bool) -> f64 {
        let frame = Frame::new(o, heading);
        let sector = self.sector(0, SCAN_BEAMS - 1);
        let last = (SCAN_BEAMS - 1) as f64;
        if self.fill(geom, &frame, &sector, 0.0, last, avx, None) {
            return 0.0;
        }
        self.min_search(LASER_RANGE)
    }

    /// The sector of beams `from..=to`, bounded by the directions those two beams are cast
    /// along.
    #[inline(always)]
    fn sector(&self, from: usize, to: usize) -> Sector {
        let b = &self.beams;
        let dir = |i: usize| [b.dx[i / LANES][i % LANES], b.dy[i / LANES][i % LANES]];
        Sector {
            l: dir(from),
            r: dir(to),
            wide: (to - from) as f64 * BEAM_STEP > PI,
        }
    }

    /// [`Prims::fill`] from the cached copy of `geom` (brought up to date first).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn fill(
        &mut self,
        geom: &Geometry,
        f: &Frame,
        s: &Sector,
        from: f64,
        to: f64,
        avx: bool,
        direct: Option<Direct>,
    ) -> bool {
        self.cache.sync(geom);
        #[cfg(not(test))]
        let cull = true;
        #[cfg(test)]
        let cull = !self.no_cull;
        let (p, q) = (&mut self.prims, &mut self.queue);
        let inside = p.fill(
            q,
            &self.cache,
            f,
            s,
            cull,
            from,
            to,
            avx,
            direct,
            &self.beams,
        );
        q.sort();
        inside
    }

    /// `min(m, every beam's range)` over the primitives `fill` set up for all beams.
    #[inline(always)]
    fn min_search(&self, mut m: f64) -> f64 {
        // Near buckets first; every primitive of a bucket whose lower edge is past the minimum
        // has a lower bound past it too (`bucket` is monotone), so the search stops there.
        for it in self.queue.order() {
            if (it.slot / 2) as f64 > m * BUCKET_SCALE {
                break;
            }
            if it.lb < m {
                m = self.min_over(it.idx as usize, m);
            }
        }
        m
    }

    /// `min(m, ranges of primitive i's beams)`, skipping beams that provably cannot go below `m`.
    #[inline(always)]
    fn min_over(&self, i: usize, mut m: f64) -> f64 {
        let p = &self.prims;
        let b = &self.beams;
        let t = |k: usize| p.t(i, b.dx[k / LANES][k % LANES], b.dy[k / LANES][k % LANES]);
        let ft = p.foot_angle(i);
        let (gr, j) = p.at(i);
        let sp = [gr.span[0][j], gr.span[1][j], gr.span[2][j], gr.span[3][j]];
        let shift = select(gr.h[j] > PI, -2.0 * PI, 2.0 * PI);
        for (lo, hi, s) in [(sp[0], sp[1], 0.0), (sp[2], sp[3], shift)] {
            if lo > hi {
                continue;
            }
            let (lo, hi) = (lo as usize, hi as usize);
            if gr.well[j] == 0.0 {
                for k in lo..=hi {
                    m = fmin(t(k), m);
                }
                continue;
            }
            // Beams within 0.01 of the nearest point's (approximate, to 0.002) index are cast
            // outright; beyond them the range grows away from it on both sides. Once a range
            // exceeds `stop`, every further one provably stays at or above `m` after rounding.
            let f = (HALF_FOV - ft - s) * INV_STEP;
            let a = -floor_f(0.01 - f);
            let bf = floor_f(f + 0.01);
            let mut stop = m * (1.0 + 8.0 * DIST_SLACK);
            let take = |tk: f64, m: &mut f64, stop: &mut f64| {
                if tk < *m {
                    *m = tk;
                    *stop = tk * (1.0 + 8.0 * DIST_SLACK);
                }
            };
            let mid_lo = fmax(a, lo as f64);
            let mid_hi = fmin(bf, hi as f64);
            if mid_lo <= mid_hi {
                for k in mid_lo as usize..=mid_hi as usize {
                    take(t(k), &mut m, &mut stop);
                }
            }
            if a - 1.0 >= lo as f64 {
                for k in (lo..=fmin(a - 1.0, hi as f64) as usize).rev() {
                    let tk = t(k);
                    if tk > stop {
                        break;
                    }
                    take(tk, &mut m, &mut stop);
                }
            }
            if bf + 1.0 <= hi as f64 {
                for k in fmax(bf + 1.0, lo as f64) as usize..=hi {
                    let tk = t(k);
                    if tk > stop {
                        break;
                    }
                    take(tk, &mut m, &mut stop);
                }
            }
        }
        m
    }

    /// Reference scan: every beam cast in the world frame against every primitive (brute force).
    pub fn scan_reference(geom: &Geometry, o: P2, heading: f64, out: &mut [f64]) {
        for (i, r) in out[..SCAN_BEAMS].iter_mut().enumerate() {
            let (s, c) = (heading + beam_angle(i)).sin_cos();
            *r = geom.ray_cast(o, [c, s], LASER_RANGE);
        }
    }
}

/// World position of the laser for a robot at `(x, y, theta)` with `offset` `[fwd, left]`.
#[inline]
pub fn sensor_position(x: f64, y: f64, theta: f64, offset: [f64; 2]) -> P2 {
    if offset == [0.0, 0.0] {
        return [x, y];
    }
    let (s, c) = theta.sin_cos();
    [
        x + c * offset[0] - s * offset[1],
        y + s * offset[0] + c * offset[1],
    ]
}

#[cfg(test)]
mod tests {
    use super::super::geom::{Circle, Segment};
    use super::*;

    #[test]
    fn fast_atan2_error() {
        let mut worst: f64 = 0.0;
        for k in 0..100_000 {
            let a = -PI + 2.0 * PI * (k as f64 + 0.5) / 100_000.0;
            for r in [1e-3, 1.0, 1e3] {
                let (s, c) = a.sin_cos();
                let e = wrap(fast_atan2(r * s, r * c) - (r * s).atan2(r * c)).abs();
                worst = worst.max(e);
            }
        }
        assert!(worst < 1e-5, "worst {worst}");
    }

    /// `circ_t`'s hit test (`t ≥ 0`) is the plain one (`b > 0` and `disc ≥ 0`, the root taken
    /// only then), bit for bit on random discs and directions and on directions grazing a disc
    /// or square to its centre; on NaN and infinite inputs (which no sweep reaches: such a disc
    /// is never in range) both miss, or give a NaN that a range keeps as it keeps a miss.
    #[test]
    fn disc_hit_test_is_the_plain_one() {
        use rand::{RngExt, SeedableRng};
        let plain = |w: P2, cc: f64, dx: f64, dy: f64| {
            let b = w[0] * dx + w[1] * dy;
            let disc = b * b - cc;
            let hit = (b > 0.0) & (disc >= 0.0);
            select(hit, b - select(hit, disc, 0.0).sqrt(), f64::INFINITY)
        };
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(17);
        let (mut hits, mut n) = (0, 0);
        while n < 200_000 {
            let w = [rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0)];
            let r: f64 = rng.random_range(1e-4..1.0);
            let dd = w[0] * w[0] + w[1] * w[1];
            let cc = dd - r * r;
            if cc <= 0.0 {
                continue;
            }
            let centre = w[1].atan2(w[0]);
            let off = (r / dd.sqrt()).asin();
            let tiny = [0.0, 1e-15, -1e-15, 1e-9, -1e-9][rng.random_range(0..5)];
            let a = match rng.random_range(0..4) {
                0 => rng.random_range(-PI..PI),
                1 => centre + off + tiny,
                2 => centre - off + tiny,
                _ => centre + PI / 2.0 + tiny,
            };
            let (dy, dx) = a.sin_cos();
            let t = circ_t(w, cc, dx, dy);
            assert_eq!(
                t.to_bits(),
                plain(w, cc, dx, dy).to_bits(),
                "{w:?} {cc} {a}"
            );
            hits += usize::from(t.is_finite());
            n += 1;
        }
        assert!(hits > 40_000, "{hits}");
        for w in [
            [f64::NAN, 1.0],
            [f64::INFINITY, 0.0],
            [1.0, f64::NEG_INFINITY],
        ] {
            for cc in [1.0, f64::NAN, f64::INFINITY] {
                let keep = |t: f64| select(t < 5.6, t, 5.6);
                let (t, p) = (circ_t(w, cc, 0.6, 0.8), plain(w, cc, 0.6, 0.8));
                assert_eq!(keep(t).to_bits(), keep(p).to_bits(), "{w:?} {cc}");
            }
        }
    }

    #[test]
    fn beam_geometry() {
        assert!((beam_angle(0) - 2.0 * PI / 3.0).abs() < 1e-15);
        assert!((beam_angle(679) + 2.0 * PI / 3.0).abs() < 1e-12);
        assert_eq!(beam_range(-1e-12, 1e-12), None); // no beam straight ahead (339.5)
        assert_eq!(beam_range(-0.01, 0.01), Some((338, 341)));
    }

    /// The AVX2 build and the portable build give the same bits: ranges, minima, and every
    /// quantity of the fill (on a CPU without AVX2 both are the portable build).
    #[test]
    fn avx2_and_portable_builds_agree_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
        let mut mask = vec![false; SCAN_BEAMS];
        for m in mask.iter_mut().skip(100).take(250) {
            *m = true;
        }
        for f in [
            "maps/fig5-random.toml",
            "maps/fig5-rooms.toml",
            "maps/fig26-ahead.toml",
            "maps/barn/barn_1.json",
        ] {
            let map = crate::sim::Map::load(root.join(f)).unwrap();
            let g = map.geometry();
            let [x0, y0, x1, y1] = map.bounds;
            let (mut a, mut b) = (Laser::new(), Laser::new());
            let (mut oa, mut ob) = (vec![0.0; SCAN_BEAMS], vec![0.0; SCAN_BEAMS]);
            for _ in 0..200 {
                let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
                let th = rng.random_range(-4.0..4.0);
                for (m, all) in [
                    (None, false),
                    (Some(&mask[..]), false),
                    (Some(&mask[..]), true),
                ] {
                    let ma = a.scan_dispatch(&g, p, th, (m, all), &mut oa);
                    let mb = b.scan_impl(&g, p, th, m, &mut ob, all, false);
                    assert_eq!(ma.to_bits(), mb.to_bits(), "{f} {p:?} {th}");
                    assert!(oa.iter().zip(&ob).all(|(x, y)| x.to_bits() == y.to_bits()));
                }
                let (pa, pb) = (&a.prims, &b.prims);
                for i in pa.indices() {
                    let ((ga, j), (gb, _)) = (pa.at(i), pb.at(i));
                    let empty =
                        |g: &Group| g.span[0][j] > g.span[1][j] && g.span[2][j] > g.span[3][j];
                    assert_eq!(empty(ga), empty(gb));
                    if empty(ga) {
                        continue;
                    }
                    let fa = [
                        ga.lb[j], ga.well[j], ga.l[j], ga.h[j], ga.g[0][j], ga.g[2][j],
                    ];
                    let fb = [
                        gb.lb[j], gb.well[j], gb.l[j], gb.h[j], gb.g[0][j], gb.g[2][j],
                    ];
                    assert!(fa.iter().zip(&fb).all(|(x, y)| x.to_bits() == y.to_bits()));
                    assert_eq!(
                        (ga.key[j], ga.span.map(|s| s[j])),
                        (gb.key[j], gb.span.map(|s| s[j]))
                    );
                }
                let ma = a.scan_min(&g, p, th);
                let mb = b.scan_min_impl(&g, p, th, false);
                assert_eq!(ma.to_bits(), mb.to_bits(), "{f} {p:?} {th}");
            }
        }
    }

    /// Scans of every kind with the group culling and without it, on `g` from `p`: the same
    /// bits, in the AVX2 build and in the portable one.
    fn assert_culling_changes_nothing(g: &Geometry, p: P2, th: f64, masks: &[Vec<bool>]) {
        let mut b = Laser::new();
        b.no_cull = true;
        assert_scans_agree(g, p, th, masks, &mut Laser::new(), &mut b);
    }

    /// Scans of every kind by `a` and by `b` (lasers set up differently), on `g` from `p`: the
    /// same bits, in the AVX2 build and in the portable one.
    fn assert_scans_agree(
        g: &Geometry,
        p: P2,
        th: f64,
        masks: &[Vec<bool>],
        a: &mut Laser,
        b: &mut Laser,
    ) {
        let (mut oa, mut ob) = (vec![0.0; SCAN_BEAMS], vec![0.0; SCAN_BEAMS]);
        for avx in [true, false] {
            let mut modes: Vec<Mode> = vec![(None, false)];
            for m in masks {
                modes.extend([(Some(&m[..]), false), (Some(&m[..]), true)]);
            }
            for (m, all) in modes {
                let (ma, mb) = if avx {
                    (
                        a.scan_dispatch(g, p, th, (m, all), &mut oa),
                        b.scan_dispatch(g, p, th, (m, all), &mut ob),
                    )
                } else {
                    (
                        a.scan_impl(g, p, th, m, &mut oa, all, false),
                        b.scan_impl(g, p, th, m, &mut ob, all, false),
                    )
                };
                assert_eq!(ma.to_bits(), mb.to_bits(), "{p:?} {th} {all}");
                for (i, (x, y)) in oa.iter().zip(&ob).enumerate() {
                    assert_eq!(x.to_bits(), y.to_bits(), "{p:?} {th} beam {i}: {x} vs {y}");
                }
            }
            let (ma, mb) = if avx {
                (a.scan_min(g, p, th), b.scan_min(g, p, th))
            } else {
                (
                    a.scan_min_impl(g, p, th, false),
                    b.scan_min_impl(g, p, th, false),
                )
            };
            assert_eq!(ma.to_bits(), mb.to_bits(), "{p:?} {th} min");
        }
    }

    /// Segments that start or end exactly on a beam (`u` = 0 or 1), lie along one (`den` =
    /// 0), or pass through the sensor: the AVX2 sweep's sign-bit test keeps the portable
    /// build's ranges bit for bit.
    #[test]
    fn segment_ends_on_beams_agree_in_both_builds() {
        let l = Laser::new();
        let dir = |k: usize| {
            [
                l.beams.dx[k / LANES][k % LANES],
                l.beams.dy[k / LANES][k % LANES],
            ]
        };
        let at = |s: f64, d: P2| [s * d[0], s * d[1]];
        let (mut ends, mut through) = (Geometry::default(), Geometry::default());
        let mut on_ends = Vec::new();
        for (n, k) in (3..SCAN_BEAMS).step_by(23).enumerate() {
            let (d, e) = (dir(k), dir(k - 3));
            let r = 1.0 + 0.1 * n as f64;
            match n % 3 {
                0 => ends.add_polyline(&[at(r, d), at(r, e)]),
                1 => ends.add_polyline(&[at(r, e), at(r, d)]),
                _ => ends.add_polyline(&[at(r, d), at(r + 0.5, d)]),
            }
            if n % 3 < 2 {
                on_ends.push((k, r));
            }
            through.add_polyline(&[at(-r, d), at(r, d)]);
        }
        through.add_polyline(&[[-0.0, 2.0], [-0.0, -2.0]]);
        let masks = sector_masks();
        for g in [&ends, &through] {
            for p in [[0.0, 0.0], [-0.0, 0.0], [1e-300, 0.0]] {
                let (mut a, mut b) = (Laser::new(), Laser::new());
                b.no_cull = true;
                assert_scans_agree(g, p, 0.0, &masks, &mut a, &mut b);
                let out = assert_builds_agree(g, p, 0.0, &mut a, &mut b);
                if std::ptr::eq(g, &ends) {
                    // Rounding decides each end beam, hit or miss; some hit.
                    assert!(on_ends.iter().any(|&(k, r)| (out[k] - r).abs() < 1e-12));
                }
            }
        }
    }

    /// Long walls seen from near and far, head-on, obliquely and almost along their lines, and
    /// with the sensor a hair off them (well and ill conditioned): the AVX2 sweep casts the
    /// chunks inside a well-conditioned wall's span without hit tests, and both builds still
    /// give the same bits in every kind of scan.
    #[test]
    fn wall_interiors_agree_in_both_builds() {
        let masks = sector_masks();
        let mut walls = Geometry::default();
        walls.add_polyline(&[[-8.0, 1.0], [8.0, 1.0]]);
        walls.add_polyline(&[[2.0, -8.0], [2.0, 8.0]]);
        walls.add_polyline(&[[-3.0, -3.0], [0.5, -1.0]]);
        walls.add_polyline(&[[-1.0, -0.2], [-6.0, -0.2]]);
        let mut poses = vec![[0.0, 0.0], [1.0, 0.0], [-7.0, 0.9], [1.999, 0.999]];
        for off in [1e-3, 1e-6, 1e-8, 2e-9, 1e-12] {
            // Beside the first wall, beside its line past its end, and beside a corner.
            poses.extend([[0.3, 1.0 - off], [8.5, 1.0 - off], [2.0 - off, 1.0 - off]]);
        }
        let mut checked = 0;
        for p in poses {
            let (mut a, mut b) = (Laser::new(), Laser::new());
            b.no_cull = true;
            for h in 0..64 {
                let th = -PI + h as f64 * (2.0 * PI / 64.0) + 1e-3;
                assert_scans_agree(&walls, p, th, &masks, &mut a, &mut b);
                let out = assert_builds_agree(&walls, p, th, &mut a, &mut b);
                checked += out.iter().filter(|&&r| r < LASER_RANGE).count();
            }
        }
        assert!(checked > 100_000, "{checked}");
    }

    /// Discs beside the sensor, from well clear of the `in_front` bound (`r/d ≤ 0.5`, where the
    /// AVX2 sweep casts without a sign test) to a hair from touching (where a beam at the edge
    /// of a cast chunk crosses the disc's line behind the sensor, `t < 0`): both builds give the
    /// same bits in every kind of scan, at many headings.
    #[test]
    fn discs_beside_the_sensor_agree_in_both_builds() {
        let ratios = [
            0.1,
            0.49,
            0.4999999,
            0.5,
            0.5000001,
            0.7,
            0.99,
            0.999999,
            1.0 - 1e-9,
            1.0 - 1e-13,
        ];
        let masks = sector_masks();
        for (n, &x) in ratios.iter().enumerate() {
            let mut g = Geometry::default();
            for k in 0..6 {
                let r = 0.05 * (1 + (n + k) % 3) as f64;
                let d = r / x;
                let a = 1.047 * k as f64 + 0.01 * n as f64;
                g.circles_mut().push(Circle {
                    c: [d * a.cos(), d * a.sin()],
                    r,
                });
            }
            let (mut a, mut b) = (Laser::new(), Laser::new());
            b.no_cull = true;
            let p = [0.0, 0.0];
            for h in 0..96 {
                let th = -PI + h as f64 * (2.0 * PI / 96.0) + 1e-3 * n as f64;
                assert_scans_agree(&g, p, th, &masks, &mut a, &mut b);
                let out = assert_builds_agree(&g, p, th, &mut a, &mut b);
                for (i, y) in out.iter().enumerate() {
                    assert!(*y > 0.0, "{x} {th} beam {i}: {y}");
                }
            }
        }
    }

    /// The full scan of `g` from `p` by `a` in the AVX2 build (where the CPU has it) and by `b`
    /// in the portable build: the same bits on every beam. Returns `a`'s ranges.
    fn assert_builds_agree(g: &Geometry, p: P2, th: f64, a: &mut Laser, b: &mut Laser) -> Vec<f64> {
        let mut out = vec![0.0; SCAN_BEAMS];
        let mut portable = vec![0.0; SCAN_BEAMS];
        a.scan_dispatch(g, p, th, (None, false), &mut out);
        b.scan_impl(g, p, th, None, &mut portable, false, false);
        for (i, (x, y)) in out.iter().zip(&portable).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "{p:?} {th} beam {i}: {x} vs {y}");
        }
        out
    }

    /// Masks whose sectors are narrow, a half turn or so, and wide.
    fn sector_masks() -> Vec<Vec<bool>> {
        [
            (0, 4),
            (100, 250),
            (336, 344),
            (0, 340),
            (90, 600),
            (676, 680),
        ]
        .iter()
        .map(|&(a, b)| (0..SCAN_BEAMS).map(|i| (a..b).contains(&i)).collect())
        .collect()
    }

    /// Group culling (by range, behind the sensor, outside a mask's sector) changes no bit of
    /// any scan: on the shipped worlds and BARN worlds from random poses, and on poses that put
    /// primitives just inside and just outside the range, and just inside and outside the
    /// field of view's edges and a mask sector's edges.
    #[test]
    fn group_culling_changes_no_bit() {
        use rand::{RngExt, SeedableRng};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(13);
        let masks = sector_masks();
        for f in [
            "maps/fig5-random.toml",
            "maps/fig5-rooms.toml",
            "maps/fig26-behind.toml",
            "maps/barn/barn_1.json",
            "../shared/benchmarks/barn/barn_20.json",
            "../shared/benchmarks/barn/barn_250.json",
            "../shared/benchmarks/peers/circles.toml",
            "../shared/benchmarks/peers/rects.toml",
        ] {
            let path = root.join(f);
            if !path.exists() {
                continue;
            }
            let map = crate::sim::Map::load(path).unwrap();
            let g = map.geometry();
            let [x0, y0, x1, y1] = map.bounds;
            for _ in 0..40 {
                let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
                assert_culling_changes_nothing(&g, p, rng.random_range(-4.0..4.0), &masks);
            }
            // A primitive's point at the range limit or at an edge of a sector, give or take.
            let points: Vec<(P2, f64)> = g
                .circles()
                .iter()
                .map(|c| (c.c, c.r))
                .chain(g.segments().iter().map(|s| (s.a, 0.0)))
                .collect();
            for _ in 0..30 {
                let (c, r) = points[rng.random_range(0..points.len())];
                let d = LASER_RANGE
                    + r
                    + [-1e-3, -1e-6, 0.0, 1e-7, 1e-6, 1e-5, 1e-3][rng.random_range(0..7)];
                let d = select(
                    rng.random_range(0..3) == 0,
                    rng.random_range(0.2..LASER_RANGE),
                    d,
                );
                let a: f64 = rng.random_range(-PI..PI);
                let p = [c[0] - d * a.cos(), c[1] - d * a.sin()];
                let edge = [0.0, HALF_FOV, -HALF_FOV, beam_angle(100), beam_angle(249)];
                let off = [0.0, 1e-6, -1e-6, 1e-4, -1e-4, 0.02, -0.02][rng.random_range(0..7)];
                let th = a - edge[rng.random_range(0..edge.len())] + off;
                assert_culling_changes_nothing(&g, p, th, &masks);
            }
        }
    }

    /// The same, in a world built for it: a row of small discs and short walls at the range
    /// limit (some just in, some just out), discs grouped far behind and beside the sensor, and
    /// a wall behind them all.
    #[test]
    fn group_culling_at_the_edges_changes_no_bit() {
        let mut g = Geometry::default();
        for k in 0..64 {
            let a = -PI + 2.0 * PI * k as f64 / 64.0;
            let d = LASER_RANGE + [-2e-6, -1e-9, 0.0, 1e-9, 2e-6, 1e-3][k % 6];
            let c = [d * a.cos(), d * a.sin()];
            g.circles_mut().push(Circle { c, r: 1e-3 });
            g.circles_mut().push(Circle {
                c: [c[0] * 1.01, c[1] * 1.01],
                r: 0.05,
            });
            g.segments_mut().push(Segment {
                a: [c[0] * 0.9, c[1] * 0.9],
                b: [c[0] * 0.9 + 0.01, c[1] * 0.9 - 0.01],
            });
        }
        g.add_polyline(&[[-7.0, -7.0], [7.0, -7.0], [7.0, 7.0]]);
        let masks = sector_masks();
        for th in [0.0, 0.1, PI / 2.0, PI, -2.0, HALF_FOV, -HALF_FOV, PI / 32.0] {
            for p in [[0.0, 0.0], [1e-7, 0.0], [0.0, -1e-6], [0.3, 0.2]] {
                assert_culling_changes_nothing(&g, p, th, &masks);
            }
        }
        // The culling did cull here, and not everything.
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            let mut l = Laser::new();
            l.scan(&g, [0.0, 0.0], 0.0, None, &mut vec![0.0; SCAN_BEAMS]);
            let n = l.prims.live[1].len();
            assert!(0 < n && n < g.circles().len().div_ceil(LANES), "{n}");
        }
    }

    /// Dropping a box's back faces changes no bit of any scan, from random poses around, beside
    /// and inside boxes of both orientations, rotated and thin, and from poses a hair off a
    /// face or on a face's line; and faces were dropped (the queue is shorter) from most poses
    /// outside the boxes.
    #[test]
    fn back_faces_change_no_bit() {
        use rand::{RngExt, SeedableRng};
        let mut g = Geometry::default();
        let boxes = [
            ([2.0, 2.0], [1.0, 0.6], 0.0),
            ([5.0, 2.5], [0.05, 2.0], 0.3),
            ([2.5, 5.5], [1.5, 0.1], -1.1),
            ([6.0, 6.0], [0.8, 0.8], 2.0),
        ];
        for (k, &(c, size, angle)) in boxes.iter().enumerate() {
            let mut corners = super::super::geom::box_corners(c, size, angle);
            if k % 2 == 1 {
                corners.reverse();
            }
            g.add_polygon(&corners);
        }
        g.add_polyline(&[[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0], [0.0, 0.0]]);
        let masks = sector_masks();
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(21);
        let (mut shorter, mut outside) = (0, 0);
        for n in 0..400 {
            let p = if n % 4 == 3 {
                // A hair off a face, or on its line beyond an end.
                let s = g.segments()[rng.random_range(0..16)];
                let t = [0.5, 1.5, -0.5, 0.0, 1.0][rng.random_range(0..5)];
                let off = [0.0, 1e-7, -1e-7, 1e-3, -1e-3][rng.random_range(0..5)];
                let e = [s.b[0] - s.a[0], s.b[1] - s.a[1]];
                let l = e[0].hypot(e[1]);
                [
                    s.a[0] + t * e[0] - off * e[1] / l,
                    s.a[1] + t * e[1] + off * e[0] / l,
                ]
            } else {
                [rng.random_range(0.0..8.0), rng.random_range(0.0..8.0)]
            };
            let th = rng.random_range(-4.0..4.0);
            let mut b = Laser::new();
            b.cache.keep_back_faces = true;
            let mut a = Laser::new();
            assert_scans_agree(&g, p, th, &masks, &mut a, &mut b);
            let mut out = vec![0.0; SCAN_BEAMS];
            a.scan_impl(&g, p, th, None, &mut out, false, false);
            b.scan_impl(&g, p, th, None, &mut out, false, false);
            assert!(a.queue.len <= b.queue.len);
            if g.distance(p) > 1e-3 && !g.inside_polygon(p) {
                outside += 1;
                shorter += usize::from(a.queue.len < b.queue.len);
            }
        }
        assert!(shorter * 2 > outside, "{shorter} of {outside}");
    }

    #[test]
    fn wall_ahead_and_mask() {
        let mut g = Geometry::default();
        g.segments_mut().push(Segment {
            a: [2.0, -10.0],
            b: [2.0, 10.0],
        });
        g.circles_mut().push(Circle {
            c: [-1.0, 0.0],
            r: 0.2,
        });
        let mut l = Laser::new();
        let mut out = vec![0.0; SCAN_BEAMS];
        l.scan(&g, [0.0, 0.0], 0.0, None, &mut out);
        let mut reference = vec![0.0; SCAN_BEAMS];
        Laser::scan_reference(&g, [0.0, 0.0], 0.0, &mut reference);
        for i in 0..SCAN_BEAMS {
            let a = beam_angle(i);
            let expect = if a.cos() > 0.0 {
                (2.0 / a.cos()).min(LASER_RANGE)
            } else {
                LASER_RANGE
            };
            assert!(
                (out[i] - expect).abs() < 1e-9,
                "beam {i}: {} vs {expect}",
                out[i]
            );
            assert!((out[i] - reference[i]).abs() < 1e-12);
        }
        let mut mask = vec![false; SCAN_BEAMS];
        mask[339] = true;
        let m = l.scan(&g, [0.0, 0.0], 0.0, Some(&mask), &mut out);
        assert!((out[339] - 2.0 / beam_angle(339).cos()).abs() < 1e-12);
        assert_eq!(out[0], LASER_RANGE);
        assert_eq!(m, out[339]);
    }
}
