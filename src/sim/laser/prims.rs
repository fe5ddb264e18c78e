//! The primitives of one scan seen from the sensor: each one's shape in the sensor frame, the
//! lower bound of its ranges, its angular interval and the beam spans it may hit, four to a
//! [`Group`], as the set-up (`setup.rs`, `avx2.rs`) writes them and the sweeps read them.

use super::maths::{bucket, circ_t, fast_atan2, fmax, fmin, seg_t, select, spans, Frame};
use super::LANES;
use crate::inputs::LASER_RANGE;
use crate::sim::geom::{Circle, Segment};
use std::f64::consts::PI;

/// Upper bound of `fast_atan2`'s error, plus slack, used to widen angular intervals.
pub(super) const ANGLE_MARGIN: f64 = 1e-4;
/// Relative slack between a primitive's computed distance and any range computed against it.
/// Rounding moves both by far less (see `WELL_CONDITIONED`), so `dmin·(1 − DIST_SLACK)` is a
/// lower bound of every computed range, and culling against it never drops a pair that matters.
pub(super) const DIST_SLACK: f64 = 1e-9;
/// Largest condition number (relative rounding error of a range over the unit roundoff, up to a
/// small constant) for which `DIST_SLACK` holds with a wide margin: 1e5 · 16 ulp ≈ 2e-10. A
/// primitive worse than this (the sensor almost on a segment's line, or almost touching a disc)
/// gets no distance culling at all.
pub(super) const WELL_CONDITIONED: f64 = 1e5;
/// A disc is behind the sensor, in the 120° no beam sees, when its centre `w` has
/// `−(√3/2)·w.x − |w.y|/2 ≥ r + BLIND_MARGIN` (its distance inside both edges of that wedge; the
/// margin is far above rounding, so no beam could hit it).
pub(super) const BLIND_SLOPE: f64 = 0.866_025_403_784_438_6;
pub(super) const BLIND_MARGIN: f64 = 1e-6;

/// Four primitives seen from the sensor, one array per quantity (lane `j` is primitive
/// `4·group + j`), as the vectorised fill writes them. A group holds segments only or discs
/// only; the fields of the other kind are left as they were.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
pub(super) struct Group {
    /// A segment's start point `p`, a disc's centre `w`, by coordinate.
    pub point: [[f64; LANES]; 2],
    /// A segment's `e`, its end point less its start, by coordinate.
    pub edge: [[f64; LANES]; 2],
    /// A segment's `cpe = p × e` (|e| times the sensor's signed distance to its line).
    pub cpe: [f64; LANES],
    /// A disc's `cc = |w|² − r²` (positive with the sensor outside it).
    pub cc: [f64; LANES],
    /// A lower bound of every range computed against the primitive: its distance less the slack,
    /// or 0 where it is ill-conditioned.
    pub lb: [f64; LANES],
    /// 1 where well conditioned: `lb` is the distance less the slack, and `scan_min` may walk it.
    pub well: [f64; LANES],
    /// A segment's nearest point (a disc's is its centre, `point`).
    pub foot: [[f64; LANES]; 2],
    /// Unwrapped angular interval, widened by the margin; holds the nearest point's angle.
    pub l: [f64; LANES],
    pub h: [f64; LANES],
    /// Scratch for the AVX2 fill's intermediate results.
    pub tmp: [[f64; LANES]; 4],
    /// The beam spans (`spans`: `lo, hi` twice), clipped to the beams cast; empty (`lo > hi`)
    /// when out of range or behind (and then, like every other field here, possibly different
    /// between the two builds: nothing reads them).
    pub span: [[i32; LANES]; 4],
    /// Distance bucket of `lb`.
    pub key: [i32; LANES],
}

/// The spans of a group no cast beam sees.
pub(super) const NO_SPANS: [[i32; LANES]; 4] = [[0; LANES], [-1; LANES], [0; LANES], [-1; LANES]];

/// Primitives in the sensor frame: segments at indices `0..n_segs`, discs at
/// `disc_start..disc_start + n_discs` (`disc_start` is `n_segs` rounded up to a whole group, so
/// no group mixes the two), in the order of the `GeomCache` they were filled from.
#[derive(Debug, Clone, Default)]
pub(super) struct Prims {
    pub n_segs: usize,
    pub disc_start: usize,
    pub n_discs: usize,
    pub groups: Vec<Group>,
    /// The bounds entries of segment groups near the sensor (`GeomCache::entries_near`).
    pub seg_entries: Vec<u32>,
    /// The same for the disc groups.
    pub disc_entries: Vec<u32>,
    /// Scratch of `GeomCache::entries_near`.
    pub seen: Vec<u64>,
    /// Scratch of the AVX2 fill: the segment groups that passed the bounds test.
    pub live_segs: Vec<u32>,
    /// The same for the disc groups.
    pub live_discs: Vec<u32>,
}

impl Prims {
    /// Sets up segment `i` (`s`, seen from `f`), spans clipped to `[from, to]`.
    #[inline(always)]
    pub fn fill_segment(&mut self, i: usize, f: &Frame, s: &Segment, from: f64, to: f64) {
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
        for k in 0..2 {
            gr.point[k][j] = p[k];
            gr.edge[k][j] = e[k];
            gr.foot[k][j] = foot[k];
        }
        gr.cpe[j] = cpe;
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
    pub fn drop_back_faces(&mut self, gi: usize, side: &[f64; LANES]) {
        let gr = &mut self.groups[gi];
        let sc: [f64; LANES] = std::array::from_fn(|j| gr.cpe[j] * side[j]);
        let well: [bool; LANES] = std::array::from_fn(|j| gr.well[j] > 0.0);
        let outside = (0..LANES).any(|j| well[j] & (sc[j] < 0.0));
        for j in 0..LANES {
            if outside & well[j] & (sc[j] > 0.0) {
                gr.span[1][j] = -1;
                gr.span[3][j] = -1;
            }
        }
    }

    /// Sets up disc `i` (`c`, seen from `f`), spans clipped to `[from, to]`. Returns whether the
    /// sensor is inside the disc.
    #[inline(always)]
    pub fn fill_disc(&mut self, i: usize, f: &Frame, c: &Circle, from: f64, to: f64) -> bool {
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
        gr.point[0][j] = w[0];
        gr.point[1][j] = w[1];
        gr.cc[j] = cc;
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

    /// Primitive `i`'s group and lane.
    #[inline(always)]
    pub fn at(&self, i: usize) -> (&Group, usize) {
        (&self.groups[i / LANES], i % LANES)
    }

    /// Range of primitive `i` on the beam with direction `(dx, dy)`.
    #[inline(always)]
    pub fn t(&self, i: usize, dx: f64, dy: f64) -> f64 {
        let (gr, j) = self.at(i);
        let w = [gr.point[0][j], gr.point[1][j]];
        if i < self.disc_start {
            let e = [gr.edge[0][j], gr.edge[1][j]];
            seg_t(w, e, gr.cpe[j], dx, dy)
        } else {
            circ_t(w, gr.cc[j], dx, dy)
        }
    }

    /// The angle of primitive `i`'s nearest point, in the same turn as its interval (it lies
    /// inside up to the atan2 error).
    #[inline(always)]
    pub fn foot_angle(&self, i: usize) -> f64 {
        let (gr, j) = self.at(i);
        let f = if i < self.disc_start {
            &gr.foot
        } else {
            &gr.point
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
}
