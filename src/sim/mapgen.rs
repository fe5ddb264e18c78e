//! Random map generation (boxes, circles, two rooms) with a guaranteed-solvable goal, checked by
//! a breadth-first search over an occupancy grid inflated by the robot's radius.

use super::geom::{norm, point_segment_distance, sub, Circle, Geometry, Segment, P2};
use super::map::{BoxObs, CircleObs, Map, MapError};
use super::motion::Pose;
use super::RobotParams;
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
}

impl std::str::FromStr for MapKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::syntax::parse_name(s, "map kind")
    }
}

/// Attempts (with derived seeds) before giving up.
pub const MAX_ATTEMPTS: u64 = 200;
/// Cell size of the solvability grid (m).
pub const GRID_RES: f64 = 0.05;
/// The largest side of a generated world (m): its solvability grid stays at 2000 × 2000.
pub const MAX_SIZE: f64 = 100.0;
/// The most obstacles of a generated map.
pub const MAX_GENERATED_OBSTACLES: usize = 10_000;

/// Generates a map of `size` metres with `obstacles` obstacles whose goal is reachable for the
/// default robot; deterministic in `seed`. Retries with derived seeds if unsolvable.
pub fn generate(seed: u64, size: P2, obstacles: usize, kind: MapKind) -> Result<Map, MapError> {
    let side = 2.0..=MAX_SIZE;
    if !(side.contains(&size[0]) && side.contains(&size[1])) {
        return Err(MapError::Generation(format!(
            "world sides must be between 2 and {MAX_SIZE} m, got {size:?}"
        )));
    }
    if obstacles > MAX_GENERATED_OBSTACLES {
        return Err(MapError::Generation(format!(
            "{obstacles} obstacles is more than {MAX_GENERATED_OBSTACLES}"
        )));
    }
    for attempt in 0..MAX_ATTEMPTS {
        let s = seed.wrapping_add(attempt.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut rng = ChaCha8Rng::seed_from_u64(s);
        let m = candidate(&mut rng, seed, size, obstacles, kind);
        if m.validate().is_ok() && bfs_path(&m, GRID_RES).is_some() {
            return Ok(m);
        }
    }
    Err(MapError::Generation(format!(
        "no solvable {kind:?} map with {obstacles} obstacles in {size:?} m after {MAX_ATTEMPTS} attempts (seed {seed}); use fewer obstacles or a larger world"
    )))
}

fn candidate(rng: &mut ChaCha8Rng, seed: u64, size: P2, n: usize, kind: MapKind) -> Map {
    let [w, h] = size;
    let start = [0.6, 0.6];
    let goal = [w - 0.6, h - 0.6];
    let heading = (goal[1] - start[1]).atan2(goal[0] - start[0]);
    let mut m = Map {
        name: format!("gen-{kind:?}-{seed}").to_lowercase(),
        bounds: [0.0, 0.0, w, h],
        walls: true,
        start: Pose {
            x: start[0],
            y: start[1],
            theta: heading,
        },
        goal,
        goal_radius: 0.25,
        robot: RobotParams::default(),
        boxes: Vec::new(),
        circles: Vec::new(),
        polygons: Vec::new(),
        wall_lines: Vec::new(),
        source: None,
    };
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
/// of a grid with cell size `res` whose centres have clearance ≥ the body radius; `None` if the
/// goal cannot be reached.
pub fn bfs_path(map: &Map, res: f64) -> Option<Vec<P2>> {
    let g = map.geometry();
    let [x0, y0, x1, y1] = map.bounds;
    let nx = ((x1 - x0) / res).ceil() as usize;
    let ny = ((y1 - y0) / res).ceil() as usize;
    let r = map.robot.body_radius;
    let centre = |i: usize, j: usize| [x0 + (i as f64 + 0.5) * res, y0 + (j as f64 + 0.5) * res];
    let free: Vec<bool> = (0..nx * ny)
        .map(|k| {
            let p = centre(k % nx, k / nx);
            clear_by(&g, p, r) && !g.inside_solid(p)
        })
        .collect();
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
    let gr = map.goal_radius;
    while let Some(k) = q.pop_front() {
        let p = centre(k % nx, k / nx);
        if (p[0] - map.goal[0]).hypot(p[1] - map.goal[1]) <= gr {
            let mut path = vec![p];
            let mut c = k;
            while c != s {
                c = prev[c];
                path.push(centre(c % nx, c / nx));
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
/// cell, and most obstacles are far from most cells.
fn clear_by(g: &Geometry, p: P2, r: f64) -> bool {
    let m = 2.0 * r;
    let far = |lo: P2, hi: P2| {
        p[0] < lo[0] - m || p[0] > hi[0] + m || p[1] < lo[1] - m || p[1] > hi[1] + m
    };
    let segment_near = |s: &Segment| {
        let lo = [s.a[0].min(s.b[0]), s.a[1].min(s.b[1])];
        let hi = [s.a[0].max(s.b[0]), s.a[1].max(s.b[1])];
        !far(lo, hi) && point_segment_distance(p, s) < r
    };
    let circle_near = |c: &Circle| {
        !far([c.c[0] - c.r, c.c[1] - c.r], [c.c[0] + c.r, c.c[1] + c.r])
            && norm(sub(p, c.c)) - c.r < r
    };
    !g.segments.iter().any(segment_near) && !g.circles.iter().any(circle_near)
}

/// Whether the map's goal is reachable for its robot (see [`bfs_path`]).
pub fn solvable(map: &Map) -> bool {
    bfs_path(map, GRID_RES).is_some()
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
    fn impossible_is_a_clear_error() {
        let e = generate(1, [1.0, 1.0], 3, MapKind::Boxes).unwrap_err();
        assert!(e.to_string().contains("between 2 and 100 m"), "{e}");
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
