//! Maps: the TOML map format (parse, validate with positioned errors, write atomically), BARN
//! JSON worlds, dispatch to the ROS map_server loader, and the obstacle geometry of a map.

use super::geom::{box_corners, polygon_area, Circle, Geometry, P2};
use super::motion::{centre_distance, Pose};
use super::RobotParams;
use crate::syntax::{read_text, Diagnostic, SourceError, Span};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use toml::Spanned;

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

/// Errors from loading, validating or writing maps; the display names file, line and column.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A syntax or type error, or a semantic error in a specific place of a text file.
    #[error("{diag}")]
    At {
        /// The field concerned (dotted path like `box[2].size`), empty if unknown.
        field: String,
        /// The message with its place.
        diag: Box<Diagnostic>,
    },
    /// A map file that could not be read as text.
    #[error(transparent)]
    Source(#[from] SourceError),
    /// A semantic error without a position (e.g. a programmatically built map).
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The file, or `<map NAME>`.
        path: String,
        /// The field concerned.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A file with an unsupported extension.
    #[error("{path}: unknown map format (expected .toml, .yaml/.yml or .json)")]
    UnknownFormat {
        /// The file.
        path: String,
    },
    /// Map generation found no solvable map.
    #[error("map generation failed: {0}")]
    Generation(String),
}

impl MapError {
    /// Line and column (1-based) of a positioned error.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            MapError::At { diag, .. } => Some((diag.line, diag.col)),
            MapError::Source(SourceError::Encoding(d)) => Some((d.line, d.col)),
            _ => None,
        }
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> MapError {
        MapError::Io {
            path: path.display().to_string(),
            source,
        }
    }

    /// A positioned error at byte offset `at` of `src`.
    pub(crate) fn at(path: &str, src: &str, at: usize, field: &str, message: String) -> MapError {
        let message = if field.is_empty() {
            message
        } else {
            format!("{field}: {message}")
        };
        MapError::At {
            field: field.to_string(),
            diag: Box::new(Diagnostic::new(src, Path::new(path), Span::at(at), message)),
        }
    }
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

/// The `[robot]` table of a map or side file: the start pose plus any `RobotParams` field
/// (written only where it differs from the default).
#[derive(Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotSection {
    #[serde(default, deserialize_with = "exact_opt")]
    pub start: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    axle_length: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    body_radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_wheel_speed: Option<f64>,
    #[serde(
        default,
        deserialize_with = "exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    laser_offset: Option<[f64; 2]>,
}

impl RobotSection {
    pub(crate) fn params(&self) -> RobotParams {
        let d = RobotParams::default();
        RobotParams {
            wheel_radius: self.wheel_radius.unwrap_or(d.wheel_radius),
            axle_length: self.axle_length.unwrap_or(d.axle_length),
            body_radius: self.body_radius.unwrap_or(d.body_radius),
            max_wheel_speed: self.max_wheel_speed.unwrap_or(d.max_wheel_speed),
            laser_offset: self.laser_offset.unwrap_or(d.laser_offset),
        }
    }

    /// The table of a robot at `start`: the parameters that differ from the default.
    fn of(start: Pose, r: &RobotParams) -> RobotSection {
        let d = RobotParams::default();
        let differs = |v: f64, dv: f64| (v != dv).then_some(v);
        RobotSection {
            start: Some([start.x, start.y, start.theta]),
            wheel_radius: differs(r.wheel_radius, d.wheel_radius),
            axle_length: differs(r.axle_length, d.axle_length),
            body_radius: differs(r.body_radius, d.body_radius),
            max_wheel_speed: differs(r.max_wheel_speed, d.max_wheel_speed),
            laser_offset: (r.laser_offset != d.laser_offset).then_some(r.laser_offset),
        }
    }
}

/// An invalid robot parameter, at its key in the `[robot]` table (else at the table).
fn robot_error(
    src: &str,
    path: &str,
    table: std::ops::Range<usize>,
    key: &str,
    msg: String,
) -> MapError {
    let at = crate::syntax::keys::toml_key(src, &format!("robot.{key}"))
        .filter(|s| table.contains(&s.start))
        .map_or(table.start, |s| s.start);
    MapError::at(path, src, at, "robot", msg)
}

/// Robot parameters from the `[robot]` table of a TOML file: a map, or a file of its own
/// holding only that table (`gpc compile --robot`). The table's names and defaults are the
/// map format's; other tables and `start` are ignored; a bad value is an error at its key.
pub fn robot_params_from_toml_str(src: &str, path: &str) -> Result<RobotParams, MapError> {
    #[derive(Deserialize)]
    struct RobotFile {
        robot: Option<Spanned<RobotSection>>,
    }
    let f: RobotFile = toml::from_str(src).map_err(|e| {
        let at = e.span().map_or(0, |s| s.start);
        MapError::at(path, src, at, "", e.message().trim().to_string())
    })?;
    let robot = f.robot.ok_or_else(|| {
        MapError::at(
            path,
            src,
            0,
            "robot",
            "no [robot] table (wheel_radius, axle_length, body_radius, max_wheel_speed, \
             laser_offset; each defaults to the simulator's robot)"
                .into(),
        )
    })?;
    let span = robot.span();
    let params = robot.into_inner().params();
    params
        .check()
        .map_err(|(key, msg)| robot_error(src, path, span, key, msg))?;
    Ok(params)
}

/// [`robot_params_from_toml_str`] of a file.
pub fn load_robot_params(path: &Path) -> Result<RobotParams, MapError> {
    let src = read_text(path)?;
    robot_params_from_toml_str(&src, &path.display().to_string())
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

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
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

fn polygon_problem(pts: &[P2]) -> Option<String> {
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
    use super::geom::{cross, sub};
    let d1 = cross(sub(b, a), sub(c, a));
    let d2 = cross(sub(b, a), sub(d, a));
    let d3 = cross(sub(d, c), sub(a, c));
    let d4 = cross(sub(d, c), sub(b, c));
    (d1 > 0.0) != (d2 > 0.0) && (d3 > 0.0) != (d4 > 0.0) && d1 != 0.0 && d2 != 0.0
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), MapError> {
    crate::files::write_atomic(path, bytes).map_err(|e| MapError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
name = "t"
[world]
size = [6.0, 6.0]
walls = true
[robot]
start = [0.5, 0.5, 0.785]
[goal]
at = [5.5, 5.5]
radius = 0.25
[[box]]
center = [2.0, 3.0]
size = [0.8, 0.4]
[[circle]]
center = [4.0, 2.0]
radius = 0.3
[[polygon]]
points = [[1.0, 1.0], [2.0, 1.0], [1.5, 2.0]]
[[wall]]
points = [[3.0, 4.0], [3.0, 5.0]]
"#;

    #[test]
    fn parse_and_roundtrip() {
        let m = Map::from_toml_str(OK, "t.toml").unwrap();
        assert_eq!(m.boxes.len(), 1);
        assert_eq!(m.geometry().segments().len(), 4 + 3 + 1 + 4);
        let back = Map::from_toml_str(&m.to_toml(), "t2.toml").unwrap();
        assert_eq!(back, m);
        assert!((m.d_max() - (5.5f64.hypot(5.5))).abs() < 1e-12);
    }

    /// What `to_toml` writes, byte for byte: every table and list, robot parameters only
    /// where they differ from the default, `bounds` for a world away from the origin, a name
    /// with quotes as a literal string.
    const WRITTEN: &str = r#"name = 't "q"'

[world]
bounds = [-1.0, 0.5, 6.0, 6.0]
walls = true

[robot]
start = [1.0, 1.0, -0.0]
wheel_radius = 0.07
laser_offset = [0.05, 0.01]

[goal]
at = [5.0, 5.0]
radius = 0.3

[[box]]
center = [3.0, 3.0]
size = [0.5, 1.0]
angle = 0.25

[[circle]]
center = [2.0, 4.5]
radius = 0.2

[[polygon]]
points = [[4.0, 1.0], [5.0, 1.0], [5.0, 2.0]]

[[wall]]
points = [[0.0, 5.5], [1.0, 5.5]]
"#;

    #[test]
    fn to_toml_writes_the_documented_layout() {
        let m = Map::from_toml_str(WRITTEN, "w.toml").unwrap();
        assert_eq!(m.to_toml(), WRITTEN);
        // A number below 1e-5 is written positionally (the toml crate's notation), the same
        // value read back.
        let mut tiny = m.clone();
        tiny.boxes[0].center[1] = 5.551115123125783e-17;
        let text = tiny.to_toml();
        assert!(text.contains("center = [3.0, 0.00000000000000005551115123125783]"));
        assert_eq!(Map::from_toml_str(&text, "w.toml").unwrap(), tiny);
    }

    #[test]
    fn robot_tables_give_parameters_and_located_errors() {
        let p = robot_params_from_toml_str("[robot]\nwheel_radius = 0.05\n", "r.toml").unwrap();
        assert_eq!(p.wheel_radius, 0.05);
        assert_eq!(p.axle_length, RobotParams::default().axle_length);
        // A whole map works too: its other tables are not the robot's business.
        let m = robot_params_from_toml_str(OK, "m.toml").unwrap();
        assert_eq!(m, RobotParams::default());
        let e = robot_params_from_toml_str(
            "[robot]\nbody_radius = 0.1\naxle_length = -1.0\n",
            "r.toml",
        )
        .unwrap_err();
        assert_eq!(e.position(), Some((3, 1)), "{e}");
        assert!(
            e.to_string()
                .contains("robot.axle_length must be finite and > 0"),
            "{e}"
        );
        let e =
            robot_params_from_toml_str("[robot]\nwheel_radius = \"big\"\n", "r.toml").unwrap_err();
        assert_eq!(e.position().map(|p| p.0), Some(2), "{e}");
        let e = robot_params_from_toml_str("[robot]\nwheel_radiu = 1.0\n", "r.toml").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
        let e = robot_params_from_toml_str("[robt]\nwheel_radius = 1.0\n", "r.toml").unwrap_err();
        assert!(e.to_string().contains("no [robot] table"), "{e}");
    }

    #[test]
    fn positions_are_one_based() {
        let e = MapError::at("m.toml", "ab\ncd", 4, "", "x".into());
        assert_eq!(e.position(), Some((2, 2)));
    }
}
