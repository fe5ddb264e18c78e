//! A map's semantic checks: its limits, start and goal inside the world and clear of the
//! obstacles, every obstacle well formed; each problem named by the field it is about.

use super::{Map, MapError, MAX_OBSTACLES, MAX_POINTS, MAX_WORLD_SIZE};
use crate::sim::geom::{polygon_area, P2};
use crate::sim::motion::centre_distance;

impl Map {
    /// Checks a map's consistency: start and goal inside the world and free, goal radius > 0,
    /// robot parameters valid, obstacles well formed.
    pub fn validate(&self) -> Result<(), MapError> {
        self.check_semantics()
            .map_err(|(field, message)| MapError::Invalid {
                path: self
                    .source
                    .as_ref()
                    .map_or(format!("<map {}>", self.name), |p| p.display().to_string()),
                field,
                message,
            })
    }

    /// The first semantic problem: `(field, message)`.
    pub(crate) fn check_semantics(&self) -> Result<(), (String, String)> {
        self.check_limits()?;
        self.check_start_and_goal()?;
        self.check_obstacles()?;
        self.check_clearance()
    }

    /// Robot parameters, the world's size and the number of obstacles and points.
    fn check_limits(&self) -> Result<(), (String, String)> {
        let b = self.bounds;
        self.robot
            .validate()
            .map_err(|m| ("robot".to_string(), m))?;
        let [w, h] = self.size();
        if !(finite(&b) && w > 0.0 && h > 0.0 && w <= MAX_WORLD_SIZE && h <= MAX_WORLD_SIZE) {
            return Err((
                "world".into(),
                format!(
                    "the world {b:?} must have finite bounds and sides in (0, {MAX_WORLD_SIZE}] m"
                ),
            ));
        }
        let obstacles =
            self.boxes.len() + self.circles.len() + self.polygons.len() + self.wall_lines.len();
        if obstacles > MAX_OBSTACLES {
            return Err((
                "world".into(),
                format!("{obstacles} obstacles is more than the {MAX_OBSTACLES} a map may have"),
            ));
        }
        if let Some((i, p)) = self
            .polygons
            .iter()
            .chain(&self.wall_lines)
            .enumerate()
            .find(|(_, p)| p.len() > MAX_POINTS)
        {
            return Err((
                format!("polygon[{i}]"),
                format!("{} points is more than {MAX_POINTS}", p.len()),
            ));
        }
        Ok(())
    }

    /// Goal radius, and start and goal inside the world.
    fn check_start_and_goal(&self) -> Result<(), (String, String)> {
        let b = self.bounds;
        let inside = |p: P2| p[0] >= b[0] && p[0] <= b[2] && p[1] >= b[1] && p[1] <= b[3];
        if !(self.goal_radius.is_finite() && self.goal_radius > 0.0) {
            return Err((
                "goal.radius".into(),
                format!("must be finite and > 0, got {}", self.goal_radius),
            ));
        }
        if !finite(&self.goal) || !inside(self.goal) {
            return Err((
                "goal.at".into(),
                format!("goal {:?} is outside the world {:?}", self.goal, b),
            ));
        }
        let s = [self.start.x, self.start.y, self.start.theta];
        if !finite(&s) || !inside(self.start.pos()) {
            return Err((
                "robot.start".into(),
                format!("start {:?} is outside the world {:?}", s, b),
            ));
        }
        Ok(())
    }

    /// Every obstacle well formed.
    fn check_obstacles(&self) -> Result<(), (String, String)> {
        for (i, c) in self.circles.iter().enumerate() {
            if !(c.radius.is_finite() && c.radius > 0.0) {
                return Err((format!("circle[{i}].radius"), "must be > 0".into()));
            }
            if !finite(&c.center) {
                return Err((format!("circle[{i}].center"), "must be finite".into()));
            }
        }
        for (i, bx) in self.boxes.iter().enumerate() {
            if !(bx.size[0] > 0.0 && bx.size[1] > 0.0 && finite(&bx.size)) {
                return Err((format!("box[{i}].size"), "must be finite and > 0".into()));
            }
            if !(finite(&bx.center) && bx.angle.is_finite()) {
                return Err((
                    format!("box[{i}]"),
                    "centre and angle must be finite".into(),
                ));
            }
        }
        for (i, p) in self.polygons.iter().enumerate() {
            if let Some(msg) = polygon_problem(p) {
                return Err((format!("polygon[{i}]"), msg));
            }
        }
        Ok(())
    }

    /// Start and goal clear of the obstacles, the start by the robot's body.
    fn check_clearance(&self) -> Result<(), (String, String)> {
        let g = self.geometry();
        let r = self.robot.body_radius;
        if g.inside_solid(self.start.pos()) {
            return Err((
                "robot.start".into(),
                format!("start {:?} is inside an obstacle", self.start.pos()),
            ));
        }
        let d = centre_distance(&g, self.start.pos());
        if d < r {
            return Err((
                "robot.start".into(),
                format!(
                    "the robot body (radius {r} m) at {:?} overlaps an obstacle (clearance {:.4} m)",
                    self.start.pos(),
                    d - r
                ),
            ));
        }
        if g.inside_solid(self.goal) {
            return Err((
                "goal.at".into(),
                format!("goal {:?} is inside an obstacle", self.goal),
            ));
        }
        Ok(())
    }
}

pub(super) fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

pub(super) fn polygon_problem(pts: &[P2]) -> Option<String> {
    if pts.len() < 3 {
        return Some(format!(
            "a polygon needs at least 3 points, got {}",
            pts.len()
        ));
    }
    if !pts.iter().all(|p| finite(p)) {
        return Some("non-finite point".into());
    }
    if polygon_area(pts).abs() < 1e-9 {
        return Some("degenerate polygon (zero area)".into());
    }
    // Simple (non-self-intersecting) check: no two non-adjacent edges cross.
    let n = pts.len();
    for i in 0..n {
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            if segments_cross(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]) {
                return Some(format!(
                    "self-intersecting polygon (edges {i} and {j} cross)"
                ));
            }
        }
    }
    None
}

fn segments_cross(a: P2, b: P2, c: P2, d: P2) -> bool {
    use crate::sim::geom::{cross, sub};
    let d1 = cross(sub(b, a), sub(c, a));
    let d2 = cross(sub(b, a), sub(d, a));
    let d3 = cross(sub(d, c), sub(a, c));
    let d4 = cross(sub(d, c), sub(b, c));
    (d1 > 0.0) != (d2 > 0.0) && (d3 > 0.0) != (d4 > 0.0) && d1 != 0.0 && d2 != 0.0
}
