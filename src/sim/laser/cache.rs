//! The laser's pose-independent copy of a geometry: its primitives by coordinate in groups of
//! four (the fill's vector width; discs reordered along a Morton curve so each group's four lie
//! together; a segment group that is a closed polygon, each end point another's start, is marked
//! so the AVX2 fill computes each corner's angle once, and one that is a convex quadrilateral
//! with its orientation, so a scan can drop its back faces), and each group's bounding circle, so a
//! scan can pass over a whole group out of range or outside the cast beams' sector with one
//! cheap test. Rebuilt whenever the geometry's revision differs from the copy's (a number
//! compared at every scan). The order of the primitives never changes a range (every range is
//! a minimum over primitives), only the work.

use super::maths::Frame;
use super::queue::Kind;
use super::LANES;
use crate::inputs::LASER_RANGE;
use crate::sim::geom::{Circle, Geometry, Segment, P2};
use crate::sim::index::{Aabb, BoxGrid};

/// The side of a cell of the groups' grids (m): a scan's 11.2 m square of range meets about
/// 36 of them.
const GROUP_CELL: f64 = 2.0;

/// Slack of a group's bounds, in metres: far above the rounding of the bound itself and of the
/// test in the sensor frame (a few ulp of coordinates within a few metres), so a group that
/// fails the test provably holds no primitive any cast beam can reach.
const BOUND_MARGIN: f64 = 1e-6;

/// Four segments, lane `j` being segment `4·group + j` (a last partial group repeats its last
/// segment in the spare lanes, as the fill computes every lane).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
pub(super) struct SegGroup {
    pub a: [[f64; LANES]; 2],
    pub b: [[f64; LANES]; 2],
    /// Whether every lane's end point `b` is, bit for bit, the start point `a` of a lane of the
    /// group (a closed polygon of four, like a box's walls): then its sensor-frame angle is that
    /// lane's, the same bits, and the AVX2 fill permutes it instead of computing it.
    pub closed: bool,
    /// Where so, lane `j`'s `b` is lane `m`'s `a`, and `perm[2j..2j + 2]` is `[2m, 2m + 1]` (the
    /// 32-bit halves of lane `m`, as `vpermd` takes them).
    pub perm: [i32; 2 * LANES],
    /// In every lane, +1 where the group is one convex quadrilateral whose corners run
    /// counter-clockwise (as a box's do), −1 where they run clockwise, else 0: the sign `σ`
    /// for which `σ·(p × e) > 0` puts the sensor on a face's inner side (see `back_faces`).
    pub side: [f64; LANES],
}

/// Four discs of [`GeomCache::discs`], padded like [`SegGroup`].
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
pub(super) struct DiscGroup {
    pub c: [[f64; LANES]; 2],
    pub r: [f64; LANES],
}

/// Bounding circles of four groups (lane `k` is group `4·entry + k`), so four groups are
/// tested at once. A spare lane of the last entry belongs to no group (nothing reads it).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
pub(super) struct Bounds {
    /// Centre.
    pub c: [[f64; LANES]; 2],
    /// `(5.6 + radius + margin)²`: from at least this far (squared), no primitive of the group
    /// is in range.
    pub far2: [f64; LANES],
    /// `radius + margin`: a group this far beyond a line through the sensor lies wholly on
    /// that side of it.
    pub reach: [f64; LANES],
}

/// The sector of the beams a scan casts, as the two half-planes bounded by its first and last
/// beams' lines: a group at least `reach` outside the first's (left of beam `from`) or the
/// last's (right of beam `to`) is seen by no cast beam; when the sector is wider than a half
/// turn, only a group outside both (in the blind wedge between them) is.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sector {
    /// Directions of the first and the last cast beam, in the sensor frame (the very vectors
    /// the sweep casts).
    pub l: P2,
    pub r: P2,
    /// Wider than a half turn.
    pub wide: bool,
}

impl Sector {
    /// Whether group `k` of `b` may hold a primitive a cast beam reaches from `f` (false only
    /// when provably not; a NaN anywhere keeps it). `Bounds` lane `k` mirrors the AVX2 test's
    /// operations exactly, so both builds cull the same groups.
    #[inline(always)]
    pub fn live(&self, b: &Bounds, k: usize, f: &Frame) -> bool {
        let w = f.local([b.c[0][k], b.c[1][k]]);
        let d2 = w[0] * w[0] + w[1] * w[1];
        let sl = self.l[0] * w[1] - self.l[1] * w[0];
        let sr = self.r[1] * w[0] - self.r[0] * w[1];
        let (ol, or) = (sl >= b.reach[k], sr >= b.reach[k]);
        let outside = if self.wide { ol & or } else { ol | or };
        !((d2 >= b.far2[k]) | outside)
    }
}

/// See the module documentation.
#[derive(Debug, Clone)]
pub(super) struct GeomCache {
    /// The revision of the geometry copied (`None` before the first).
    revision: Option<u64>,
    /// Its segments.
    segs: Vec<Segment>,
    /// The discs in group order.
    pub discs: Vec<Circle>,
    /// The segments by coordinate, four to a group.
    pub seg_groups: Vec<SegGroup>,
    /// The discs by coordinate, four to a group.
    pub disc_groups: Vec<DiscGroup>,
    /// Bounds of the segment groups, four groups an entry.
    pub seg_bounds: Vec<Bounds>,
    /// Bounds of the disc groups, four groups an entry.
    pub disc_bounds: Vec<Bounds>,
    /// Where the geometry is indexed (`Geometry::indexed`), a grid over the segment
    /// groups' bounding circles (item `g` is group `g`), so a scan tests only the entries of
    /// groups near it; elsewhere every entry is tested.
    seg_grid: Option<BoxGrid>,
    /// The same for the disc groups.
    disc_grid: Option<BoxGrid>,
    /// Whether convex quadrilaterals are marked (`SegGroup::side`), so scans drop their back
    /// faces; without it every face is cast (`Culling::back_faces`).
    back_faces: bool,
}

impl GeomCache {
    /// An empty copy, built at the first [`GeomCache::sync`]; `back_faces` as
    /// [`GeomCache`]'s field says.
    pub fn new(back_faces: bool) -> Self {
        GeomCache {
            revision: None,
            segs: Vec::new(),
            discs: Vec::new(),
            seg_groups: Vec::new(),
            disc_groups: Vec::new(),
            seg_bounds: Vec::new(),
            disc_bounds: Vec::new(),
            seg_grid: None,
            disc_grid: None,
            back_faces,
        }
    }

    /// The entries of `kind`'s bounds (four groups each) that hold a group whose bounding
    /// circle may reach within range of a sensor at `o`, in increasing order, into `out`
    /// (`seen` is scratch, one bit an entry): every entry unless `cull` and the geometry has
    /// grids. A group of an entry left out fails the bounds test's range part from `o` (its
    /// circle's box misses the range's), so the groups set up are the same as when every
    /// entry is tested.
    pub fn entries_near(
        &self,
        kind: Kind,
        o: P2,
        cull: bool,
        seen: &mut Vec<u64>,
        out: &mut Vec<u32>,
    ) {
        out.clear();
        let (grid, n) = match kind {
            Kind::Segments => (&self.seg_grid, self.seg_bounds.len()),
            Kind::Discs => (&self.disc_grid, self.disc_bounds.len()),
        };
        let Some(g) = grid.as_ref().filter(|_| cull) else {
            return out.extend(0..n as u32);
        };
        // A bit an entry rather than a sort: the entries come out in order, each once.
        seen.clear();
        seen.resize(n.div_ceil(64), 0);
        let r = LASER_RANGE;
        let (lo, hi) = ([o[0] - r, o[1] - r], [o[0] + r, o[1] + r]);
        g.for_each_in(lo, hi, |gi| {
            let e = gi as usize / LANES;
            seen[e / 64] |= 1 << (e % 64);
        });
        for (w, &bits) in seen.iter().enumerate() {
            let mut b = bits;
            while b != 0 {
                out.push((64 * w) as u32 + b.trailing_zeros());
                b &= b - 1;
            }
        }
    }

    /// Makes the copy match `geom`: rebuilt unless it was built from this very revision (see
    /// [`Geometry::revision`]: equal revisions mean equal primitives).
    #[inline]
    pub fn sync(&mut self, geom: &Geometry) {
        if self.revision != Some(geom.revision()) {
            self.build(geom);
            self.revision = Some(geom.revision());
        }
    }

    /// The segments, in the geometry's order.
    #[inline]
    pub fn segments(&self) -> &[Segment] {
        &self.segs
    }

    fn build(&mut self, geom: &Geometry) {
        self.segs = geom.segments().to_vec();
        self.discs = morton_order(geom.circles());
        self.seg_groups = self
            .segs
            .chunks(LANES)
            .map(|ch| {
                let s = |j: usize| ch[j.min(ch.len() - 1)];
                let bits = |p: P2| p.map(f64::to_bits);
                let from: [Option<usize>; LANES] =
                    std::array::from_fn(|j| (0..LANES).find(|&m| bits(s(m).a) == bits(s(j).b)));
                let side = if self.back_faces {
                    convex_side(ch, &from)
                } else {
                    0.0
                };
                let mut perm = [0; 2 * LANES];
                for (j, m) in from.iter().enumerate() {
                    let m = m.unwrap_or(0) as i32;
                    perm[2 * j] = 2 * m;
                    perm[2 * j + 1] = 2 * m + 1;
                }
                SegGroup {
                    a: [0, 1].map(|k| std::array::from_fn(|j| s(j).a[k])),
                    b: [0, 1].map(|k| std::array::from_fn(|j| s(j).b[k])),
                    closed: from.iter().all(Option::is_some),
                    perm,
                    side: [side; LANES],
                }
            })
            .collect();
        self.disc_groups = self
            .discs
            .chunks(LANES)
            .map(|ch| {
                let d = |j: usize| ch[j.min(ch.len() - 1)];
                DiscGroup {
                    c: [0, 1].map(|k| std::array::from_fn(|j| d(j).c[k])),
                    r: std::array::from_fn(|j| d(j).r),
                }
            })
            .collect();
        let seg_discs = |ch: &[Segment]| -> Vec<(P2, f64)> {
            ch.iter().flat_map(|s| [(s.a, 0.0), (s.b, 0.0)]).collect()
        };
        self.seg_bounds = bounds(self.segs.chunks(LANES).map(seg_discs));
        self.disc_bounds = bounds(
            self.discs
                .chunks(LANES)
                .map(|ch| ch.iter().map(|c| (c.c, c.r)).collect()),
        );
        let indexed = geom.indexed();
        self.seg_grid = indexed.then(|| group_grid(&self.seg_bounds, self.seg_groups.len()));
        self.disc_grid = indexed.then(|| group_grid(&self.disc_bounds, self.disc_groups.len()));
    }
}

/// A grid over the bounding circles of the first `n` groups of `b` (a circle's box: its
/// centre ± its reach; a NaN bound, which never culls, is in every answer).
fn group_grid(b: &[Bounds], n: usize) -> BoxGrid {
    let boxes: Vec<Aabb> = (0..n)
        .map(|g| {
            let (e, j) = (&b[g / LANES], g % LANES);
            let (c, r) = ([e.c[0][j], e.c[1][j]], e.reach[j]);
            ([c[0] - r, c[1] - r], [c[0] + r, c[1] + r])
        })
        .collect();
    BoxGrid::new(&boxes, GROUP_CELL)
}

/// `σ` of four segments (in group order, with `next[j]` the segment starting where segment `j`
/// ends): ±1 when they are one cycle through all four that turns the same way, by a margin, at
/// every corner (a convex quadrilateral; `σ` = +1 counter-clockwise), else 0.
fn convex_side(ch: &[Segment], next: &[Option<usize>; LANES]) -> f64 {
    if ch.len() != LANES {
        return 0.0;
    }
    let (mut j, mut seen, mut turns) = (0, 0u32, [0.0; LANES]);
    for t in &mut turns {
        let Some(n) = next[j] else { return 0.0 };
        let e = |s: &Segment| [s.b[0] - s.a[0], s.b[1] - s.a[1]];
        let (u, v) = (e(&ch[j]), e(&ch[n]));
        // Far above the rounding of the cross product, so its sign is the exact one.
        let margin = 1e-9 * u[0].hypot(u[1]) * v[0].hypot(v[1]);
        let c = u[0] * v[1] - u[1] * v[0];
        *t = if c > margin {
            1.0
        } else if c < -margin {
            -1.0
        } else {
            0.0
        };
        seen |= 1 << n;
        j = n;
    }
    let one_cycle = j == 0 && seen == 0b1111;
    if one_cycle && turns.iter().all(|&t| t == turns[0]) {
        turns[0]
    } else {
        0.0
    }
}

/// The discs sorted along a Morton curve of their centres (a 2¹⁶ grid over their bounding box;
/// ties by index, so the order is deterministic), so groups of four are compact.
fn morton_order(circles: &[Circle]) -> Vec<Circle> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for c in circles {
        for k in 0..2 {
            lo[k] = lo[k].min(c.c[k]);
            hi[k] = hi[k].max(c.c[k]);
        }
    }
    let cell = |v: f64, k: usize| -> u32 {
        let span = hi[k] - lo[k];
        if span > 0.0 && span.is_finite() && v.is_finite() {
            (((v - lo[k]) / span) * 65535.0).clamp(0.0, 65535.0) as u32
        } else {
            0
        }
    };
    let spread = |mut x: u32| {
        x &= 0xffff;
        x = (x | (x << 8)) & 0x00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333;
        (x | (x << 1)) & 0x5555_5555
    };
    let mut order: Vec<(u32, usize)> = circles
        .iter()
        .enumerate()
        .map(|(i, c)| (spread(cell(c.c[0], 0)) | (spread(cell(c.c[1], 1)) << 1), i))
        .collect();
    order.sort_unstable();
    order.iter().map(|&(_, i)| circles[i]).collect()
}

/// The bounds of groups given as discs (centre, radius; a segment as its two end points, whose
/// hull it lies in), four groups an entry.
fn bounds(groups: impl Iterator<Item = Vec<(P2, f64)>>) -> Vec<Bounds> {
    let one = |g: &[(P2, f64)]| -> (P2, f64) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (c, _) in g {
            for k in 0..2 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let mut radius = 0.0;
        for (c, r) in g {
            let d = (c[0] - centre[0]).hypot(c[1] - centre[1]) + r;
            // Not `f64::max`: a NaN must propagate.
            radius = if d > radius || d.is_nan() { d } else { radius };
        }
        // Relative slack for the rounding of the radius itself, and for the test's rounding,
        // which grows with the distance from the sensor (at most 5.6 m plus the radius there).
        let reach = radius * (1.0 + 1e-9) + BOUND_MARGIN;
        // Infinite bounds could still cull (∞ ≥ ∞), so they become NaN, which never does.
        let finite = centre[0].is_finite() && centre[1].is_finite() && reach.is_finite();
        if finite {
            (centre, reach)
        } else {
            ([f64::NAN; 2], f64::NAN)
        }
    };
    let all: Vec<(P2, f64)> = groups.map(|g| one(&g)).collect();
    all.chunks(LANES)
        .map(|ch| {
            let mut b = Bounds::default();
            for (k, &(c, reach)) in ch.iter().enumerate() {
                b.c[0][k] = c[0];
                b.c[1][k] = c[1];
                let far = LASER_RANGE + reach;
                b.far2[k] = far * far;
                b.reach[k] = reach;
            }
            b
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The groups `GeomCache` builds from `segs`, by their `side`.
    fn sides(segs: Vec<Segment>) -> Vec<f64> {
        let mut geom = Geometry::default();
        *geom.segments_mut() = segs;
        let mut c = GeomCache::new(true);
        c.sync(&geom);
        c.seg_groups.iter().map(|g| g.side[0]).collect()
    }

    fn polygon(pts: &[P2]) -> Vec<Segment> {
        let n = pts.len();
        (0..n)
            .map(|i| Segment {
                a: pts[i],
                b: pts[(i + 1) % n],
            })
            .collect()
    }

    /// A convex quadrilateral gets its orientation in any segment order; anything else, none.
    #[test]
    fn only_convex_quadrilaterals_get_a_side() {
        let sq = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
        let ccw = polygon(&sq);
        assert_eq!(sides(ccw.clone()), [1.0]);
        let mut cw = sq;
        cw.reverse();
        assert_eq!(sides(polygon(&cw)), [-1.0]);
        // The cycle is followed, whatever order the segments come in.
        let mut shuffled = ccw.clone();
        shuffled.swap(0, 2);
        assert_eq!(sides(shuffled), [1.0]);
        let rotated = super::super::super::geom::box_corners([3.0, -1.0], [0.05, 2.0], 0.7);
        assert_eq!(sides(polygon(&rotated)), [1.0]);
        // A dart (one reflex corner), a bow tie, a flat quadrilateral.
        let dart = [[0.0, 0.0], [2.0, 1.0], [0.0, 2.0], [0.5, 1.0]];
        assert_eq!(sides(polygon(&dart)), [0.0]);
        let bow = [[0.0, 0.0], [2.0, 1.0], [2.0, 0.0], [0.0, 1.0]];
        assert_eq!(sides(polygon(&bow)), [0.0]);
        let flat = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1e-12]];
        assert_eq!(sides(polygon(&flat)), [0.0]);
        // Two segments there and back, twice: closed, but not one cycle.
        let s = |a: P2, b: P2| Segment { a, b };
        let pairs = vec![
            s([0.0, 0.0], [1.0, 0.0]),
            s([1.0, 0.0], [0.0, 0.0]),
            s([0.0, 1.0], [1.0, 1.0]),
            s([1.0, 1.0], [0.0, 1.0]),
        ];
        assert_eq!(sides(pairs), [0.0]);
        // A triangle (its group is padded with its last edge), an open polyline, a NaN corner.
        let tri = polygon(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(sides(tri), [0.0]);
        let mut open = ccw.clone();
        open[3].b = [0.0, 0.5];
        assert_eq!(sides(open), [0.0]);
        let nan = polygon(&[[0.0, 0.0], [2.0, 0.0], [f64::NAN, 1.0], [0.0, 1.0]]);
        assert_eq!(sides(nan), [0.0]);
        // Groups follow the segment order: a box after a triangle straddles two groups.
        let mut mixed = polygon(&[[5.0, 5.0], [6.0, 5.0], [5.0, 6.0]]);
        mixed.extend(ccw.clone());
        assert_eq!(sides(mixed), [0.0, 0.0]);
        let mut two = ccw;
        two.extend(polygon(&cw));
        assert_eq!(sides(two), [1.0, -1.0]);
    }
}
