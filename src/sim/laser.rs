//! The Hokuyo URG-04LX laser model: 680 beams over 240°, range 5.6 m, exact f64 ray casts by an
//! angular sweep (each primitive only meets the beams inside its angular interval, nearest
//! primitives first, occluded beam blocks skipped), the laser minimum alone (`scan_min`), and the
//! brute-force reference cast both are tested against.
//!
//! Exactness contract. Every (beam, primitive) pair has one fixed formula (`seg_t`, `circ_t`), and
//! a beam's range is the minimum of 5.6 and that formula over every primitive it hits. All culling
//! is conservative: a pair is skipped only when its computed value provably cannot be below what
//! the beam already holds. So the result does not depend on the order primitives are visited in,
//! and `scan_min` (which visits far fewer pairs) returns bit for bit the minimum of `scan`.

use super::geom::{Circle, Geometry, P2};
use crate::inputs::{LASER_RANGE, SCAN_BEAMS};
use std::f64::consts::PI;

/// Field of view in radians (240°).
pub const FOV: f64 = 4.0 * PI / 3.0;
/// Angle of beam 0 (the leftmost), relative to the heading: +120°.
pub const HALF_FOV: f64 = FOV / 2.0;
/// Angular spacing of the beams: 240° / 679.
pub const BEAM_STEP: f64 = FOV / (SCAN_BEAMS as f64 - 1.0);
const INV_STEP: f64 = 1.0 / BEAM_STEP;
const BLOCK: usize = 16;
const NBLOCKS: usize = SCAN_BEAMS.div_ceil(BLOCK);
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
/// Distance buckets for the near-to-far visiting order (order only affects speed, not results).
const NBUCKETS: usize = 32;

/// Angle of beam `i` relative to the robot's heading: `+120° − i·240°/679` (beam 0 leftmost,
/// beam 679 rightmost, beam 339.5 straight ahead).
#[inline]
pub fn beam_angle(i: usize) -> f64 {
    HALF_FOV - i as f64 * BEAM_STEP
}

/// Fast atan2 with absolute error below 1e-5 rad (only used to find beam intervals, which are
/// widened by more than the error, so ranges stay exact). Branch-free: the octant choices are
/// data-dependent and would be mispredicted about half the time.
#[inline]
pub(crate) fn fast_atan2(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    let mx = ax.max(ay);
    let mn = ax.min(ay);
    // mx == 0 gives 0/tiny = 0.
    let a = mn / mx.max(f64::MIN_POSITIVE);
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

/// Beam index span `(lo, hi)` whose angles lie in `[l, h]` (any reals); empty when `lo > hi`.
/// Branch-free: truncating conversions of clamped values (`ceil`/`floor` would be libm calls on
/// the baseline x86-64 target, and branches here are data-dependent).
#[inline(always)]
fn beam_span(l: f64, h: f64) -> (i32, i32) {
    let last = (SCAN_BEAMS - 1) as f64;
    let x = fmin(fmax((HALF_FOV - h) * INV_STEP, 0.0), last + 1.0);
    let y = fmax(fmin((HALF_FOV - l) * INV_STEP, last), -1.0);
    let xi = x as i32;
    let yi = y as i32;
    (xi + ((xi as f64) < x) as i32, yi - ((yi as f64) > y) as i32)
}

/// Beam index range `[lo, hi]` whose angles lie in `[l, h]` (any reals), if any.
#[cfg(test)]
fn beam_range(l: f64, h: f64) -> Option<(usize, usize)> {
    let (lo, hi) = beam_span(l, h);
    (lo <= hi).then_some((lo as usize, hi as usize))
}

/// `x.floor()` for |x| < 2⁵², without a libm call.
#[inline]
fn floor_f(x: f64) -> f64 {
    let i = x as i64 as f64;
    i - (i > x) as i64 as f64
}

/// `max` / `min` as plain compares (no NaN special case, so they stay single instructions).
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

/// A primitive in the sensor frame (x along the heading, y to the left).
#[derive(Debug, Clone, Copy)]
enum Prim {
    /// Segment from `p` to `p + e`; `cpe = p × e`.
    Seg { p: P2, e: P2, cpe: f64 },
    /// Disc centred at `w`; `cc = |w|² − r² > 0` (the sensor is outside).
    Circ { w: P2, cc: f64 },
}

/// One primitive seen from the sensor.
#[derive(Debug, Clone, Copy)]
struct Local {
    prim: Prim,
    /// A lower bound of every range computed against it (0 where rounding could be large).
    lb: f64,
    /// May come within range (its distance is below 5.6 m, less the slack).
    live: bool,
    /// Well conditioned: `lb` is the distance less the slack, and `scan_min` may walk it.
    well: bool,
    /// A disc that holds the sensor (every beam reads 0).
    inside: bool,
    /// The nearest point (a segment's) or the centre (a disc's).
    foot: P2,
    /// Unwrapped angular interval `[l, h]`, widened by the margin; holds `foot`'s angle.
    l: f64,
    h: f64,
}

impl Local {
    #[inline(always)]
    fn segment(f: &Frame, a: P2, b: P2) -> Local {
        let p = f.local(a);
        let q = f.local(b);
        let e = [q[0] - p[0], q[1] - p[1]];
        let ee = e[0] * e[0] + e[1] * e[1];
        let pe = p[0] * e[0] + p[1] * e[1];
        let s = fmin(fmax(-pe / fmax(ee, f64::MIN_POSITIVE), 0.0), 1.0);
        let foot = [p[0] + s * e[0], p[1] + s * e[1]];
        let dmin = (foot[0] * foot[0] + foot[1] * foot[1]).sqrt();
        let cpe = p[0] * e[1] - p[1] * e[0];
        // A range against the segment has relative rounding error of a few ulp times
        // (|p| + |e|)² / (d⊥·|e|) at worst (near-parallel beams), with d⊥ = |cpe| / |e| the
        // distance to its line and |p| the farther end point's.
        let pn = fmax(p[0] * p[0] + p[1] * p[1], q[0] * q[0] + q[1] * q[1]).sqrt();
        let n = pn + ee.sqrt();
        let near = dmin <= 1e-9;
        let well = (n * n <= WELL_CONDITIONED * cpe.abs()) & !near;
        let a0 = fast_atan2(p[1], p[0]);
        let a1 = fast_atan2(q[1], q[0]);
        let d = a1 - a0;
        let d = select(d > PI, d - 2.0 * PI, select(d <= -PI, d + 2.0 * PI, d));
        let l = a0 + fmin(d, 0.0);
        let h = l + d.abs();
        let lb = dmin * (1.0 - DIST_SLACK);
        Local {
            prim: Prim::Seg { p, e, cpe },
            lb: select(well, lb, 0.0),
            live: lb < LASER_RANGE,
            well,
            inside: false,
            foot,
            // On (or within 1e-9 of) the segment every beam may hit it.
            l: select(near, -PI, l - ANGLE_MARGIN),
            h: select(near, PI, h + ANGLE_MARGIN),
        }
    }

    /// The angle of `foot`, in the same turn as `[l, h]` (it lies inside up to the atan2 error).
    fn foot_angle(&self) -> f64 {
        let ft = fast_atan2(self.foot[1], self.foot[0]);
        if ft < self.l - PI {
            ft + 2.0 * PI
        } else if ft > self.h + PI {
            ft - 2.0 * PI
        } else {
            ft
        }
    }

    /// The two beam spans of `[l, h]`: as is, and shifted by a turn (an interval across the
    /// rear ±π shows on both flanks; otherwise the shifted one is empty). With the shift.
    #[inline(always)]
    fn spans(&self) -> [((i32, i32), f64); 2] {
        let s = select(self.h > PI, -2.0 * PI, 2.0 * PI);
        [
            (beam_span(self.l, self.h), 0.0),
            (beam_span(self.l + s, self.h + s), s),
        ]
    }
}

/// One beam range of one primitive, queued for the sweep.
#[derive(Debug, Clone, Copy)]
struct Item {
    prim: Prim,
    lb: f64,
    lo: u16,
    hi: u16,
}

impl Default for Item {
    fn default() -> Self {
        Item {
            prim: Prim::Circ {
                w: [0.0; 2],
                cc: 1.0,
            },
            lb: 0.0,
            lo: 0,
            hi: 0,
        }
    }
}

/// Range along unit direction `d` to segment `(p, e, cpe)` in the sensor frame, or +∞ on a miss.
/// Division-free hit test (the signs of `t·den` and `u·den`, made positive by multiplying with
/// the sign of `den`, which is exact), then one correctly rounded quotient; `+ 0.0` turns a −0
/// into +0 so ties never depend on the order of a `min`. Branch-free, so sweeps vectorise.
#[inline(always)]
fn seg_t(p: P2, e: P2, cpe: f64, dx: f64, dy: f64) -> f64 {
    let den = dx * e[1] - dy * e[0];
    let nu = p[0] * dy - p[1] * dx;
    let sg = 1f64.copysign(den);
    let (c, n, a) = (cpe * sg, nu * sg, den.abs());
    let t = c / a + 0.0;
    let hit = (a > 0.0) & (c >= 0.0) & (n >= 0.0) & (n <= a);
    select(hit, t, f64::INFINITY)
}

/// Range along unit direction `d` to disc `(w, cc)` (sensor outside), or +∞ on a miss; the stable
/// smaller root `cc / (b + √disc)`.
#[inline(always)]
fn circ_t(w: P2, cc: f64, dx: f64, dy: f64) -> f64 {
    let b = w[0] * dx + w[1] * dy;
    let disc = b * b - cc;
    let hit = (b > 0.0) & (disc >= 0.0);
    let t = cc / (b + select(hit, disc, 0.0).sqrt());
    select(hit, t, f64::INFINITY)
}

#[inline(always)]
fn prim_t(prim: &Prim, dx: f64, dy: f64) -> f64 {
    match *prim {
        Prim::Seg { p, e, cpe } => seg_t(p, e, cpe, dx, dy),
        Prim::Circ { w, cc } => circ_t(w, cc, dx, dy),
    }
}

/// Lowers `out[i]` to the primitive's range on beam `i` for every beam of the slices. Written as
/// straight-line selects over equal-length slices so the compiler vectorises it.
#[inline(always)]
fn sweep(prim: &Prim, out: &mut [f64], dx: &[f64], dy: &[f64]) {
    match *prim {
        Prim::Seg { p, e, cpe } => {
            for ((o, &x), &y) in out.iter_mut().zip(dx).zip(dy) {
                *o = fmin(seg_t(p, e, cpe, x, y), *o);
            }
        }
        Prim::Circ { w, cc } => {
            for ((o, &x), &y) in out.iter_mut().zip(dx).zip(dy) {
                *o = fmin(circ_t(w, cc, x, y), *o);
            }
        }
    }
}

/// Largest value of a block (−1 if it is empty or holds only beams not cast).
#[inline(always)]
fn block_max_of(c: &[f64]) -> f64 {
    let mut m = [-1.0f64; 4];
    let mut it = c.chunks_exact(4);
    for ch in &mut it {
        for j in 0..4 {
            m[j] = fmax(ch[j], m[j]);
        }
    }
    for (j, &v) in it.remainder().iter().enumerate() {
        m[j] = fmax(v, m[j]);
    }
    fmax(fmax(m[0], m[1]), fmax(m[2], m[3]))
}

/// The world → sensor frame transform.
#[derive(Clone, Copy)]
struct Frame {
    o: P2,
    cs: f64,
    sn: f64,
}

impl Frame {
    #[inline]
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

/// Discs in the sensor frame, one array per quantity: the first pass over the discs is
/// straight-line arithmetic that the compiler vectorises across discs.
#[derive(Debug, Clone, Default)]
struct Discs {
    w0: Vec<f64>,
    w1: Vec<f64>,
    cc: Vec<f64>,
    /// Distance less the slack (not yet zeroed where ill-conditioned).
    lb: Vec<f64>,
    l: Vec<f64>,
    h: Vec<f64>,
}

impl Discs {
    fn fill(&mut self, f: &Frame, circles: &[Circle]) {
        let n = circles.len();
        for v in [
            &mut self.w0,
            &mut self.w1,
            &mut self.cc,
            &mut self.lb,
            &mut self.l,
            &mut self.h,
        ] {
            v.resize(n, 0.0);
        }
        let (w0, w1, cc, lb) = (
            &mut self.w0[..n],
            &mut self.w1[..n],
            &mut self.cc[..n],
            &mut self.lb[..n],
        );
        let (l, h) = (&mut self.l[..n], &mut self.h[..n]);
        for i in 0..n {
            let c = &circles[i];
            let r = c.r;
            let w = f.local(c.c);
            let dd = w[0] * w[0] + w[1] * w[1];
            let d = dd.sqrt();
            // Half-width asin(r/d): asin x ≤ x·(1 + 0.19x²) for x ≤ 0.5 ((asin x / x − 1)/x²
            // grows with x, to 0.18879 at 0.5); π/2 beyond.
            let x = r / d;
            let half = select(x <= 0.5, x * (1.0 + 0.19 * x * x), PI / 2.0) + ANGLE_MARGIN;
            let ac = fast_atan2(w[1], w[0]);
            w0[i] = w[0];
            w1[i] = w[1];
            cc[i] = dd - r * r;
            lb[i] = (d - r) * (1.0 - DIST_SLACK);
            l[i] = ac - half;
            h[i] = ac + half;
        }
    }

    #[inline(always)]
    fn local(&self, i: usize) -> Local {
        let w = [self.w0[i], self.w1[i]];
        let cc = self.cc[i];
        // Relative rounding error of a range is a few ulp times |w|² / cc.
        let well = w[0] * w[0] + w[1] * w[1] <= WELL_CONDITIONED * cc;
        Local {
            prim: Prim::Circ { w, cc },
            lb: select(well, self.lb[i], 0.0),
            live: self.lb[i] < LASER_RANGE,
            well,
            inside: cc <= 0.0,
            foot: w,
            l: self.l[i],
            h: self.h[i],
        }
    }
}

/// The laser, with its precomputed beam directions and scratch buffers (reuse one per thread).
#[derive(Debug, Clone)]
pub struct Laser {
    /// Beam directions in the sensor frame, split by coordinate so the sweeps vectorise.
    dx: Vec<f64>,
    dy: Vec<f64>,
    block_max: [f64; NBLOCKS],
    items: Vec<Item>,
    order: Vec<u32>,
    keys: Vec<u8>,
    locals: Vec<Local>,
    discs: Discs,
}

impl Default for Laser {
    fn default() -> Self {
        Self::new()
    }
}

impl Laser {
    /// A laser with 680 beams over 240°.
    pub fn new() -> Self {
        let (dy, dx) = (0..SCAN_BEAMS).map(|i| beam_angle(i).sin_cos()).unzip();
        Laser {
            dx,
            dy,
            block_max: [0.0; NBLOCKS],
            items: Vec::new(),
            order: Vec::new(),
            keys: Vec::new(),
            locals: Vec::new(),
            discs: Discs::default(),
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
        let out = &mut out[..SCAN_BEAMS];
        // Beams not cast hold −1 while sweeping: no range is below it, so they are never written,
        // and they never keep a block open. `[from, to]` spans the cast beams.
        let (from, to) = match mask {
            None => {
                out.fill(LASER_RANGE);
                self.block_max.fill(LASER_RANGE);
                (0, SCAN_BEAMS - 1)
            }
            Some(m) => {
                let m = &m[..m.len().min(SCAN_BEAMS)];
                let (Some(from), Some(to)) =
                    (m.iter().position(|&b| b), m.iter().rposition(|&b| b))
                else {
                    out.fill(LASER_RANGE);
                    return LASER_RANGE;
                };
                for (r, &need) in out.iter_mut().zip(m) {
                    *r = select(need, LASER_RANGE, -1.0);
                }
                out[m.len()..].fill(-1.0);
                for (b, bm) in self.block_max.iter_mut().enumerate() {
                    *bm = block_max_of(&out[b * BLOCK..((b + 1) * BLOCK).min(SCAN_BEAMS)]);
                }
                (from, to)
            }
        };
        let frame = Frame::new(o, heading);
        let need = 2 * (geom.segments.len() + geom.circles.len()) + 2;
        if self.items.len() < need {
            self.items.resize(need, Item::default());
        }
        // Every primitive writes its two spans into the next slots and advances past the
        // non-empty ones: no data-dependent branches.
        let mut k = 0;
        let (from_i, to_i) = (from as i32, to as i32);
        let mut inside = false;
        let items = &mut self.items;
        let mut push = |l: &Local| {
            for ((lo, hi), _) in l.spans() {
                let (lo, hi) = (lo.max(from_i), hi.min(to_i));
                items[k] = Item {
                    prim: l.prim,
                    lb: l.lb,
                    lo: lo as u16,
                    hi: hi as u16,
                };
                k += (l.live & (lo <= hi)) as usize;
            }
        };
        for s in &geom.segments {
            push(&Local::segment(&frame, s.a, s.b));
        }
        self.discs.fill(&frame, &geom.circles);
        for i in 0..geom.circles.len() {
            let l = self.discs.local(i);
            inside |= l.inside;
            push(&l);
        }
        if inside {
            // Inside a disc every cast beam reads 0, the disc's range in every direction.
            for r in out.iter_mut() {
                *r = select(*r >= 0.0, 0.0, LASER_RANGE);
            }
            return 0.0;
        }
        self.sort_items(k);
        for &ik in &self.order {
            let it = self.items[ik as usize];
            let (lo, hi) = (it.lo as usize, it.hi as usize);
            let mut b = lo / BLOCK;
            let last = hi / BLOCK;
            while b <= last {
                if self.block_max[b] <= it.lb {
                    b += 1;
                    continue;
                }
                // A run of consecutive open blocks, swept in one pass.
                let first = b;
                while b < last && self.block_max[b + 1] > it.lb {
                    b += 1;
                }
                let s = lo.max(first * BLOCK);
                let e = hi.min(b * BLOCK + BLOCK - 1) + 1;
                sweep(&it.prim, &mut out[s..e], &self.dx[s..e], &self.dy[s..e]);
                for bb in first..=b {
                    let end = ((bb + 1) * BLOCK).min(SCAN_BEAMS);
                    self.block_max[bb] = block_max_of(&out[bb * BLOCK..end]);
                }
                b += 1;
            }
        }
        let mut m = [LASER_RANGE; 4];
        let mut it = out.chunks_exact_mut(4);
        for ch in &mut it {
            for j in 0..4 {
                let r = select(ch[j] < 0.0, LASER_RANGE, ch[j]);
                ch[j] = r;
                m[j] = fmin(r, m[j]);
            }
        }
        for r in it.into_remainder() {
            *r = select(*r < 0.0, LASER_RANGE, *r);
            m[0] = fmin(*r, m[0]);
        }
        fmin(fmin(m[0], m[1]), fmin(m[2], m[3]))
    }

    /// Orders the first `n` queued items near to far by distance bucket (a counting sort:
    /// stable, so the order is a pure function of the inputs; order only affects speed).
    fn sort_items(&mut self, n: usize) {
        let mut start = [0u32; NBUCKETS + 1];
        self.keys.clear();
        for it in &self.items[..n] {
            let k = ((it.lb * (NBUCKETS as f64 / LASER_RANGE)) as usize).min(NBUCKETS - 1);
            self.keys.push(k as u8);
            start[k + 1] += 1;
        }
        for k in 0..NBUCKETS {
            start[k + 1] += start[k];
        }
        self.order.clear();
        self.order.resize(n, 0);
        for (i, &k) in self.keys.iter().enumerate() {
            let slot = &mut start[k as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// The laser minimum over all 680 beams: bit for bit the value [`Laser::scan`] returns
    /// without a mask, while casting only a few beams. Primitives are visited nearest first
    /// until none can beat the running minimum; within one, beams are walked outward from its
    /// nearest point, where the range only grows, and each walk stops once the range exceeds
    /// the minimum (or the beams miss, after which all further ones miss too).
    pub fn scan_min(&mut self, geom: &Geometry, o: P2, heading: f64) -> f64 {
        let frame = Frame::new(o, heading);
        self.locals.clear();
        for s in &geom.segments {
            let l = Local::segment(&frame, s.a, s.b);
            if l.live {
                self.locals.push(l);
            }
        }
        self.discs.fill(&frame, &geom.circles);
        for i in 0..geom.circles.len() {
            let l = self.discs.local(i);
            if l.inside {
                return 0.0;
            }
            if l.live {
                self.locals.push(l);
            }
        }
        let mut m = LASER_RANGE;
        while !self.locals.is_empty() {
            let mut k = 0;
            for (j, l) in self.locals.iter().enumerate() {
                if l.lb < self.locals[k].lb {
                    k = j;
                }
            }
            if self.locals[k].lb >= m {
                break;
            }
            let l = self.locals.swap_remove(k);
            m = self.min_over(&l, m);
        }
        m
    }

    /// `min(m, ranges of l's beams)`, skipping beams that provably cannot go below `m`.
    fn min_over(&self, l: &Local, mut m: f64) -> f64 {
        let t = |i: usize| prim_t(&l.prim, self.dx[i], self.dy[i]);
        let ft = l.foot_angle();
        for ((lo, hi), s) in l.spans() {
            if lo > hi {
                continue;
            }
            let (lo, hi) = (lo as usize, hi as usize);
            if !l.well {
                for i in lo..=hi {
                    m = fmin(t(i), m);
                }
                continue;
            }
            // Beams within 0.01 of the nearest point's (approximate, to 0.002) index are cast
            // outright; beyond them the range grows away from it on both sides. Once a range
            // exceeds `stop`, every further one provably stays at or above `m` after rounding.
            let f = (HALF_FOV - ft - s) * INV_STEP;
            let a = -floor_f(0.01 - f);
            let b = floor_f(f + 0.01);
            let mut stop = m * (1.0 + 8.0 * DIST_SLACK);
            let take = |ti: f64, m: &mut f64, stop: &mut f64| {
                if ti < *m {
                    *m = ti;
                    *stop = ti * (1.0 + 8.0 * DIST_SLACK);
                }
            };
            let mid_lo = fmax(a, lo as f64);
            let mid_hi = fmin(b, hi as f64);
            if mid_lo <= mid_hi {
                for i in mid_lo as usize..=mid_hi as usize {
                    take(t(i), &mut m, &mut stop);
                }
            }
            if a - 1.0 >= lo as f64 {
                for i in (lo..=fmin(a - 1.0, hi as f64) as usize).rev() {
                    let ti = t(i);
                    if ti > stop {
                        break;
                    }
                    take(ti, &mut m, &mut stop);
                }
            }
            if b + 1.0 <= hi as f64 {
                for i in fmax(b + 1.0, lo as f64) as usize..=hi {
                    let ti = t(i);
                    if ti > stop {
                        break;
                    }
                    take(ti, &mut m, &mut stop);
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

    #[test]
    fn beam_geometry() {
        assert!((beam_angle(0) - 2.0 * PI / 3.0).abs() < 1e-15);
        assert!((beam_angle(679) + 2.0 * PI / 3.0).abs() < 1e-12);
        assert_eq!(beam_range(-1e-12, 1e-12), None); // no beam straight ahead (339.5)
        assert_eq!(beam_range(-0.01, 0.01), Some((338, 341)));
    }

    #[test]
    fn wall_ahead_and_mask() {
        let mut g = Geometry::default();
        g.segments.push(Segment {
            a: [2.0, -10.0],
            b: [2.0, 10.0],
        });
        g.circles.push(Circle {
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
