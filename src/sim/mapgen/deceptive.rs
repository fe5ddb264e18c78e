//! Deceptive worlds: layouts where the way to the goal first leads away from it, so a
//! controller that heads for the free direction nearest the goal, or a fitness that rewards
//! getting closer, is led into a pocket.
//!
//! - a **maze**: a perfect maze (one path between any two cells, grown by a randomised
//!   depth-first search) of square cells at least [`MAZE_CELL`] wide, from the lower-left cell
//!   to the upper-right one;
//! - a **trap**: a U-shaped wall between start and goal whose mouth faces the start, the goal
//!   behind its back wall;
//! - an **office**: rooms on both sides of a corridor, each with one door onto it; the robot
//!   starts in a room on one side and the goal is in a room on the other side, farther along.
//!
//! Each layout is drawn in one frame and then mirrored in x and/or y by the seed, so the
//! goal is not always up and to the right. Every builder is a pure function of the random
//! generator it is given; the caller checks solvability and retries (`super::generate`).

use crate::sim::geom::P2;
use crate::sim::map::{BoxObs, Map};
use crate::sim::motion::Pose;
use crate::sim::robot::RobotParams;
use rand::rngs::ChaCha8Rng;
use rand::RngExt;

/// The narrowest maze cell (m): corridors seven robot diameters wide.
pub const MAZE_CELL: f64 = 1.4;
/// The smallest world (m) each layout fits in: a maze of 2 × 2 cells, a trap with room around
/// it, an office of two rooms a side and a corridor.
pub const MAZE_MIN_SIDE: [f64; 2] = [2.0 * MAZE_CELL, 2.0 * MAZE_CELL];
pub const TRAP_MIN_SIDE: [f64; 2] = [5.0, 4.0];
pub const OFFICE_MIN_SIDE: [f64; 2] = [5.0, 5.0];

/// A walled world of `size` metres with no obstacles, the robot at `start` facing the goal.
pub fn walled(name: String, size: P2, start: P2, goal: P2) -> Map {
    Map {
        name,
        bounds: [0.0, 0.0, size[0], size[1]],
        walls: true,
        start: facing(start, goal),
        goal,
        goal_radius: 0.25,
        robot: RobotParams::default(),
        boxes: Vec::new(),
        circles: Vec::new(),
        polygons: Vec::new(),
        wall_lines: Vec::new(),
        source: None,
    }
}

/// The pose at `at` facing `goal`.
fn facing(at: P2, goal: P2) -> Pose {
    Pose {
        x: at[0],
        y: at[1],
        theta: (goal[1] - at[1]).atan2(goal[0] - at[0]),
    }
}

/// A perfect maze filling the world with `⌊side / MAZE_CELL⌋` cells a side.
pub fn maze(rng: &mut ChaCha8Rng, name: String, size: P2) -> Map {
    let n = [cells(size[0]), cells(size[1])];
    let c = [size[0] / n[0] as f64, size[1] / n[1] as f64];
    let centre = |i: usize, j: usize| [(i as f64 + 0.5) * c[0], (j as f64 + 0.5) * c[1]];
    let open = carve(rng, n);
    let mut m = walled(name, size, centre(0, 0), centre(n[0] - 1, n[1] - 1));
    // Walls between cells, each straight run of them one segment: a vertical line at every
    // inner column boundary, a horizontal one at every inner row boundary.
    for i in 1..n[0] {
        let x = i as f64 * c[0];
        let closed = |j: usize| !open.east[(j * n[0]) + i - 1];
        for (a, b) in runs(n[1], closed) {
            m.wall_lines
                .push(vec![[x, a as f64 * c[1]], [x, b as f64 * c[1]]]);
        }
    }
    for j in 1..n[1] {
        let y = j as f64 * c[1];
        let closed = |i: usize| !open.north[((j - 1) * n[0]) + i];
        for (a, b) in runs(n[0], closed) {
            m.wall_lines
                .push(vec![[a as f64 * c[0], y], [b as f64 * c[0], y]]);
        }
    }
    mirror(rng, m)
}

fn cells(side: f64) -> usize {
    ((side / MAZE_CELL).floor() as usize).max(2)
}

/// Which walls of a maze are open: `east[j·nx + i]` between cells (i, j) and (i+1, j),
/// `north[j·nx + i]` between (i, j) and (i, j+1).
struct Passages {
    east: Vec<bool>,
    north: Vec<bool>,
}

/// The randomised depth-first search (the "recursive backtracker"), with an explicit stack:
/// from the start cell, step to a random unvisited neighbour, back up when there is none.
/// Its mazes have long corridors and few short branches, so the path often turns away.
fn carve(rng: &mut ChaCha8Rng, [nx, ny]: [usize; 2]) -> Passages {
    let mut open = Passages {
        east: vec![false; nx * ny],
        north: vec![false; nx * ny],
    };
    let mut seen = vec![false; nx * ny];
    let mut stack = vec![0usize];
    seen[0] = true;
    while let Some(&k) = stack.last() {
        let (i, j) = (k % nx, k / nx);
        let mut next = Vec::with_capacity(4);
        if i > 0 && !seen[k - 1] {
            next.push(k - 1);
        }
        if i + 1 < nx && !seen[k + 1] {
            next.push(k + 1);
        }
        if j > 0 && !seen[k - nx] {
            next.push(k - nx);
        }
        if j + 1 < ny && !seen[k + nx] {
            next.push(k + nx);
        }
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let to = next[rng.random_range(0..next.len())];
        match to {
            t if t + 1 == k => open.east[t] = true,
            t if t == k + 1 => open.east[k] = true,
            t if t + nx == k => open.north[t] = true,
            _ => open.north[k] = true,
        }
        seen[to] = true;
        stack.push(to);
    }
    open
}

/// The maximal runs `[a, b)` of `0..n` where `closed` holds.
fn runs(n: usize, closed: impl Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut from = None;
    for k in 0..=n {
        match (from, k < n && closed(k)) {
            (None, true) => from = Some(k),
            (Some(a), false) => {
                out.push((a, k));
                from = None;
            }
            _ => {}
        }
    }
    out
}

/// A U-shaped trap on the way from start (left) to goal (right), mouth to the start, with
/// lips turned in at the tips of its arms on some seeds; room to pass it on both sides.
/// `None` when the drawn trap leaves no such room (the caller draws again).
pub fn trap(rng: &mut ChaCha8Rng, name: String, [w, h]: P2) -> Option<Map> {
    let start = [0.8, rng.random_range(0.35 * h..0.65 * h)];
    let goal = [w - 0.8, rng.random_range(0.35 * h..0.65 * h)];
    let back = rng.random_range(0.55 * w..0.7 * w).min(w - 1.6);
    let yc = start[1] + (goal[1] - start[1]) * (back - start[0]) / (goal[0] - start[0]);
    // Inner half-width, with at least 0.7 m between each arm and the world's wall.
    let room = yc.min(h - yc) - 0.7;
    let half = rng.random_range(0.6..1.5f64).min(room);
    let depth = rng.random_range(1.0..2.5f64).min(back - start[0] - 1.2);
    if half < 0.5 || depth < 0.8 {
        return None;
    }
    let lip = rng.random_range(0.0..0.4 * half);
    let (x0, lo, hi) = (back - depth, yc - half, yc + half);
    let mut u = Vec::new();
    if lip > 0.05 {
        u.push([x0, lo + lip]);
    }
    u.extend([[x0, lo], [back, lo], [back, hi], [x0, hi]]);
    if lip > 0.05 {
        u.push([x0, hi - lip]);
    }
    let mut m = walled(name, [w, h], start, goal);
    m.wall_lines.push(u);
    Some(mirror(rng, m))
}

/// Rooms along a horizontal corridor, each with a door onto it and sometimes a desk; start
/// in a room below the corridor in the left half, goal in a room above it to the right.
pub fn office(rng: &mut ChaCha8Rng, name: String, [w, h]: P2) -> Option<Map> {
    let corridor = rng.random_range(1.0..1.4);
    let yc = rng.random_range(0.45 * h..0.55 * h);
    let (y0, y1) = (yc - 0.5 * corridor, yc + 0.5 * corridor);
    let k = ((w / 2.4).floor() as usize).max(2);
    let mut xs: Vec<f64> = (0..=k).map(|i| i as f64 * w / k as f64).collect();
    for x in &mut xs[1..k] {
        *x += rng.random_range(-0.2..0.2);
    }
    let below = |i: usize| [xs[i], 0.0, xs[i + 1], y0];
    let above = |i: usize| [xs[i], y1, xs[i + 1], h];
    let from = rng.random_range(0..k.div_ceil(2));
    let to = rng.random_range((from + 1).max(k / 2)..k);
    let start = inside(rng, below(from), 0.4);
    let goal = inside(rng, above(to), 0.4);
    let mut m = walled(name, [w, h], start, goal);
    for &x in &xs[1..k] {
        m.wall_lines.push(vec![[x, 0.0], [x, y0]]);
        m.wall_lines.push(vec![[x, y1], [x, h]]);
    }
    for (y, room) in [(y0, &below as &dyn Fn(usize) -> [f64; 4]), (y1, &above)] {
        let mut x = 0.0;
        for i in 0..k {
            let [a, _, b, _] = room(i);
            let door = rng.random_range(0.7..0.9);
            let at = rng.random_range(a + 0.2..(b - 0.2 - door).max(a + 0.21));
            m.wall_lines.push(vec![[x, y], [at, y]]);
            x = at + door;
            desk(rng, &mut m, room(i), [at + 0.5 * door, y]);
        }
        m.wall_lines.push(vec![[x, y], [w, y]]);
    }
    Some(mirror(rng, m))
}

/// A uniform point of the rectangle `[x0, y0, x1, y1]` at least `margin` from its sides.
fn inside(rng: &mut ChaCha8Rng, [x0, y0, x1, y1]: [f64; 4], margin: f64) -> P2 {
    [
        rng.random_range(x0 + margin..(x1 - margin).max(x0 + margin + 1e-3)),
        rng.random_range(y0 + margin..(y1 - margin).max(y0 + margin + 1e-3)),
    ]
}

/// On some seeds a desk in the room, clear of its door, the start and the goal.
fn desk(rng: &mut ChaCha8Rng, m: &mut Map, room: [f64; 4], door: P2) {
    if rng.random_range(0.0..1.0) < 0.4 {
        return;
    }
    let size: [f64; 2] = [rng.random_range(0.3..0.8), rng.random_range(0.3..0.6)];
    let r = 0.5 * size[0].hypot(size[1]);
    let c = inside(rng, room, r + 0.1);
    let near = |p: P2, d: f64| (p[0] - c[0]).hypot(p[1] - c[1]) < r + d;
    if near(door, 0.6) || near(m.start.pos(), 0.45) || near(m.goal, 0.45) {
        return;
    }
    m.boxes.push(BoxObs {
        center: c,
        size,
        angle: rng.random_range(0.0..std::f64::consts::PI),
    });
}

/// The map mirrored in x and/or y, one bit of the generator each.
fn mirror(rng: &mut ChaCha8Rng, mut m: Map) -> Map {
    let [_, _, w, h] = m.bounds;
    let flip = [rng.random_bool(0.5), rng.random_bool(0.5)];
    let f = |p: P2| {
        [
            if flip[0] { w - p[0] } else { p[0] },
            if flip[1] { h - p[1] } else { p[1] },
        ]
    };
    for line in &mut m.wall_lines {
        for p in line.iter_mut() {
            *p = f(*p);
        }
    }
    for b in &mut m.boxes {
        b.center = f(b.center);
        if flip[0] != flip[1] {
            b.angle = std::f64::consts::PI - b.angle;
        }
    }
    let s = f(m.start.pos());
    m.goal = f(m.goal);
    m.start = facing(s, m.goal);
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn runs_are_maximal() {
        let v = [true, true, false, true, false, false, true];
        assert_eq!(runs(v.len(), |k| v[k]), vec![(0, 2), (3, 4), (6, 7)]);
        assert_eq!(runs(3, |_| false), vec![]);
        assert_eq!(runs(3, |_| true), vec![(0, 3)]);
    }

    #[test]
    fn a_carved_maze_is_a_spanning_tree() {
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (nx, ny) = (5, 4);
            let p = carve(&mut rng, [nx, ny]);
            let edges = p.east.iter().chain(&p.north).filter(|&&o| o).count();
            assert_eq!(
                edges,
                nx * ny - 1,
                "a tree over the cells has n - 1 passages"
            );
            // No passage leads out of the maze.
            for j in 0..ny {
                assert!(!p.east[j * nx + nx - 1]);
            }
            assert!(p.north[(ny - 1) * nx..].iter().all(|&o| !o));
        }
    }
}
