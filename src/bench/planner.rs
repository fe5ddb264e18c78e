//! The shortest collision-free path of the robot's centre from the start to the goal region,
//! for the BARN challenge's "optimal time" `OT = path length / largest speed`.
//!
//! # Method
//!
//! Any-angle search on a grid: Lazy Theta* (Nash, Koenig & Tovey 2010), a variant of A* whose
//! vertices are cell centres (plus the exact start and goal points) and whose edges are straight
//! segments between any two mutually visible vertices. A grid of cell size `h`
//! ([`PlannerParams::resolution`], 0.025 m by default) covers the map's bounds; a cell is a
//! vertex when its centre is at least the body radius `r` from every obstacle. A segment is
//! visible when it is at least `r` from every obstacle primitive (exact segment–segment and
//! segment–disc distances in f64, found through a bucket index), so the check is exact, not a
//! rasterisation. The heuristic is the straight-line distance to the target disc (admissible);
//! the search stops at the first target cell it closes; the path is then shortened greedily
//! (string pulling) and finished with the best straight segment from one of its vertices to
//! the target disc. A direct segment from start to target is tried first.
//!
//! # Accuracy
//!
//! * **Sound (an upper bound).** Every segment of the returned polyline keeps the body clear of
//!   every obstacle (clearance ≥ 0, exact up to rounding), so `length ≥ L*`, the true shortest
//!   length, and the robot could follow the path.
//! * **Complete for clear paths.** Any path with clearance at least `h·√2` (3.5 cm at the
//!   default resolution) is covered by vertex cells joined by visible segments, so `None` means
//!   no path with that clearance exists; a path is never claimed where none exists.
//! * **Near-optimal.** The only loss is that the path bends at cell centres instead of on the
//!   obstacles' inflated boundaries (at most `h/√2` away from where the taut path would bend),
//!   and that Theta* is taut but not guaranteed shortest. On the analytic test case (a disc
//!   between start and goal: tangent–arc–tangent) the excess is 0.17 % at the default
//!   resolution (0.30 % at 5 cm, 0.10 % at 1.25 cm; the test allows 0.3 %); on the shipped BARN
//!   worlds the lengths at 5, 2.5 and 1.25 cm agree within 0.2 %; in open space it is exact.
//!   A BARN world plans in about 10 ms.
//!
//! Paths stay inside the map's bounds: BARN worlds have no walls, and their bounds (the
//! obstacles' extent plus 1 m) leave room around the field, so this is no restriction there.

use crate::sim::geom::P2;
use crate::sim::index::Aabb;
use crate::sim::motion::centre_distance;
use crate::sim::{Map, RobotParams};

mod grid;
mod obstacles;
mod search;

use grid::Grid;
use obstacles::Obstacles;
use search::Search;

/// Where the path ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlanTarget {
    /// Anywhere within the map's goal radius of the goal (where an episode succeeds).
    #[default]
    GoalRegion,
    /// The goal point itself (BARN's published path files run to the goal's centre).
    GoalCentre,
}

/// Settings of [`shortest_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerParams {
    /// Grid cell size (m). Coarsened automatically so the grid has at most
    /// [`PlannerParams::max_cells`] cells.
    pub resolution: f64,
    /// Largest number of grid cells.
    pub max_cells: usize,
    /// Where the path ends.
    pub target: PlanTarget,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            resolution: 0.025,
            max_cells: 16_000_000,
            target: PlanTarget::GoalRegion,
        }
    }
}

/// A collision-free path of the robot's centre.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPath {
    /// Vertices from the start to the end point (one vertex if the start is in the target).
    pub points: Vec<P2>,
    /// Length of the polyline (m).
    pub length: f64,
    /// The grid cell size actually used (m).
    pub resolution: f64,
}

/// BARN's optimal time (s): `path_length` at the robot's largest forward speed.
pub fn optimal_time(path_length: f64, robot: &RobotParams) -> f64 {
    path_length / robot.max_linear_speed()
}

/// The shortest collision-free path for `map`'s robot from its start to its goal (see the
/// module documentation for the method and its error bound); `None` when there is none (or the
/// map is degenerate: non-finite bounds, a start outside the bounds or overlapping an obstacle,
/// or with [`PlanTarget::GoalCentre`] a goal overlapping one).
pub fn shortest_path(map: &Map, params: &PlannerParams) -> Option<PlannedPath> {
    let geom = map.geometry();
    let r = map.robot.body_radius;
    let start = map.start.pos();
    let goal = map.goal;
    let target_r = match params.target {
        PlanTarget::GoalRegion => map.goal_radius.max(0.0),
        PlanTarget::GoalCentre => 0.0,
    };
    if !(start.iter().chain(goal.iter()).all(|x| x.is_finite()) && target_r.is_finite()) {
        return None;
    }
    let placeable = |p: P2| centre_distance(&geom, p) >= r && !geom.inside_solid(p);
    if !placeable(start) || (params.target == PlanTarget::GoalCentre && !placeable(goal)) {
        return None;
    }
    let grid = Grid::new(map, &geom, params)?;
    let start_cell = grid.cell_of(start)?;
    let goal_cell = match params.target {
        PlanTarget::GoalCentre => Some(grid.cell_of(goal)?),
        PlanTarget::GoalRegion => None,
    };
    let obstacles = Obstacles::new(&geom, &grid, r);
    let search = Search::new(
        &grid, &obstacles, start_cell, goal_cell, start, goal, target_r,
    );
    let path = |points: Vec<P2>| {
        let length = points.windows(2).map(|w| dist(w[0], w[1])).sum();
        PlannedPath {
            points,
            length,
            resolution: grid.h,
        }
    };
    if dist(start, goal) <= target_r {
        return Some(path(vec![start]));
    }
    let direct = search.inner_target_point(start);
    if search.line_of_sight(start, direct) {
        return Some(path(vec![start, direct]));
    }
    let mut search = search;
    let end = search.run()?;
    let mut pts = search.path_to(end);
    pull_strings(&search, &mut pts);
    finish_at_target(&search, &mut pts);
    Some(path(pts))
}

fn dist(a: P2, b: P2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Greedy shortcutting: from each kept vertex, jump to the farthest visible later one.
fn pull_strings(search: &Search, pts: &mut Vec<P2>) {
    if pts.len() < 3 {
        return;
    }
    let mut out = vec![pts[0]];
    let mut i = 0;
    while i + 1 < pts.len() {
        let mut j = pts.len() - 1;
        while j > i + 1 && !search.line_of_sight(pts[i], pts[j]) {
            j -= 1;
        }
        out.push(pts[j]);
        i = j;
    }
    *pts = out;
}

/// Ends the path in the target disc (the end cell's centre connects to its nearest disc point,
/// as the target test checked), then lets an earlier vertex go straight to its nearest disc
/// point instead when that is visible and shorter.
fn finish_at_target(search: &Search, pts: &mut Vec<P2>) {
    let last = *pts.last().expect("a path has a vertex");
    let tail = search.inner_target_point(last);
    if tail != last {
        pts.push(tail);
    }
    let n = pts.len();
    let mut acc = vec![0.0; n];
    for k in 1..n {
        acc[k] = acc[k - 1] + dist(pts[k - 1], pts[k]);
    }
    let mut best = (acc[n - 1], n - 1, pts[n - 1]);
    for k in 0..n.saturating_sub(2) {
        let q = search.inner_target_point(pts[k]);
        let total = acc[k] + dist(pts[k], q);
        if total < best.0 && search.line_of_sight(pts[k], q) {
            best = (total, k, q);
        }
    }
    if best.1 != n - 1 {
        pts.truncate(best.1 + 1);
        if best.2 != pts[best.1] {
            pts.push(best.2);
        }
    }
}

/// A box `(lo, hi)` as `[x0, y0, x1, y1]`.
fn flat((lo, hi): Aabb) -> [f64; 4] {
    [lo[0], lo[1], hi[0], hi[1]]
}

#[cfg(test)]
mod tests;
