//! Random map generation (boxes, circles, two rooms, BARN-style cylinder fields, and the
//! deceptive mazes, traps and offices of [`deceptive`]) with a guaranteed-solvable goal,
//! checked by a breadth-first search over an occupancy grid inflated by the robot's radius.

pub mod barn;
pub mod deceptive;

use super::geom::{
    circle_box, norm, point_in_polygon, point_segment_distance, segment_box, sub, Circle, Geometry,
    Segment, P2,
};
use super::map::{BoxObs, CircleObs, Map, MapError};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// What kind of obstacles to generate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapKind {
    /// Randomly placed rotated boxes.
    Boxes,
    /// Randomly placed discs.
    Circles,
    /// Two rooms in opposite corners (start and goal), with doors, and boxes between them.
    Rooms,
    /// A world in the layout of the shipped BARN worlds whose cylinder field is grown by
    /// BARN's cellular automaton ([`barn`]); the size and the obstacle count do not apply.
    Barn,
    /// A perfect maze of corridors ([`deceptive::maze`]); the obstacle count does not apply.
    Maze,
    /// A U-shaped trap open towards the start, the goal behind it ([`deceptive::trap`]); the
    /// obstacle count does not apply.
    Trap,
    /// Rooms with doors along a corridor, start and goal in rooms on opposite sides
    /// ([`deceptive::office`]); the obstacle count does not apply.
    Office,
}

impl MapKind {
    /// The kind's name, as `--kind` and `gen:kind=` spell it.
    pub fn name(self) -> &'static str {
        match self {
            MapKind::Boxes => "boxes",
            MapKind::Circles => "circles",
            MapKind::Rooms => "rooms",
            MapKind::Barn => "barn",
            MapKind::Maze => "maze",
            MapKind::Trap => "trap",
            MapKind::Office => "office",
        }
    }

    /// Whether an obstacle count applies: not to the kinds whose layout places its own.
    pub fn counts_obstacles(self) -> bool {
        matches!(self, MapKind::Boxes | MapKind::Circles | MapKind::Rooms)
    }

    /// Whether the kind is one of [`deceptive`]'s, whose way to the goal is a detour.
    pub fn is_deceptive(self) -> bool {
        matches!(self, MapKind::Maze | MapKind::Trap | MapKind::Office)
    }

    /// The smallest world side (m) the kind's layout fits in.
    fn min_side(self) -> [f64; 2] {
        match self {
            MapKind::Maze => deceptive::MAZE_MIN_SIDE,
            MapKind::Trap => deceptive::TRAP_MIN_SIDE,
            MapKind::Office => deceptive::OFFICE_MIN_SIDE,
            _ => [2.0, 2.0],
        }
    }
}

impl std::str::FromStr for MapKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::syntax::parse_name(s, "map kind")
    }
}

/// Attempts (with derived seeds) before giving up.
pub const MAX_ATTEMPTS: u64 = 200;
/// Cell size of the solvability grid (m) of a world up to [`FINE_SIDE`] a side.
pub const GRID_RES: f64 = 0.05;
/// The largest side (m) whose solvability grid has cells of [`GRID_RES`]; a larger world's
/// cells grow with it, so the grid stays at 2000 × 2000 cells at most ([`grid_res`]).
pub const FINE_SIDE: f64 = 100.0;
/// The largest side of a generated world (m): a map's own limit.
pub const MAX_SIZE: f64 = super::map::MAX_WORLD_SIZE;
/// The most obstacles of a generated map: a map's own limit.
pub const MAX_GENERATED_OBSTACLES: usize = super::map::MAX_OBSTACLES;

/// The cell size of the solvability grid of a world of sides `size`: [`GRID_RES`] up to
/// [`FINE_SIDE`], then the longer side over 2000.
pub fn grid_res(size: P2) -> f64 {
    let side = size[0].max(size[1]);
    if side <= FINE_SIDE {
        GRID_RES
    } else {
        side / (FINE_SIDE / GRID_RES)
    }
}

/// Generates a map of `size` metres with `obstacles` obstacles whose goal is reachable for the
/// default robot; deterministic in `seed`. Retries with derived seeds if unsolvable. A
/// [`MapKind::Barn`] world has BARN's fixed layout and ignores `size` and `obstacles`.
pub fn generate(seed: u64, size: P2, obstacles: usize, kind: MapKind) -> Result<Map, MapError> {
    if kind == MapKind::Barn {
        return barn_world(seed);
    }
    let least = kind.min_side();
    if !((least[0]..=MAX_SIZE).contains(&size[0]) && (least[1]..=MAX_SIZE).contains(&size[1])) {
        return Err(MapError::Generation(format!(
            "world sides of a {} map must be between {}x{} and {MAX_SIZE} m, got {size:?}",
            kind.name(),
            least[0],
            least[1]
        )));
    }
    if obstacles > MAX_GENERATED_OBSTACLES {
        return Err(MapError::Generation(format!(
            "{obstacles} obstacles is more than {MAX_GENERATED_OBSTACLES}"
        )));
    }
    let name = format!("gen-{}-{seed}", kind.name());
    for attempt in 0..MAX_ATTEMPTS {
        let s = seed.wrapping_add(attempt.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut rng = ChaCha8Rng::seed_from_u64(s);
        let n = name.clone();
        let m = match kind {
            MapKind::Maze => Some(deceptive::maze(&mut rng, n, size)),
            MapKind::Trap => deceptive::trap(&mut rng, n, size),
            MapKind::Office => deceptive::office(&mut rng, n, size),
            _ => Some(candidate(&mut rng, n, size, obstacles, kind)),
        };
        if let Some(m) = m.filter(|m| m.validate().is_ok() && solvable(m)) {
            return Ok(m);
        }
    }
    let with = match kind.counts_obstacles() {
        true => format!(" with {obstacles} obstacles"),
        false => String::new(),
    };
    Err(MapError::Generation(format!(
        "no solvable {} map{with} in {size:?} m after {MAX_ATTEMPTS} attempts (seed {seed}); use fewer obstacles or a larger world",
        kind.name()
    )))
}

fn barn_world(seed: u64) -> Result<Map, MapError> {
    let (fill, smoothing) = barn::params(seed);
    for attempt in 0..MAX_ATTEMPTS {
        let s = seed.wrapping_add(attempt.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut rng = ChaCha8Rng::seed_from_u64(s);
        let field = barn::grow(&mut rng, fill, smoothing);
        if !barn::crossable(&field) {
            continue;
        }
        let m = barn::world(seed, &field);
        if m.validate().is_ok() && solvable(&m) {
            return Ok(m);
        }
    }
    Err(MapError::Generation(format!(
        "no crossable BARN-style field after {MAX_ATTEMPTS} attempts (seed {seed}, fill {fill}, {smoothing} smoothing rounds)"
    )))
}

fn candidate(rng: &mut ChaCha8Rng, name: String, size: P2, n: usize, kind: MapKind) -> Map {
    let [w, h] = size;
    let start = [0.6, 0.6];
    let goal = [w - 0.6, h - 0.6];
    let mut m = deceptive::walled(name, size, start, goal);
    let keep_out = |p: P2, r: f64| {
        (p[0] - start[0]).hypot(p[1] - start[1]) < r + 0.45
            || (p[0] - goal[0]).hypot(p[1] - goal[1]) < r + 0.45
    };
    let mut region = [0.0, 0.0, w, h];
    if kind == MapKind::Rooms {
        let (rw, rh) = (0.38 * w, 0.38 * h);
        let door = 0.8;
        let dx = rng.random_range(0.2..(rw - door - 0.2).max(0.21));
        let dy = rng.random_range(0.2..(rh - door - 0.2).max(0.21));
        // Room A (lower-left): top wall with a door, right wall with a door.
        m.wall_lines.push(vec![[0.0, rh], [dx, rh]]);
        m.wall_lines
            .push(vec![[dx + door, rh], [rw, rh], [rw, dy + door]]);
        m.wall_lines.push(vec![[rw, dy], [rw, 0.0]]);
        // Room B (upper-right), mirrored.
        m.wall_lines.push(vec![[w, h - rh], [w - dx, h - rh]]);
        m.wall_lines.push(vec![
            [w - dx - door, h - rh],
            [w - rw, h - rh],
            [w - rw, h - dy - door],
        ]);
        m.wall_lines.push(vec![[w - rw, h - dy], [w - rw, h]]);
        region = [0.3, 0.3, w - 0.3, h - 0.3];
    }
    let in_room = |p: P2, r: f64| {
        kind == MapKind::Rooms
            && ((p[0] < 0.38 * w + r + 0.3 && p[1] < 0.38 * h + r + 0.3)
                || (p[0] > 0.62 * w - r - 0.3 && p[1] > 0.62 * h - r - 0.3))
    };
    let mut placed = 0;
    let mut tries = 0;
    while placed < n && tries < 100 * (n + 1) {
        tries += 1;
        let c = [
            rng.random_range(region[0]..region[2]),
            rng.random_range(region[1]..region[3]),
        ];
        match kind {
            MapKind::Circles => {
                let r = rng.random_range(0.1..0.35);
                if keep_out(c, r) {
                    continue;
                }
                m.circles.push(CircleObs {
                    center: c,
                    radius: r,
                });
            }
            _ => {
                let sz: [f64; 2] = [rng.random_range(0.2..0.9), rng.random_range(0.2..0.9)];
                let r = 0.5 * sz[0].hypot(sz[1]);
                if keep_out(c, r) || in_room(c, r) {
                    continue;
                }
                m.boxes.push(BoxObs {
                    center: c,
                    size: sz,
                    angle: rng.random_range(0.0..std::f64::consts::PI),
                });
            }
        }
        placed += 1;
    }
    m
}

/// A shortest grid path (cell centres, start to goal) for the robot's centre, over free cells
/// of a grid with cell size `res` whose centres have clearance ≥ the body radius (plus half a
/// cell where cells are coarser than [`GRID_RES`], so the body is clear all along the step
/// between two neighbouring centres too); `None` if the goal cannot be reached.
pub fn bfs_path(map: &Map, res: f64) -> Option<Vec<P2>> {
    let g = map.geometry();
    let [x0, y0, x1, y1] = map.bounds;
    let nx = ((x1 - x0) / res).ceil() as usize;
    let ny = ((y1 - y0) / res).ceil() as usize;
    let coarse = if res > GRID_RES { 0.5 * res } else { 0.0 };
    let r = map.robot.body_radius + coarse;
    let grid = Grid {
        origin: [x0, y0],
        res,
        n: [nx, ny],
    };
    // Clear by r ≥ 0 is outside every disc already (the same distance, compared with r instead
    // of 0), so only the polygons are left of `inside_solid`.
    let mut free = clear_cells(&g, r, &grid);
    drop_solid_cells(&g, &grid, &mut free);
    let cell = |p: P2| -> Option<usize> {
        let i = ((p[0] - x0) / res).floor();
        let j = ((p[1] - y0) / res).floor();
        (i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < ny)
            .then(|| j as usize * nx + i as usize)
    };
    let s = cell(map.start.pos())?;
    let mut prev = vec![usize::MAX; nx * ny];
    let mut q = VecDeque::new();
    prev[s] = s;
    q.push_back(s);
    // A coarse grid may have no centre within the goal's radius: one within a cell will do.
    let gr = map.goal_radius.max(coarse * 2.0);
    while let Some(k) = q.pop_front() {
        let p = grid.centre_of(k);
        if (p[0] - map.goal[0]).hypot(p[1] - map.goal[1]) <= gr {
            let mut path = vec![p];
            let mut c = k;
            while c != s {
                c = prev[c];
                path.push(grid.centre_of(c));
            }
            path.reverse();
            return Some(path);
        }
        let (i, j) = (k % nx, k / nx);
        let mut push = |n: usize| {
            if free[n] && prev[n] == usize::MAX {
                prev[n] = k;
                q.push_back(n);
            }
        };
        if i > 0 {
            push(k - 1);
        }
        if i + 1 < nx {
            push(k + 1);
        }
        if j > 0 {
            push(k - nx);
        }
        if j + 1 < ny {
            push(k + nx);
        }
    }
    None
}

/// Exactly `centre_distance(g, p) >= r` (for `r >= 0`), without computing the distance to an
/// obstacle whose bounding box, widened by 2r, misses `p`: that one is farther than r whatever
/// the rounding, so it cannot decide the test. The grid of a generated map asks this of every
/// cell, and most obstacles are far from most cells. (`clear_cells` is the same tests obstacle
/// by obstacle; this is their reference.)
#[cfg(test)]
fn clear_by(g: &Geometry, p: P2, r: f64) -> bool {
    !g.segments().iter().any(|s| segment_near(p, s, r))
        && !g.circles().iter().any(|c| circle_near(p, c, r))
}

/// Whether `p` is outside the box widened by `m` on every side.
fn far(p: P2, (lo, hi): (P2, P2), m: f64) -> bool {
    p[0] < lo[0] - m || p[0] > hi[0] + m || p[1] < lo[1] - m || p[1] > hi[1] + m
}

fn segment_near(p: P2, s: &Segment, r: f64) -> bool {
    !far(p, segment_box(s), 2.0 * r) && point_segment_distance(p, s) < r
}

fn circle_near(p: P2, c: &Circle, r: f64) -> bool {
    !far(p, circle_box(c), 2.0 * r) && norm(sub(p, c.c)) - c.r < r
}

/// A grid of `n[0] × n[1]` cells of side `res` from `origin`, row-major.
struct Grid {
    origin: P2,
    res: f64,
    n: [usize; 2],
}

impl Grid {
    fn centre(&self, i: usize, j: usize) -> P2 {
        [
            self.origin[0] + (i as f64 + 0.5) * self.res,
            self.origin[1] + (j as f64 + 0.5) * self.res,
        ]
    }

    /// The centre of cell `k` in row-major order.
    fn centre_of(&self, k: usize) -> P2 {
        self.centre(k % self.n[0], k / self.n[0])
    }

    /// Column (or row, `axis` 1) indices whose centres may lie in `[lo, hi]`: one cell more on
    /// each side than the division says, so rounding cannot drop one (the exact test decides).
    fn span(&self, axis: usize, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let at = |x: f64| (x - self.origin[axis]) / self.res;
        let a = (at(lo).floor() - 1.0).max(0.0);
        let b = (at(hi).ceil() + 1.0).min(self.n[axis] as f64);
        if a < b {
            a as usize..b as usize
        } else {
            0..0
        }
    }
}

/// `clear_by(g, centre, r)` for every cell of the grid, obstacle by obstacle over only the
/// cells near each one's widened box: the same tests as cell by cell, a BARN-style world's 400
/// discs times 38,000 cells made that most of a map's generation.
fn clear_cells(g: &Geometry, r: f64, grid: &Grid) -> Vec<bool> {
    let mut clear = vec![true; grid.n[0] * grid.n[1]];
    let m = 2.0 * r;
    let mut block = |(lo, hi): (P2, P2), near: &dyn Fn(P2) -> bool| {
        for j in grid.span(1, lo[1] - m, hi[1] + m) {
            for i in grid.span(0, lo[0] - m, hi[0] + m) {
                let k = j * grid.n[0] + i;
                if clear[k] && near(grid.centre(i, j)) {
                    clear[k] = false;
                }
            }
        }
    };
    for s in g.segments() {
        block(segment_box(s), &|p| segment_near(p, s, r));
    }
    for c in g.circles() {
        block(circle_box(c), &|p| circle_near(p, c, r));
    }
    clear
}

/// Marks not free the cells whose centres are strictly inside a solid polygon, polygon by
/// polygon over only the cells of its bounding box: a point outside the box is outside the
/// polygon, so this is `!g.inside_polygon(centre)` for every cell, without asking every polygon
/// about every cell (1,000 boxes in a 100 m world: 4 million cells times 1,000 tests).
fn drop_solid_cells(g: &Geometry, grid: &Grid, free: &mut [bool]) {
    for poly in g.solids() {
        let lo = poly
            .iter()
            .fold([f64::INFINITY; 2], |m, p| [m[0].min(p[0]), m[1].min(p[1])]);
        let hi = poly.iter().fold([f64::NEG_INFINITY; 2], |m, p| {
            [m[0].max(p[0]), m[1].max(p[1])]
        });
        for j in grid.span(1, lo[1], hi[1]) {
            for i in grid.span(0, lo[0], hi[0]) {
                let k = j * grid.n[0] + i;
                if free[k] && point_in_polygon(grid.centre(i, j), poly) {
                    free[k] = false;
                }
            }
        }
    }
}

/// Whether the map's goal is reachable for its robot (see [`bfs_path`], on a grid of
/// [`grid_res`]).
pub fn solvable(map: &Map) -> bool {
    bfs_path(map, grid_res(map.size())).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_solvable() {
        for kind in [MapKind::Boxes, MapKind::Circles, MapKind::Rooms] {
            let a = generate(7, [7.0, 7.0], 15, kind).unwrap();
            let b = generate(7, [7.0, 7.0], 15, kind).unwrap();
            assert_eq!(a, b);
            assert!(solvable(&a));
            let back = Map::from_toml_str(&a.to_toml(), "gen.toml").unwrap();
            assert_eq!(back, a);
        }
    }

    #[test]
    fn deceptive_worlds_are_deterministic_solvable_and_deceptive() {
        use crate::sim::motion::centre_distance;
        for kind in [MapKind::Maze, MapKind::Trap, MapKind::Office] {
            for seed in 0..12 {
                let a = generate(seed, [8.0, 7.0], 0, kind).unwrap();
                assert_eq!(a, generate(seed, [8.0, 7.0], 0, kind).unwrap());
                assert_eq!(a.name, format!("gen-{}-{seed}", kind.name()));
                assert!(!a.wall_lines.is_empty());
                let back = Map::from_toml_str(&a.to_toml(), "gen.toml").unwrap();
                assert_eq!(back, a);
                assert!(solvable(&a));
                // Deceptive: a wall stands on the straight way to the goal.
                let (g, s) = (a.geometry(), a.start.pos());
                let blocked = (1..200).any(|k| {
                    let t = k as f64 / 200.0;
                    let p = [s[0] + t * (a.goal[0] - s[0]), s[1] + t * (a.goal[1] - s[1])];
                    centre_distance(&g, p) < a.robot.body_radius
                });
                assert!(blocked, "{kind:?} {seed}: the goal is in plain sight");
            }
        }
    }

    #[test]
    fn deceptive_worlds_have_a_least_size() {
        let e = generate(1, [2.5, 8.0], 0, MapKind::Maze).unwrap_err();
        assert!(
            e.to_string()
                .contains("of a maze map must be between 2.8x2.8"),
            "{e}"
        );
        let e = generate(1, [4.0, 8.0], 0, MapKind::Office).unwrap_err();
        assert!(e.to_string().contains("office"), "{e}");
    }

    #[test]
    fn impossible_is_a_clear_error() {
        let e = generate(1, [1.0, 1.0], 3, MapKind::Boxes).unwrap_err();
        assert!(e.to_string().contains("between 2x2 and 1000 m"), "{e}");
    }

    #[test]
    fn the_grid_by_obstacle_is_the_grid_by_cell() {
        let maps = [
            generate(3, [8.0, 8.0], 20, MapKind::Boxes).unwrap(),
            generate(4, [8.0, 8.0], 20, MapKind::Rooms).unwrap(),
            generate(5, [8.0, 8.0], 20, MapKind::Barn).unwrap(),
        ];
        for m in &maps {
            let g = m.geometry();
            // A grid that starts off the map and ends past it, at an awkward resolution.
            let grid = Grid {
                origin: [m.bounds[0] - 0.37, m.bounds[1] - 0.11],
                res: 0.0437,
                n: [180, 360],
            };
            for r in [0.0, 0.1, 0.3] {
                let fast = clear_cells(&g, r, &grid);
                for (k, &c) in fast.iter().enumerate() {
                    let p = grid.centre_of(k);
                    assert_eq!(c, clear_by(&g, p, r), "{} {p:?} {r}", m.name);
                }
                assert!(fast.iter().any(|&c| c));
                assert!(r == 0.0 || fast.iter().any(|&c| !c));
            }
        }
    }

    #[test]
    fn solid_cells_by_polygon_are_the_cells_inside_any_polygon() {
        for (seed, kind) in [
            (3, MapKind::Boxes),
            (4, MapKind::Rooms),
            (5, MapKind::Office),
        ] {
            let m = generate(seed, [8.0, 8.0], 30, kind).unwrap();
            let g = m.geometry();
            let grid = Grid {
                origin: [m.bounds[0] - 0.37, m.bounds[1] - 0.11],
                res: 0.0437,
                n: [200, 190],
            };
            let mut free = vec![true; 200 * 190];
            drop_solid_cells(&g, &grid, &mut free);
            for (k, &f) in free.iter().enumerate() {
                assert_eq!(
                    f,
                    !g.inside_polygon(grid.centre_of(k)),
                    "{} cell {k}",
                    m.name
                );
            }
            assert!(m.boxes.is_empty() || free.iter().any(|&f| !f));
        }
    }

    #[test]
    fn the_grid_test_is_the_clearance_test() {
        use crate::sim::motion::centre_distance;
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for seed in 0..12 {
            let kind = [MapKind::Boxes, MapKind::Circles, MapKind::Rooms][seed % 3];
            let m = generate(seed as u64, [8.0, 8.0], 20, kind).unwrap();
            let g = m.geometry();
            for _ in 0..4000 {
                let p = [rng.random_range(-0.5..8.5), rng.random_range(-0.5..8.5)];
                for r in [0.0, 0.1, m.robot.body_radius, 0.5] {
                    assert_eq!(clear_by(&g, p, r), centre_distance(&g, p) >= r, "{p:?} {r}");
                }
            }
        }
    }
}
