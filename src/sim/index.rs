//! A uniform grid over axis-aligned boxes: the spatial index that lets a query about one place
//! (the nearest obstacle, the obstacles within a reach, the laser's primitives within range)
//! visit the few items near it instead of every item of the world.
//!
//! # Why a uniform grid
//!
//! gpc's worlds are fields of small obstacles of similar size at a roughly even density
//! (generated clutter, BARN's cylinders, a map_server image's boxes), with a few long walls.
//! A grid whose cell holds about one item is built in one counting pass, answers a box query
//! with a few cell lookups and no tree walk, and its cost does not depend on the order items
//! were added. A BVH would pay off on worlds whose items differ in size by orders of
//! magnitude, which gpc does not make; it was not tried.
//!
//! # The invariant
//!
//! Every query is conservative: an item is left out only when its box provably does not meet
//! the query's (with a slack far above the rounding of cell coordinates), and an item whose
//! box is not finite is in every answer. The callers then apply the very tests they apply
//! without an index, to fewer items, so their results are bit for bit the same.

use std::ops::Range;

/// A point (m).
type P2 = [f64; 2];

/// An axis-aligned box: lower and upper corner.
pub type Aabb = (P2, P2);

/// Slack (m) added to every query box and cell bound: far above the rounding of a coordinate
/// of a world up to 1000 m (about 1e-13 m), so rounding cannot drop an item.
pub const SLACK: f64 = 1e-6;

/// Cells per side at most, so a grid of few items over a large world stays small.
const MAX_SIDE_CELLS: usize = 4096;

/// The grid: cell `(i, j)` (row-major, `i` along x) holds the items whose boxes meet it, in
/// increasing order; an item may be in several cells.
#[derive(Debug, Clone)]
pub struct BoxGrid {
    /// The lower corner of cell (0, 0).
    origin: P2,
    /// The upper corner of the last cell: the extent of the items' boxes.
    top: P2,
    /// The side of a cell (m).
    cell: f64,
    /// Cells along x and y.
    n: [usize; 2],
    /// Cell `k`'s items are `items[start[k]..start[k + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
    /// Items whose boxes are not finite: part of every answer.
    unbounded: Vec<u32>,
}

impl BoxGrid {
    /// A grid over `boxes` (item `k` is `boxes[k]`) whose cells have side `cell`, or larger
    /// where the extent would otherwise need more than 4096 cells a side or about four cells
    /// an item.
    pub fn new(boxes: &[Aabb], cell: f64) -> BoxGrid {
        let finite = |b: &Aabb| b.0.iter().chain(&b.1).all(|x| x.is_finite());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for b in boxes.iter().filter(|b| finite(b)) {
            for k in 0..2 {
                lo[k] = lo[k].min(b.0[k]);
                hi[k] = hi[k].max(b.1[k]);
            }
        }
        if lo[0] > hi[0] {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        let span = [hi[0] - lo[0], hi[1] - lo[1]];
        let most = 4.0 * boxes.len() as f64 + 16.0;
        let cell = cell
            .max(span[0].max(span[1]) / MAX_SIDE_CELLS as f64)
            .max((span[0] * span[1] / most).sqrt())
            .max(1e-3);
        let n = span.map(|s| ((s / cell).floor() as usize + 1).min(MAX_SIDE_CELLS));
        let mut g = BoxGrid {
            origin: lo,
            top: hi,
            cell,
            n,
            start: vec![0; n[0] * n[1] + 1],
            items: Vec::new(),
            unbounded: Vec::new(),
        };
        g.fill(boxes, finite);
        g
    }

    /// Puts every item in the cells its box meets: counted first, then placed (a CSR layout).
    fn fill(&mut self, boxes: &[Aabb], finite: impl Fn(&Aabb) -> bool) {
        let mut cells: Vec<[Range<usize>; 2]> = Vec::with_capacity(boxes.len());
        for (k, b) in boxes.iter().enumerate() {
            if !finite(b) {
                self.unbounded.push(k as u32);
                cells.push([0..0, 0..0]);
                continue;
            }
            let r = self.cells(b.0, b.1);
            for j in r[1].clone() {
                for i in r[0].clone() {
                    self.start[j * self.n[0] + i + 1] += 1;
                }
            }
            cells.push(r);
        }
        for k in 1..self.start.len() {
            self.start[k] += self.start[k - 1];
        }
        let mut at = self.start.clone();
        self.items = vec![0; *self.start.last().unwrap_or(&0) as usize];
        for (k, r) in cells.iter().enumerate() {
            for j in r[1].clone() {
                for i in r[0].clone() {
                    let c = &mut at[j * self.n[0] + i];
                    self.items[*c as usize] = k as u32;
                    *c += 1;
                }
            }
        }
    }

    /// The cell index along `axis` of coordinate `x`, clamped to the grid.
    #[inline]
    fn coord(&self, axis: usize, x: f64) -> usize {
        let t = ((x - self.origin[axis]) / self.cell).floor();
        // A NaN or a coordinate below the grid gives cell 0 (`as` saturates).
        (t.max(0.0) as usize).min(self.n[axis] - 1)
    }

    /// The columns and rows of the cells the box `[lo, hi]` (widened by [`SLACK`]) meets,
    /// clamped to the grid.
    #[inline]
    pub fn cells(&self, lo: P2, hi: P2) -> [Range<usize>; 2] {
        std::array::from_fn(|k| self.coord(k, lo[k] - SLACK)..self.coord(k, hi[k] + SLACK) + 1)
    }

    /// The items of cell `(i, j)`, in increasing order.
    #[inline]
    pub fn cell_items(&self, i: usize, j: usize) -> &[u32] {
        let k = j * self.n[0] + i;
        &self.items[self.start[k] as usize..self.start[k + 1] as usize]
    }

    /// The items in every answer (their boxes are not finite).
    #[inline]
    pub fn unbounded(&self) -> &[u32] {
        &self.unbounded
    }

    /// Calls `f` with every item whose box may meet `[lo, hi]`: the items of the cells it
    /// meets (an item once per cell) and the unbounded ones.
    #[inline]
    pub fn for_each_in(&self, lo: P2, hi: P2, mut f: impl FnMut(u32)) {
        self.unbounded.iter().for_each(|&k| f(k));
        let misses = (0..2).any(|k| hi[k] + SLACK < self.origin[k] || lo[k] - SLACK > self.top[k]);
        if misses || self.items.is_empty() {
            return;
        }
        let [ci, cj] = self.cells(lo, hi);
        for j in cj {
            for i in ci.clone() {
                self.cell_items(i, j).iter().for_each(|&k| f(k));
            }
        }
    }

    /// The smallest of `d` and of `eval` over the items near `p`, visiting cells in rings of
    /// growing distance and stopping once no item of a farther ring can be nearer than the
    /// minimum so far. `eval(k, d)` returns `min(d, item k's distance)`, where an item's
    /// distance is never below the distance from `p` to its box (less rounding).
    pub fn nearest(&self, p: P2, mut d: f64, mut eval: impl FnMut(u32, f64) -> f64) -> f64 {
        for &k in &self.unbounded {
            d = eval(k, d);
        }
        // `p` clamped into the extent is no farther from any point of it than `p` (the
        // projection onto a convex set), so ring `r` of its cell is at least `(r − 1)` cells
        // from `p`.
        let c = [0, 1].map(|k| self.coord(k, p[k]));
        let rings = (0..2)
            .map(|k| c[k].max(self.n[k] - 1 - c[k]))
            .max()
            .unwrap_or(0);
        for r in 0..=rings {
            if r > 0 && (r - 1) as f64 * self.cell > d + SLACK {
                break;
            }
            self.ring(c, r, |i, j| {
                if self.box_distance(p, i, j) <= d + SLACK {
                    for &k in self.cell_items(i, j) {
                        d = eval(k, d);
                    }
                }
            });
        }
        d
    }

    /// Calls `f` on every cell of the grid at Chebyshev distance `r` from cell `c`.
    #[inline]
    fn ring(&self, c: [usize; 2], r: usize, mut f: impl FnMut(usize, usize)) {
        let (ci, cj, r) = (c[0] as isize, c[1] as isize, r as isize);
        let mut visit = |i: isize, j: isize| {
            if i >= 0 && j >= 0 && (i as usize) < self.n[0] && (j as usize) < self.n[1] {
                f(i as usize, j as usize);
            }
        };
        if r == 0 {
            return visit(ci, cj);
        }
        for i in ci - r..=ci + r {
            visit(i, cj - r);
            visit(i, cj + r);
        }
        for j in cj - r + 1..cj + r {
            visit(ci - r, j);
            visit(ci + r, j);
        }
    }

    /// The distance from `p` to cell `(i, j)` (0 inside it); the last row and column reach to
    /// the extent's upper corner.
    #[inline]
    fn box_distance(&self, p: P2, i: usize, j: usize) -> f64 {
        let gap = |k: usize, c: usize| {
            let lo = self.origin[k] + c as f64 * self.cell;
            let hi = if c + 1 == self.n[k] {
                self.top[k].max(lo + self.cell)
            } else {
                lo + self.cell
            };
            (lo - p[k]).max(p[k] - hi).max(0.0)
        };
        gap(0, i).hypot(gap(1, j))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn boxes_of(pts: &[(f64, f64, f64)]) -> Vec<Aabb> {
        pts.iter()
            .map(|&(x, y, r)| ([x - r, y - r], [x + r, y + r]))
            .collect()
    }

    /// The distance from `p` to box `b` (0 inside).
    fn dist(p: P2, b: &Aabb) -> f64 {
        let g = |k: usize| (b.0[k] - p[k]).max(p[k] - b.1[k]).max(0.0);
        g(0).hypot(g(1))
    }

    proptest! {
        #[test]
        fn box_queries_keep_every_meeting_item(
            pts in prop::collection::vec((-50.0..50.0f64, -50.0..50.0f64, 0.0..3.0f64), 0..200),
            q in (-60.0..60.0f64, -60.0..60.0f64, 0.0..8.0f64),
            cell in 0.1..10.0f64,
        ) {
            let b = boxes_of(&pts);
            let g = BoxGrid::new(&b, cell);
            let mut got = vec![false; b.len()];
            let (lo, hi) = ([q.0 - q.2, q.1 - q.2], [q.0 + q.2, q.1 + q.2]);
            g.for_each_in(lo, hi, |k| got[k as usize] = true);
            for (k, bk) in b.iter().enumerate() {
                let meets = bk.0[0] <= hi[0] && bk.1[0] >= lo[0] && bk.0[1] <= hi[1] && bk.1[1] >= lo[1];
                prop_assert!(!meets || got[k], "item {k} {bk:?} missing from {lo:?}..{hi:?}");
            }
        }

        #[test]
        fn nearest_is_the_minimum_over_every_item(
            pts in prop::collection::vec((-50.0..50.0f64, -50.0..50.0f64, 0.0..3.0f64), 1..200),
            p in (-80.0..80.0f64, -80.0..80.0f64),
            cell in 0.1..10.0f64,
        ) {
            let b = boxes_of(&pts);
            let g = BoxGrid::new(&b, cell);
            let p = [p.0, p.1];
            let all = b.iter().map(|bk| dist(p, bk)).fold(f64::INFINITY, f64::min);
            let got = g.nearest(p, f64::INFINITY, |k, d| d.min(dist(p, &b[k as usize])));
            prop_assert_eq!(got.to_bits(), all.to_bits());
        }
    }

    #[test]
    fn unbounded_items_are_in_every_answer() {
        let mut b = boxes_of(&[(0.0, 0.0, 1.0), (10.0, 10.0, 1.0)]);
        b.push(([f64::NEG_INFINITY, 0.0], [0.0, 0.0]));
        b.push(([f64::NAN, 0.0], [0.0, 0.0]));
        let g = BoxGrid::new(&b, 1.0);
        assert_eq!(g.unbounded(), &[2, 3]);
        let mut got = Vec::new();
        g.for_each_in([100.0, 100.0], [101.0, 101.0], |k| got.push(k));
        assert_eq!(got, vec![2, 3]);
        let mut seen = Vec::new();
        g.nearest([0.0, 0.0], f64::INFINITY, |k, d| {
            seen.push(k);
            d.min(0.0)
        });
        assert!(seen.starts_with(&[2, 3]) && seen.contains(&0), "{seen:?}");
    }

    #[test]
    fn an_empty_grid_answers_nothing() {
        let g = BoxGrid::new(&[], 1.0);
        g.for_each_in([0.0; 2], [1.0; 2], |_| panic!("an item in an empty grid"));
        assert_eq!(
            g.nearest([3.0, 4.0], f64::INFINITY, |_, d| d),
            f64::INFINITY
        );
    }

    #[test]
    fn a_few_items_over_a_large_world_get_few_cells() {
        let g = BoxGrid::new(&boxes_of(&[(0.0, 0.0, 0.1), (900.0, 900.0, 0.1)]), 0.5);
        assert!(g.n[0] * g.n[1] <= 4 * 2 + 16 + 2 * g.n[0], "{:?}", g.n);
    }
}
