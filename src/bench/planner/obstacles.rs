//! Exact visibility for the planner: whether the robot's body can sweep a segment, every
//! obstacle primitive tested by its exact distance, the candidates found through a bucket index.

use super::flat;
use super::grid::Grid;
use crate::sim::geom::{
    circle_box, point_segment_distance, segment_box, Circle, Geometry, Segment, P2,
};

/// Visits the cells of a regular grid that the segment `a`–`b` touches, in order (a supercover
/// walk: through a corner both side cells are visited); stops early when `visit` returns false
/// and then returns false. Points outside the grid are clamped to its border cells.
fn walk_cells(
    origin: P2,
    h: f64,
    n: [usize; 2],
    a: P2,
    b: P2,
    mut visit: impl FnMut(usize) -> bool,
) -> bool {
    let cell = |p: P2| {
        let c = |v: f64, o: f64, m: usize| {
            let f = ((v - o) / h).floor();
            if f.is_nan() {
                0
            } else {
                (f.max(0.0) as usize).min(m - 1) as i64
            }
        };
        (c(p[0], origin[0], n[0]), c(p[1], origin[1], n[1]))
    };
    let (mut i, mut j) = cell(a);
    let (ie, je) = cell(b);
    let idx = |i: i64, j: i64| j as usize * n[0] + i as usize;
    if !visit(idx(i, j)) {
        return false;
    }
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let sx: i64 = if ie > i { 1 } else { -1 };
    let sy: i64 = if je > j { 1 } else { -1 };
    // Parameter along the segment at which the next vertical / horizontal border is crossed.
    let border = |c: i64, s: i64, o: f64| o + ((c + (s > 0) as i64) as f64) * h;
    let (mut tx, tdx) = if ie != i && dx != 0.0 {
        ((border(i, sx, origin[0]) - a[0]) / dx, h / dx.abs())
    } else {
        (f64::INFINITY, f64::INFINITY)
    };
    let (mut ty, tdy) = if je != j && dy != 0.0 {
        ((border(j, sy, origin[1]) - a[1]) / dy, h / dy.abs())
    } else {
        (f64::INFINITY, f64::INFINITY)
    };
    let tie = 1e-9;
    while i != ie || j != je {
        if j == je || (i != ie && tx < ty - tie) {
            i += sx;
            tx += tdx;
        } else if i == ie || ty < tx - tie {
            j += sy;
            ty += tdy;
        } else {
            if !visit(idx(i + sx, j)) || !visit(idx(i, j + sy)) {
                return false;
            }
            i += sx;
            j += sy;
            tx += tdx;
            ty += tdy;
        }
        if !visit(idx(i, j)) {
            return false;
        }
    }
    true
}

/// The obstacle primitives with a bucket index for exact segment clearance queries.
pub(super) struct Obstacles {
    segments: Vec<Segment>,
    circles: Vec<Circle>,
    origin: P2,
    size: f64,
    n: [usize; 2],
    /// Primitive ids per bucket: `id < segments.len()` is a segment, else a circle.
    buckets: Vec<Vec<u32>>,
    r: f64,
}

impl Obstacles {
    /// Buckets of about `BUCKET` metres; each primitive is listed in every bucket its bounding
    /// box, widened by `r`, overlaps (so a segment within `r` of it crosses such a bucket).
    pub(super) fn new(geom: &Geometry, grid: &Grid, r: f64) -> Obstacles {
        const BUCKET: f64 = 0.3;
        let w = grid.h * grid.nx as f64;
        let hgt = grid.h * grid.ny as f64;
        let size = BUCKET.max(w / 1024.0).max(hgt / 1024.0);
        let n = [
            ((w / size).ceil() as usize).max(1),
            ((hgt / size).ceil() as usize).max(1),
        ];
        let mut o = Obstacles {
            segments: geom.segments().to_vec(),
            circles: geom.circles().to_vec(),
            origin: [grid.x0, grid.y0],
            size,
            n,
            buckets: vec![Vec::new(); n[0] * n[1]],
            r,
        };
        let boxes: Vec<[f64; 4]> = geom
            .segments()
            .iter()
            .map(|s| flat(segment_box(s)))
            .chain(geom.circles().iter().map(|c| flat(circle_box(c))))
            .collect();
        let (x1, y1) = (o.origin[0] + w, o.origin[1] + hgt);
        for (id, bb) in boxes.iter().enumerate() {
            let bb = [bb[0] - r, bb[1] - r, bb[2] + r, bb[3] + r];
            if !bb.iter().all(|x| x.is_finite())
                || bb[2] < o.origin[0]
                || bb[3] < o.origin[1]
                || bb[0] > x1
                || bb[1] > y1
            {
                continue;
            }
            let idx = |v: f64, org: f64, m: usize| {
                (((v - org) / size).floor().max(0.0) as usize).min(m - 1)
            };
            for j in idx(bb[1], o.origin[1], n[1])..=idx(bb[3], o.origin[1], n[1]) {
                for i in idx(bb[0], o.origin[0], n[0])..=idx(bb[2], o.origin[0], n[0]) {
                    o.buckets[j * n[0] + i].push(id as u32);
                }
            }
        }
        o
    }

    /// Whether the body can sweep the segment `a`–`b`: every primitive at least `r` away.
    pub(super) fn segment_clear(&self, a: P2, b: P2) -> bool {
        let ns = self.segments.len();
        walk_cells(self.origin, self.size, self.n, a, b, |k| {
            self.buckets[k].iter().all(|&id| {
                let id = id as usize;
                let d = if id < ns {
                    let s = &self.segments[id];
                    segment_segment_distance(a, b, s.a, s.b)
                } else {
                    let c = &self.circles[id - ns];
                    point_segment_distance(c.c, &Segment { a, b }) - c.r
                };
                d >= self.r
            })
        })
    }
}

/// Distance between segments `a`–`b` and `c`–`d` (0 when they cross or touch).
fn segment_segment_distance(a: P2, b: P2, c: P2, d: P2) -> f64 {
    let cross = |o: P2, p: P2, q: P2| (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
    let (o1, o2) = (cross(a, b, c), cross(a, b, d));
    let (o3, o4) = (cross(c, d, a), cross(c, d, b));
    if ((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0))
        && ((o3 > 0.0 && o4 < 0.0) || (o3 < 0.0 && o4 > 0.0))
    {
        return 0.0;
    }
    // Touching and collinear overlaps put an end point on the other segment: distance 0 below.
    let ab = Segment { a, b };
    let cd = Segment { a: c, b: d };
    point_segment_distance(a, &cd)
        .min(point_segment_distance(b, &cd))
        .min(point_segment_distance(c, &ab))
        .min(point_segment_distance(d, &ab))
}
