//! The planner's grid: which cell centres are far enough from the obstacles to be vertices.

use super::{dist, flat, PlannerParams};
use crate::sim::geom::{circle_box, point_segment_distance, segment_box, Geometry, P2};
use crate::sim::Map;

/// The grid: which cell centres are far enough from the obstacles to be vertices.
pub(super) struct Grid {
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) h: f64,
    pub(super) nx: usize,
    pub(super) ny: usize,
    pub(super) free: Vec<bool>,
}

impl Grid {
    pub(super) fn new(map: &Map, geom: &Geometry, params: &PlannerParams) -> Option<Grid> {
        let [x0, y0, x1, y1] = map.bounds;
        let (w, hgt) = (x1 - x0, y1 - y0);
        if !([x0, y0, x1, y1].iter().all(|x| x.is_finite()) && w > 0.0 && hgt > 0.0) {
            return None;
        }
        let mut h = if params.resolution.is_finite() && params.resolution > 0.0 {
            params.resolution
        } else {
            PlannerParams::default().resolution
        };
        let max_cells = params.max_cells.max(1) as f64;
        if (w / h).ceil() * (hgt / h).ceil() > max_cells {
            h = (w * hgt / max_cells).sqrt() * 1.01;
        }
        let nx = ((w / h).ceil() as usize).max(1);
        let ny = ((hgt / h).ceil() as usize).max(1);
        let mut g = Grid {
            x0,
            y0,
            h,
            nx,
            ny,
            free: vec![true; nx * ny],
        };
        let r = map.robot.body_radius;
        for s in geom.segments() {
            g.paint(flat(segment_box(s)), r, |c| {
                point_segment_distance(c, s) < r
            });
        }
        for c in geom.circles() {
            g.paint(flat(circle_box(c)), r, |p| dist(p, c.c) - c.r < r);
        }
        Some(g)
    }

    /// Marks the cells within `reach` of the box `bb` whose centre satisfies `blocked`.
    fn paint(&mut self, bb: [f64; 4], reach: f64, blocked: impl Fn(P2) -> bool) {
        if !bb.iter().all(|x| x.is_finite()) {
            return;
        }
        let idx =
            |v: f64, o: f64, n: usize| (((v - o) / self.h).floor().max(0.0) as usize).min(n - 1);
        let (i0, i1) = (
            idx(bb[0] - reach, self.x0, self.nx),
            idx(bb[2] + reach, self.x0, self.nx),
        );
        let (j0, j1) = (
            idx(bb[1] - reach, self.y0, self.ny),
            idx(bb[3] + reach, self.y0, self.ny),
        );
        for j in j0..=j1 {
            for i in i0..=i1 {
                let k = j * self.nx + i;
                if self.free[k] && blocked(self.centre(i, j)) {
                    self.free[k] = false;
                }
            }
        }
    }

    pub(super) fn centre(&self, i: usize, j: usize) -> P2 {
        [
            self.x0 + (i as f64 + 0.5) * self.h,
            self.y0 + (j as f64 + 0.5) * self.h,
        ]
    }

    /// The cell containing `p`, which must lie within the bounds (up to half a cell).
    pub(super) fn cell_of(&self, p: P2) -> Option<usize> {
        let fi = ((p[0] - self.x0) / self.h).floor();
        let fj = ((p[1] - self.y0) / self.h).floor();
        if !(fi >= -1.0 && fj >= -1.0) {
            return None;
        }
        let i = (fi.max(0.0) as usize).min(self.nx - 1);
        let j = (fj.max(0.0) as usize).min(self.ny - 1);
        let c = self.centre(i, j);
        ((p[0] - c[0]).abs() <= self.h && (p[1] - c[1]).abs() <= self.h).then_some(j * self.nx + i)
    }

    /// Distance from `p` to cell `k`'s square (0 inside).
    pub(super) fn square_distance(&self, k: usize, p: P2) -> f64 {
        let (i, j) = (k % self.nx, k / self.nx);
        let lo = [self.x0 + i as f64 * self.h, self.y0 + j as f64 * self.h];
        let dx = (lo[0] - p[0]).max(p[0] - lo[0] - self.h).max(0.0);
        let dy = (lo[1] - p[1]).max(p[1] - lo[1] - self.h).max(0.0);
        dx.hypot(dy)
    }
}
