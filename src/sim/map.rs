//! Maps: the `Map` type and its TOML map format (parsed with positioned errors, written
//! atomically), BARN JSON worlds, and the obstacle geometry of a map.

use super::geom::{box_corners, Circle, Geometry, P2};
use super::motion::Pose;
use super::RobotParams;
use crate::syntax::read_text;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use toml::Spanned;

mod error;
mod robot_table;
mod validate;

pub use error::MapError;
pub use robot_table::{load_robot_params, robot_params_from_toml_str};
use robot_table::{robot_error, RobotSection};
use validate::{finite, polygon_problem};

/// Default goal radius (m) when a map does not give one.
pub const DEFAULT_GOAL_RADIUS: f64 = 0.25;

/// The largest world side gpc accepts, in metres (planners and generators grid the world).
pub const MAX_WORLD_SIZE: f64 = 1000.0;
/// The most obstacles (boxes, circles, polygons and walls together) a map may have.
pub const MAX_OBSTACLES: usize = 100_000;
/// The most points a polygon or wall may have.
pub const MAX_POINTS: usize = 10_000;

/// A fixed-length array of numbers, refusing longer or shorter ones (TOML would silently drop
/// extra elements: `size = [7.0, 7.0, 99.0]`).
pub(crate) fn exact<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::invalid_length(n, &format!("exactly {N} numbers").as_str()))
}

fn exact_opt<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    exact::<D, N>(d).map(Some)
}

fn exact_points<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<P2>, D::Error> {
    let v = Vec::<Vec<f64>>::deserialize(d)?;
    v.into_iter()
        .map(|p| {
            let n = p.len();
            p.try_into().map_err(|_| {
                serde::de::Error::invalid_length(n, &"points of exactly 2 numbers [x, y]")
            })
        })
        .collect()
}

/// A rotated rectangular obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxObs {
    /// Centre (m).
    #[serde(deserialize_with = "exact")]
    pub center: P2,
    /// Full extent along its own x and y axes (m).
    #[serde(deserialize_with = "exact")]
    pub size: P2,
    /// Rotation (rad, counter-clockwise).
    #[serde(default)]
    pub angle: f64,
}

/// A disc obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleObs {
    /// Centre (m).
    #[serde(deserialize_with = "exact")]
    pub center: P2,
    /// Radius (m).
    pub radius: f64,
}

/// A map: world bounds, start, goal, robot parameters and obstacles.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// Map name.
    pub name: String,
    /// `[xmin, ymin, xmax, ymax]` (m).
    pub bounds: [f64; 4],
    /// Solid walls on the border.
    pub walls: bool,
    /// Robot start pose.
    pub start: Pose,
    /// Goal position (m).
    pub goal: P2,
    /// The goal is reached when the robot's centre is this close (m).
    pub goal_radius: f64,
    /// Robot parameters (defaults overridden by the map's `[robot]` table).
    pub robot: RobotParams,
    /// Rectangular obstacles.
    pub boxes: Vec<BoxObs>,
    /// Disc obstacles.
    pub circles: Vec<CircleObs>,
    /// Solid polygons (counter-clockwise or clockwise, simple).
    pub polygons: Vec<Vec<P2>>,
    /// Thin walls: open polylines.
    pub wall_lines: Vec<Vec<P2>>,
    /// File the map came from, if any.
    pub source: Option<PathBuf>,
}

// ---------------------------------------------------------------------------------------------
// TOML file structure.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    name: Option<String>,
    world: Spanned<WorldFile>,
    robot: Option<Spanned<RobotSection>>,
    goal: Spanned<GoalFile>,
    #[serde(default, rename = "box")]
    boxes: Vec<Spanned<BoxObs>>,
    #[serde(default, rename = "circle")]
    circles: Vec<Spanned<CircleObs>>,
    #[serde(default, rename = "polygon")]
    polygons: Vec<Spanned<PointsFile>>,
    #[serde(default, rename = "wall")]
    walls: Vec<Spanned<PointsFile>>,
}

/// A map as [`Map::to_toml`] writes it: [`MapFile`]'s tables in the file's order, every
/// obstacle list left out when empty.
#[derive(Serialize)]
struct MapOut<'a> {
    name: &'a str,
    world: WorldFile,
    robot: RobotSection,
    goal: GoalFile,
    #[serde(rename = "box", skip_serializing_if = "<[_]>::is_empty")]
    boxes: &'a [BoxObs],
    #[serde(rename = "circle", skip_serializing_if = "<[_]>::is_empty")]
    circles: &'a [CircleObs],
    #[serde(rename = "polygon", skip_serializing_if = "Vec::is_empty")]
    polygons: Vec<PointsFile>,
    #[serde(rename = "wall", skip_serializing_if = "Vec::is_empty")]
    walls: Vec<PointsFile>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    #[serde(
        default,
        deserialize_with = "exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    size: Option<[f64; 2]>,
    #[serde(
        default,
        deserialize_with = "exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    bounds: Option<[f64; 4]>,
    #[serde(default)]
    walls: bool,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GoalFile {
    #[serde(deserialize_with = "exact")]
    pub at: [f64; 2],
    pub radius: Option<f64>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct PointsFile {
    #[serde(deserialize_with = "exact_points")]
    points: Vec<[f64; 2]>,
}

/// Side file of a ROS map: `[robot]` (start and overrides) and `[goal]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SideFile {
    pub name: Option<String>,
    pub robot: Option<Spanned<RobotSection>>,
    pub goal: Option<Spanned<GoalFile>>,
    pub ros: Option<RosSide>,
}

/// `[ros]` table of a ROS map's side file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RosSide {
    /// `"occupied"` (default) or `"free"`.
    pub unknown: Option<String>,
}

/// Errors in the text of one TOML map, at the table they are about; the steps of
/// [`Map::from_toml_str`] that check a table.
struct Located<'a> {
    src: &'a str,
    path: &'a str,
}

impl Located<'_> {
    fn at(&self, span: std::ops::Range<usize>, field: &str, msg: String) -> MapError {
        MapError::at(self.path, self.src, span.start, field, msg)
    }

    /// At the table `span` if there is one, else without a place.
    fn in_table(&self, span: Option<std::ops::Range<usize>>, field: &str, msg: String) -> MapError {
        match span {
            Some(s) => self.at(s, field, msg),
            None => MapError::Invalid {
                path: self.path.into(),
                field: field.into(),
                message: msg,
            },
        }
    }

    /// The `[world]` table's bounds, from its `size` or its `bounds`.
    fn bounds(
        &self,
        world: &WorldFile,
        span: std::ops::Range<usize>,
    ) -> Result<[f64; 4], MapError> {
        let bounds = match (world.size, world.bounds) {
            (Some(s), None) => [0.0, 0.0, s[0], s[1]],
            (None, Some(b)) => b,
            (Some(_), Some(_)) => {
                let msg = "give either `size` or `bounds`, not both".into();
                return Err(self.at(span, "world", msg));
            }
            (None, None) => {
                let msg = "missing `size = [w, h]` or `bounds = [xmin, ymin, xmax, ymax]`".into();
                return Err(self.at(span, "world", msg));
            }
        };
        if !finite(&bounds) || bounds[2] <= bounds[0] || bounds[3] <= bounds[1] {
            let msg = format!("the world must have positive finite size, got bounds {bounds:?}");
            return Err(self.at(span, "world", msg));
        }
        Ok(bounds)
    }

    /// The `[[box]]` and `[[circle]]` tables, checked and added to `m`.
    fn obstacles(
        &self,
        boxes: &[Spanned<BoxObs>],
        circles: &[Spanned<CircleObs>],
        m: &mut Map,
    ) -> Result<(), MapError> {
        for (i, b) in boxes.iter().enumerate() {
            let v = b.get_ref();
            if !finite(&v.center) || !finite(&v.size) || !v.angle.is_finite() {
                let msg = "non-finite value".into();
                return Err(self.at(b.span(), &format!("box[{i}]"), msg));
            }
            if v.size[0] <= 0.0 || v.size[1] <= 0.0 {
                let msg = format!("sizes must be > 0, got {:?}", v.size);
                return Err(self.at(b.span(), &format!("box[{i}].size"), msg));
            }
            m.boxes.push(*v);
        }
        for (i, c) in circles.iter().enumerate() {
            let v = c.get_ref();
            if !(finite(&v.center) && v.radius.is_finite() && v.radius > 0.0) {
                let msg = format!("radius must be finite and > 0, got {}", v.radius);
                return Err(self.at(c.span(), &format!("circle[{i}].radius"), msg));
            }
            m.circles.push(*v);
        }
        Ok(())
    }

    /// The `[[polygon]]` and `[[wall]]` tables, checked and added to `m`.
    fn lines(
        &self,
        polygons: &[Spanned<PointsFile>],
        walls: &[Spanned<PointsFile>],
        m: &mut Map,
    ) -> Result<(), MapError> {
        for (i, p) in polygons.iter().enumerate() {
            let pts = &p.get_ref().points;
            if let Some(msg) = polygon_problem(pts) {
                return Err(self.at(p.span(), &format!("polygon[{i}]"), msg));
            }
            m.polygons.push(pts.clone());
        }
        for (i, w) in walls.iter().enumerate() {
            let pts = &w.get_ref().points;
            if pts.len() < 2 || !pts.iter().all(|p| finite(p)) {
                let msg = "a wall needs at least 2 finite points".into();
                return Err(self.at(w.span(), &format!("wall[{i}].points"), msg));
            }
            m.wall_lines.push(pts.clone());
        }
        Ok(())
    }
}

impl Map {
    /// Reads and parses a TOML map file.
    pub fn from_toml_file(path: &Path) -> Result<Map, MapError> {
        let src = read_text(path)?;
        let mut m = Map::from_toml_str(&src, &path.display().to_string())?;
        m.source = Some(path.to_path_buf());
        Ok(m)
    }

    /// Parses a TOML map; `path` is only used in error messages.
    pub fn from_toml_str(src: &str, path: &str) -> Result<Map, MapError> {
        let f: MapFile = toml::from_str(src).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            MapError::at(path, src, at, "", e.message().trim().to_string())
        })?;
        let at = Located { src, path };
        let wspan = f.world.span();
        let world = f.world.into_inner();
        let bounds = at.bounds(&world, wspan.clone())?;
        let (rspan, robot) = match f.robot {
            Some(r) => (Some(r.span()), r.into_inner()),
            None => (None, RobotSection::default()),
        };
        let params = robot.params();
        let rerr = |field: &str, msg: String| at.in_table(rspan.clone(), field, msg);
        if let (Err((key, msg)), Some(span)) = (params.check(), &rspan) {
            return Err(robot_error(src, path, span.clone(), key, msg));
        }
        params.validate().map_err(|m| rerr("robot", m))?;
        let start = robot
            .start
            .ok_or_else(|| rerr("robot.start", "missing `start = [x, y, heading]`".into()))?;
        let gspan = f.goal.span();
        let goal = f.goal.into_inner();
        let mut m = Map {
            name: f.name.unwrap_or_else(|| {
                Path::new(path)
                    .file_stem()
                    .map_or("map".into(), |s| s.to_string_lossy().into_owned())
            }),
            bounds,
            walls: world.walls,
            start: Pose::from_array(start),
            goal: goal.at,
            goal_radius: goal.radius.unwrap_or(DEFAULT_GOAL_RADIUS),
            robot: params,
            boxes: Vec::new(),
            circles: Vec::new(),
            polygons: Vec::new(),
            wall_lines: Vec::new(),
            source: None,
        };
        at.obstacles(&f.boxes, &f.circles, &mut m)?;
        at.lines(&f.polygons, &f.walls, &mut m)?;
        // Semantic checks, at the table they are about.
        m.check_semantics().map_err(|(field, msg)| {
            let span = if field.starts_with("goal") {
                Some(gspan.clone())
            } else if field.starts_with("robot") {
                rspan.clone()
            } else if field == "world" {
                Some(wspan.clone())
            } else {
                None
            };
            at.in_table(span, &field, msg)
        })?;
        Ok(m)
    }

    /// The obstacles as primitives: box and polygon edges, thin walls, border walls, discs.
    pub fn geometry(&self) -> Geometry {
        let mut g = Geometry::default();
        for b in &self.boxes {
            g.add_polygon(&box_corners(b.center, b.size, b.angle));
        }
        for p in &self.polygons {
            g.add_polygon(p);
        }
        for w in &self.wall_lines {
            g.add_polyline(w);
        }
        if self.walls {
            let [x0, y0, x1, y1] = self.bounds;
            g.add_polyline(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]);
        }
        for c in &self.circles {
            g.circles_mut().push(Circle {
                c: c.center,
                r: c.radius,
            });
        }
        g
    }

    /// D_max: the largest distance from the goal to any point of the map, i.e. to the farthest
    /// corner of the bounds.
    pub fn d_max(&self) -> f64 {
        let [x0, y0, x1, y1] = self.bounds;
        [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
            .iter()
            .map(|c| (c[0] - self.goal[0]).hypot(c[1] - self.goal[1]))
            .fold(0.0, f64::max)
    }

    /// World width and height (m).
    pub fn size(&self) -> P2 {
        [
            self.bounds[2] - self.bounds[0],
            self.bounds[3] - self.bounds[1],
        ]
    }

    /// The map in the TOML map format (round-trips through [`Map::from_toml_str`]): the
    /// world's `size` when it starts at the origin, else its `bounds`; robot parameters only
    /// where they differ from the default.
    pub fn to_toml(&self) -> String {
        let [x0, y0, x1, y1] = self.bounds;
        let at_origin = x0 == 0.0 && y0 == 0.0;
        let points = |list: &[Vec<P2>]| {
            let points = |p: &Vec<P2>| PointsFile { points: p.clone() };
            list.iter().map(points).collect()
        };
        let out = MapOut {
            name: &self.name,
            world: WorldFile {
                size: at_origin.then_some([x1, y1]),
                bounds: (!at_origin).then_some(self.bounds),
                walls: self.walls,
            },
            robot: RobotSection::of(self.start, &self.robot),
            goal: GoalFile {
                at: self.goal,
                radius: Some(self.goal_radius),
            },
            boxes: &self.boxes,
            circles: &self.circles,
            polygons: points(&self.polygons),
            walls: points(&self.wall_lines),
        };
        // Not `to_string_pretty`: it writes every array one element a line.
        toml::to_string(&out).expect("a map is plain TOML data")
    }

    /// Writes [`Map::to_toml`] to `path` atomically (temporary file, then rename).
    pub fn save_toml(&self, path: &Path) -> Result<(), MapError> {
        write_atomic(path, self.to_toml().as_bytes())
    }

    /// Loads a BARN world converted to JSON (`bounds`, `start`, `goal`, `goal_radius`,
    /// `circles: [[x, y, r], ...]`); BARN worlds have no walls.
    pub fn from_barn_file(path: &Path) -> Result<Map, MapError> {
        #[derive(Deserialize)]
        struct Barn {
            name: Option<String>,
            bounds: [f64; 4],
            start: [f64; 3],
            goal: [f64; 2],
            goal_radius: Option<f64>,
            circles: Vec<[f64; 3]>,
        }
        let src = read_text(path)?;
        let pstr = path.display().to_string();
        let b: Barn = serde_json::from_str(&src).map_err(|e| {
            // serde_json reports 1-based line and column.
            let at = src
                .split_inclusive('\n')
                .take(e.line().saturating_sub(1))
                .map(str::len)
                .sum::<usize>()
                + e.column().saturating_sub(1);
            MapError::at(&pstr, &src, at, "", e.to_string())
        })?;
        let m = Map {
            name: b.name.unwrap_or_else(|| {
                path.file_stem()
                    .map_or("barn".into(), |s| s.to_string_lossy().into_owned())
            }),
            bounds: b.bounds,
            walls: false,
            start: Pose::from_array(b.start),
            goal: b.goal,
            goal_radius: b.goal_radius.unwrap_or(1.0),
            robot: RobotParams::default(),
            boxes: Vec::new(),
            circles: b
                .circles
                .iter()
                .map(|c| CircleObs {
                    center: [c[0], c[1]],
                    radius: c[2],
                })
                .collect(),
            polygons: Vec::new(),
            wall_lines: Vec::new(),
            source: Some(path.to_path_buf()),
        };
        m.check_semantics().map_err(|(field, message)| {
            // BARN's keys: start, goal, goal_radius, circles, bounds.
            let key = match field.split(['.', '[']).next().unwrap_or("") {
                "robot" => "start",
                "goal" if field == "goal.radius" => "goal_radius",
                "goal" => "goal",
                "circle" => "circles",
                _ => "bounds",
            };
            let at = crate::syntax::keys::json_key(&src, key).map_or(0, |s| s.start);
            MapError::at(&pstr, &src, at, &field, message)
        })?;
        Ok(m)
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), MapError> {
    crate::files::write_atomic(path, bytes).map_err(|e| MapError::io(path, e))
}

#[cfg(test)]
mod tests;
