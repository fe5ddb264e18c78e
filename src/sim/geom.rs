//! Obstacle geometry: maps flattened into segments and circles, exact distance and ray queries.

use super::index::{Aabb, BoxGrid};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, OnceLock};

/// A 2D point or vector.
pub type P2 = [f64; 2];

/// A line segment obstacle primitive (an edge of a box or polygon, a wall piece).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// First end point.
    pub a: P2,
    /// Second end point.
    pub b: P2,
}

/// A circular (disc) obstacle primitive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    /// Centre.
    pub c: P2,
    /// Radius (> 0).
    pub r: f64,
}

/// All obstacles of a map as primitives; the solid polygons are kept for inside tests.
///
/// The fields are private so that every change goes through `&mut self`, which gives the
/// geometry a fresh [`Geometry::revision`]: a laser keeps a copy of the geometry it last
/// scanned and tells whether it is still current by that number alone, instead of comparing
/// kilobytes of primitives at every scan.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Every straight edge (box and polygon edges, walls, border walls).
    segments: Vec<Segment>,
    /// Every disc.
    circles: Vec<Circle>,
    /// Closed solid polygons (boxes and polygons), for "is this point inside an obstacle".
    solids: Vec<Vec<P2>>,
    /// See [`Geometry::revision`].
    revision: u64,
    /// See [`Geometry::index`]; built at the first query, dropped at every change.
    index: OnceLock<Option<Arc<PrimIndex>>>,
    /// When the geometry has an index.
    indexing: Indexing,
}

/// When a geometry builds a spatial index ([`Geometry::index`]) and the laser grids over it.
/// The answers are the same bits either way; only the time differs, so this is for
/// measurement and for the tests that check that.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Indexing {
    /// Above [`INDEXED_FROM`] primitives.
    #[default]
    Auto,
    /// Whatever the number of primitives.
    Always,
    /// Never: every query passes over every primitive.
    Never,
}

/// Worlds of more primitives than this get a spatial index ([`Geometry::index`], with
/// [`Indexing::Auto`]): below it, a
/// pass over every primitive costs less than the cells (BARN's worlds, 190–370 primitives,
/// run as fast either way; `cargo bench --bench scaling`).
pub const INDEXED_FROM: usize = 512;

/// The smallest cell of a geometry's index (m): about the reach of a collision query.
const INDEX_CELL: f64 = 0.25;

/// A geometry's spatial index: item `k` is segment `k` for `k` below the number of segments,
/// else disc `k − segments`.
#[derive(Debug)]
pub struct PrimIndex {
    grid: BoxGrid,
    segments: u32,
}

/// A primitive of a [`PrimIndex`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prim {
    Segment(usize),
    Circle(usize),
}

impl PrimIndex {
    fn new(segments: &[Segment], circles: &[Circle]) -> PrimIndex {
        let boxes: Vec<Aabb> = segments
            .iter()
            .map(segment_box)
            .chain(circles.iter().map(circle_box))
            .collect();
        PrimIndex {
            grid: BoxGrid::new(&boxes, INDEX_CELL),
            segments: segments.len() as u32,
        }
    }

    /// The grid over the primitives' boxes.
    #[inline]
    pub fn grid(&self) -> &BoxGrid {
        &self.grid
    }

    /// Which primitive item `k` is.
    #[inline]
    pub fn prim(&self, k: u32) -> Prim {
        if k < self.segments {
            Prim::Segment(k as usize)
        } else {
            Prim::Circle((k - self.segments) as usize)
        }
    }
}

/// The bounding box of a segment.
pub fn segment_box(s: &Segment) -> Aabb {
    (
        [s.a[0].min(s.b[0]), s.a[1].min(s.b[1])],
        [s.a[0].max(s.b[0]), s.a[1].max(s.b[1])],
    )
}

/// The bounding box of a disc.
pub fn circle_box(c: &Circle) -> Aabb {
    ([c.c[0] - c.r, c.c[1] - c.r], [c.c[0] + c.r, c.c[1] + c.r])
}

/// A revision no geometry has had (process-wide, so no two geometries share one unless one
/// is a clone of the other and neither changed since).
fn fresh_revision() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

impl Default for Geometry {
    fn default() -> Self {
        Geometry {
            segments: Vec::new(),
            circles: Vec::new(),
            solids: Vec::new(),
            revision: fresh_revision(),
            index: OnceLock::new(),
            indexing: Indexing::Auto,
        }
    }
}

/// Equal primitives and solids (whatever the revisions).
impl PartialEq for Geometry {
    fn eq(&self, other: &Self) -> bool {
        self.segments == other.segments
            && self.circles == other.circles
            && self.solids == other.solids
    }
}

#[inline]
pub(crate) fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
#[inline]
pub(crate) fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
#[inline]
pub(crate) fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
#[inline]
pub(crate) fn norm(a: P2) -> f64 {
    a[0].hypot(a[1])
}

/// Distance from point `p` to segment `s`.
#[inline]
pub fn point_segment_distance(p: P2, s: &Segment) -> f64 {
    norm(segment_offset(p, s))
}

/// `p` less the nearest point of `s` to it: the vector whose [`norm`] is
/// [`point_segment_distance`].
#[inline]
pub(crate) fn segment_offset(p: P2, s: &Segment) -> P2 {
    let e = sub(s.b, s.a);
    let w = sub(p, s.a);
    let ee = dot(e, e);
    let t = if ee > 0.0 {
        (dot(w, e) / ee).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [s.a[0] + t * e[0], s.a[1] + t * e[1]];
    sub(p, q)
}

/// A lower bound of [`norm`]`(a)` (`hypot`, within an ulp of the true length) for the price of
/// a square root: `sqrt(x² + y²)` is within a few ulp of the length where the squares neither
/// overflow nor leave the normal range, so 1e-12 less is below `norm`; elsewhere 0. Culling by
/// it never drops a distance that could matter.
#[inline]
pub(crate) fn norm_lower_bound(a: P2) -> f64 {
    let s = (a[0] * a[0] + a[1] * a[1]).sqrt();
    if s.is_finite() && s > 1e-150 {
        s * (1.0 - 1e-12)
    } else {
        0.0
    }
}

/// Distance from point `p` to the disc `c` (0 inside).
#[inline]
pub fn point_circle_distance(p: P2, c: &Circle) -> f64 {
    (norm(sub(p, c.c)) - c.r).max(0.0)
}

/// Exact ray–segment intersection: distance along the unit direction `d` from `o`, if it hits.
#[inline]
pub fn ray_segment(o: P2, d: P2, s: &Segment) -> Option<f64> {
    let e = sub(s.b, s.a);
    let den = cross(d, e);
    let w = sub(s.a, o);
    if den == 0.0 {
        // Parallel: only a collinear overlap hits; the nearest point of the segment ahead.
        if cross(w, d) != 0.0 {
            return None;
        }
        let ta = dot(w, d);
        let tb = dot(sub(s.b, o), d);
        let (lo, hi) = if ta < tb { (ta, tb) } else { (tb, ta) };
        if hi < 0.0 {
            return None;
        }
        return Some(lo.max(0.0));
    }
    let t = cross(w, e) / den;
    let u = cross(w, d) / den;
    if t >= 0.0 && (0.0..=1.0).contains(&u) {
        Some(t)
    } else {
        None
    }
}

/// Exact ray–disc intersection; a ray starting inside the disc returns 0.
#[inline]
pub fn ray_circle(o: P2, d: P2, c: &Circle) -> Option<f64> {
    let w = sub(c.c, o);
    let b = dot(w, d);
    let cc = dot(w, w) - c.r * c.r;
    if cc <= 0.0 {
        return Some(0.0);
    }
    if b <= 0.0 {
        return None;
    }
    let disc = b * b - cc;
    if disc < 0.0 {
        return None;
    }
    // Stable smaller root: cc / (b + sqrt(disc)).
    Some(cc / (b + disc.sqrt()))
}

/// Is `p` inside the closed polygon `poly` (even–odd rule)?
pub fn point_in_polygon(p: P2, poly: &[P2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Signed area of a polygon (positive counter-clockwise).
pub fn polygon_area(poly: &[P2]) -> f64 {
    let n = poly.len();
    let mut a = 0.0;
    for i in 0..n {
        a += cross(poly[i], poly[(i + 1) % n]);
    }
    0.5 * a
}

/// The four corners of a rotated box, counter-clockwise.
pub fn box_corners(center: P2, size: P2, angle: f64) -> [P2; 4] {
    let (s, c) = angle.sin_cos();
    let hx = 0.5 * size[0];
    let hy = 0.5 * size[1];
    let mut out = [[0.0; 2]; 4];
    for (k, (sx, sy)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        let lx = sx * hx;
        let ly = sy * hy;
        out[k] = [center[0] + c * lx - s * ly, center[1] + s * lx + c * ly];
    }
    out
}

impl Geometry {
    /// The straight edges.
    #[inline]
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The discs.
    #[inline]
    pub fn circles(&self) -> &[Circle] {
        &self.circles
    }

    /// The solid polygons.
    #[inline]
    pub fn solids(&self) -> &[Vec<P2>] {
        &self.solids
    }

    /// The straight edges, to change (which gives the geometry a fresh revision).
    pub fn segments_mut(&mut self) -> &mut Vec<Segment> {
        self.changed();
        &mut self.segments
    }

    /// The discs, to change (which gives the geometry a fresh revision).
    pub fn circles_mut(&mut self) -> &mut Vec<Circle> {
        self.changed();
        &mut self.circles
    }

    /// A fresh revision, and no index until the next query.
    fn changed(&mut self) {
        self.revision = fresh_revision();
        self.index = OnceLock::new();
    }

    /// The spatial index of the primitives, built at the first call after a change; `None` in
    /// a world of at most [`INDEXED_FROM`] primitives, where a pass over all of them is
    /// cheaper. A query through it visits the primitives its cells cannot rule out and applies
    /// the same tests to them, so it answers bit for bit what the pass over all would.
    pub fn index(&self) -> Option<&PrimIndex> {
        self.index
            .get_or_init(|| {
                self.indexed()
                    .then(|| Arc::new(PrimIndex::new(&self.segments, &self.circles)))
            })
            .as_deref()
    }

    /// When the geometry has an index.
    pub fn indexing(&self) -> Indexing {
        self.indexing
    }

    /// Whether queries go through an index (see [`Indexing`]).
    pub fn indexed(&self) -> bool {
        match self.indexing {
            Indexing::Auto => self.segments.len() + self.circles.len() > INDEXED_FROM,
            Indexing::Always => true,
            Indexing::Never => false,
        }
    }

    /// Sets when the geometry has an index (a fresh revision, so a laser rebuilds its copy).
    pub fn set_indexing(&mut self, indexing: Indexing) {
        self.changed();
        self.indexing = indexing;
    }

    /// A number that changes whenever the geometry does: two geometries with the same revision
    /// hold the same primitives and solids (one is a clone of the other, and neither changed
    /// since). Every `&mut self` method takes a fresh one.
    #[inline]
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Adds a closed solid polygon: its edges and its solid shape.
    pub fn add_polygon(&mut self, pts: &[P2]) {
        self.changed();
        let n = pts.len();
        for i in 0..n {
            self.segments.push(Segment {
                a: pts[i],
                b: pts[(i + 1) % n],
            });
        }
        self.solids.push(pts.to_vec());
    }

    /// Adds an open polyline (a thin wall).
    pub fn add_polyline(&mut self, pts: &[P2]) {
        self.changed();
        for w in pts.windows(2) {
            self.segments.push(Segment { a: w[0], b: w[1] });
        }
    }

    /// Distance from `p` to the nearest obstacle surface (0 inside a solid or a disc);
    /// `f64::INFINITY` for an empty world.
    pub fn distance(&self, p: P2) -> f64 {
        let mut d = f64::INFINITY;
        for s in &self.segments {
            d = d.min(point_segment_distance(p, s));
        }
        for c in &self.circles {
            d = d.min(point_circle_distance(p, c));
        }
        if d > 0.0 && self.inside_solid(p) {
            return 0.0;
        }
        d
    }

    /// Is `p` strictly inside a solid polygon or a disc?
    pub fn inside_solid(&self, p: P2) -> bool {
        self.circles.iter().any(|c| norm(sub(p, c.c)) < c.r) || self.inside_polygon(p)
    }

    /// Whether `p` is strictly inside a solid polygon (the polygon half of `inside_solid`).
    pub fn inside_polygon(&self, p: P2) -> bool {
        self.solids.iter().any(|poly| point_in_polygon(p, poly))
    }

    /// Reference ray cast: brute force over every primitive, exact in f64; `max` if no return.
    pub fn ray_cast(&self, o: P2, d: P2, max: f64) -> f64 {
        let mut best = max;
        for s in &self.segments {
            if let Some(t) = ray_segment(o, d, s) {
                best = best.min(t);
            }
        }
        for c in &self.circles {
            if let Some(t) = ray_circle(o, d, c) {
                best = best.min(t);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_segment_basic() {
        let s = Segment {
            a: [2.0, -1.0],
            b: [2.0, 1.0],
        };
        assert_eq!(ray_segment([0.0, 0.0], [1.0, 0.0], &s), Some(2.0));
        assert_eq!(ray_segment([0.0, 0.0], [-1.0, 0.0], &s), None);
        // Grazing the end point exactly.
        let d = [2.0 / 5f64.sqrt(), 1.0 / 5f64.sqrt()];
        let t = ray_segment([0.0, 0.0], d, &s).unwrap();
        assert!((t - 5f64.sqrt()).abs() < 1e-12);
        // Collinear.
        let s2 = Segment {
            a: [3.0, 0.0],
            b: [5.0, 0.0],
        };
        assert_eq!(ray_segment([0.0, 0.0], [1.0, 0.0], &s2), Some(3.0));
    }

    #[test]
    fn ray_circle_basic() {
        let c = Circle {
            c: [3.0, 0.0],
            r: 1.0,
        };
        assert!((ray_circle([0.0, 0.0], [1.0, 0.0], &c).unwrap() - 2.0).abs() < 1e-15);
        assert_eq!(ray_circle([0.0, 0.0], [0.0, 1.0], &c), None);
        assert_eq!(ray_circle([3.0, 0.5], [0.0, 1.0], &c), Some(0.0));
    }

    #[test]
    fn polygon_tests() {
        let sq = box_corners([0.0, 0.0], [2.0, 2.0], 0.0);
        assert!(point_in_polygon([0.5, 0.5], &sq));
        assert!(!point_in_polygon([1.5, 0.5], &sq));
        assert!((polygon_area(&sq) - 4.0).abs() < 1e-12);
    }
}
