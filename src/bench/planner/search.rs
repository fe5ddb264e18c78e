//! Lazy Theta* over the planner's grid: the open list, each vertex's cost and parent, the
//! search to the first target cell closed, and the path back from it.

use super::dist;
use super::grid::Grid;
use super::obstacles::Obstacles;
use crate::sim::geom::P2;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// An open-list entry: smallest `f` first, ties by cell index (deterministic).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    k: u32,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(o.k.cmp(&self.k))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

const NONE: u32 = u32::MAX;

/// Lazy Theta* state.
pub(super) struct Search<'a> {
    grid: &'a Grid,
    obstacles: &'a Obstacles,
    g: Vec<f64>,
    parent: Vec<u32>,
    closed: Vec<bool>,
    start_cell: usize,
    goal_cell: Option<usize>,
    start: P2,
    goal: P2,
    target_r: f64,
}

impl<'a> Search<'a> {
    pub(super) fn new(
        grid: &'a Grid,
        obstacles: &'a Obstacles,
        start_cell: usize,
        goal_cell: Option<usize>,
        start: P2,
        goal: P2,
        target_r: f64,
    ) -> Self {
        let n = grid.nx * grid.ny;
        Search {
            grid,
            obstacles,
            g: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
            closed: vec![false; n],
            start_cell,
            goal_cell,
            start,
            goal,
            target_r,
        }
    }

    /// A vertex's position: the start (goal) point for the start (goal) cell, else the centre.
    fn pos(&self, k: usize) -> P2 {
        if k == self.start_cell {
            self.start
        } else if Some(k) == self.goal_cell {
            self.goal
        } else {
            self.grid.centre(k % self.grid.nx, k / self.grid.nx)
        }
    }

    fn is_vertex(&self, k: usize) -> bool {
        self.grid.free[k] || k == self.start_cell || Some(k) == self.goal_cell
    }

    fn heuristic(&self, p: P2) -> f64 {
        (dist(p, self.goal) - self.target_r).max(0.0)
    }

    pub(super) fn line_of_sight(&self, a: P2, b: P2) -> bool {
        self.obstacles.segment_clear(a, b)
    }

    /// The point of the target disc nearest to `p` (`p` itself if inside), pulled inward by a
    /// relative 1e-12 so rounding cannot leave it outside.
    pub(super) fn inner_target_point(&self, p: P2) -> P2 {
        let d = dist(p, self.goal);
        if d <= self.target_r {
            return p;
        }
        let s = self.target_r * (1.0 - 1e-12) / d;
        [
            self.goal[0] + (p[0] - self.goal[0]) * s,
            self.goal[1] + (p[1] - self.goal[1]) * s,
        ]
    }

    fn is_target(&self, k: usize) -> bool {
        if let Some(gc) = self.goal_cell {
            return k == gc;
        }
        let c = self.pos(k);
        dist(c, self.goal) <= self.target_r
            || (self.grid.square_distance(k, self.goal) <= self.target_r
                && self.line_of_sight(c, self.inner_target_point(c)))
    }

    fn neighbours(&self, k: usize) -> impl Iterator<Item = usize> + '_ {
        let (nx, ny) = (self.grid.nx as i64, self.grid.ny as i64);
        let (i, j) = ((k % self.grid.nx) as i64, (k / self.grid.nx) as i64);
        const D: [(i64, i64); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        D.iter().filter_map(move |&(di, dj)| {
            let (a, b) = (i + di, j + dj);
            if a < 0 || b < 0 || a >= nx || b >= ny {
                return None;
            }
            let n = b as usize * self.grid.nx + a as usize;
            self.is_vertex(n).then_some(n)
        })
    }

    /// Runs Lazy Theta*; returns the first target cell closed.
    pub(super) fn run(&mut self) -> Option<usize> {
        let s = self.start_cell;
        self.g[s] = 0.0;
        self.parent[s] = s as u32;
        let mut open = BinaryHeap::new();
        open.push(Open {
            f: self.heuristic(self.start),
            k: s as u32,
        });
        let mut nbrs = Vec::with_capacity(8);
        while let Some(Open { f, k }) = open.pop() {
            let k = k as usize;
            if self.closed[k] || f != self.g[k] + self.heuristic(self.pos(k)) {
                continue;
            }
            // Lazy Theta*: the optimistic parent's visibility is checked only now; if it fails
            // the best visible closed neighbour becomes the parent.
            let pk = self.parent[k] as usize;
            if pk != k && !self.line_of_sight(self.pos(pk), self.pos(k)) {
                let here = self.pos(k);
                let best = self
                    .neighbours(k)
                    .filter(|&n| self.closed[n])
                    .map(|n| (self.g[n] + dist(self.pos(n), here), n))
                    .filter(|&(_, n)| self.line_of_sight(self.pos(n), here))
                    .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                match best {
                    Some((g, n)) => {
                        self.g[k] = g;
                        self.parent[k] = n as u32;
                    }
                    None => {
                        // Unreachable for now; a later expansion may offer a visible parent.
                        self.g[k] = f64::INFINITY;
                        self.parent[k] = NONE;
                        continue;
                    }
                }
            }
            self.closed[k] = true;
            if self.is_target(k) {
                return Some(k);
            }
            let pk = self.parent[k] as usize;
            let ppos = self.pos(pk);
            nbrs.clear();
            nbrs.extend(self.neighbours(k));
            for &n in &nbrs {
                if self.closed[n] {
                    continue;
                }
                let npos = self.pos(n);
                let g = self.g[pk] + dist(ppos, npos);
                if g < self.g[n] {
                    self.g[n] = g;
                    self.parent[n] = pk as u32;
                    open.push(Open {
                        f: g + self.heuristic(npos),
                        k: n as u32,
                    });
                }
            }
        }
        None
    }

    /// Vertex positions from the start to cell `end`.
    pub(super) fn path_to(&self, end: usize) -> Vec<P2> {
        let mut v = vec![self.pos(end)];
        let mut k = end;
        while k != self.start_cell {
            k = self.parent[k] as usize;
            v.push(self.pos(k));
        }
        v.reverse();
        v
    }
}
