//! ROS map_server maps: the YAML description (read with saphyr, each value located), PGM
//! (P2/P5) and PNG images, trinary thresholding, and merging occupied cells into a few boxes.

pub use super::cells::merge_cells;
use super::map::{BoxObs, GoalFile, Map, MapError, SideFile, DEFAULT_GOAL_RADIUS};
use super::motion::Pose;
use super::RobotParams;
use saphyr::{LoadableYamlNode, MarkedYaml, Scalar, YamlData};
use std::path::Path;

/// Start and goal given programmatically for a ROS map (instead of a side file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RosStartGoal {
    /// Start pose.
    pub start: Pose,
    /// Goal position.
    pub goal: [f64; 2],
    /// Goal radius.
    pub goal_radius: f64,
    /// Treat unknown cells (between the thresholds) as occupied (the default) or free.
    pub unknown_occupied: bool,
}

/// The fields of a map_server YAML file.
#[derive(Debug, Clone, PartialEq)]
pub struct RosMapYaml {
    /// Image file, relative to the YAML file.
    pub image: String,
    /// Metres per cell.
    pub resolution: f64,
    /// `[x, y, yaw]` of the lower-left pixel's corner.
    pub origin: [f64; 3],
    /// Invert the image's meaning.
    pub negate: bool,
    /// Occupancy probability above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free.
    pub free_thresh: f64,
    /// `trinary` (default), `scale` or `raw`.
    pub mode: String,
}

fn bad(path: &Path, src: &str, at: usize, field: &str, msg: String) -> MapError {
    MapError::at(&path.display().to_string(), src, at, field, msg)
}

/// Where the YAML's values are (byte offsets), for errors found after parsing.
#[derive(Debug, Clone, Copy, Default)]
struct YamlPlaces {
    image: usize,
    resolution: usize,
    origin: usize,
}

/// Parses map_server's YAML: a mapping whose keys are the fields of [`RosMapYaml`] (unknown
/// keys are ignored, as map_server ignores them). Values are read as map_server's yaml-cpp
/// reads them: a number may be quoted, `negate` is 0, 1, true or false.
pub fn parse_ros_yaml(src: &str, path: &Path) -> Result<RosMapYaml, MapError> {
    parse_located(src, path).map(|(y, _)| y)
}

fn parse_located(src: &str, path: &Path) -> Result<(RosMapYaml, YamlPlaces), MapError> {
    let docs = MarkedYaml::load_from_str(src).map_err(|e| {
        let at = byte_at(src, e.marker().index());
        bad(path, src, at, "", e.info().to_string())
    })?;
    let Some(YamlData::Mapping(fields)) = docs.first().map(|d| &d.data) else {
        let at = docs
            .first()
            .map_or(0, |d| byte_at(src, d.span.start.index()));
        return Err(bad(path, src, at, "", "expected `key: value` lines".into()));
    };
    let v = Values { src, path };
    let mut y = RosMapYaml {
        image: String::new(),
        resolution: 0.0,
        origin: [0.0; 3],
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode: "trinary".into(),
    };
    let mut at = YamlPlaces::default();
    let (mut image, mut resolution, mut origin, mut mode) = (None, None, None, None);
    for (k, node) in fields {
        let YamlData::Value(Scalar::String(k)) = &k.data else {
            continue;
        };
        let here = byte_at(src, node.span.start.index());
        match k.as_ref() {
            "image" => image = Some((v.text(k, node)?, here)),
            "resolution" => resolution = Some((v.number(k, node)?, here)),
            "origin" => origin = Some((v.origin(node)?, here)),
            "negate" => y.negate = v.truth(k, node)?,
            "occupied_thresh" => y.occupied_thresh = v.number(k, node)?,
            "free_thresh" => y.free_thresh = v.number(k, node)?,
            "mode" => mode = Some((v.text(k, node)?, here)),
            _ => {}
        }
    }
    let need = |f: &str| bad(path, src, 0, f, format!("missing `{f}`"));
    (y.image, at.image) = image.ok_or_else(|| need("image"))?;
    (y.resolution, at.resolution) = resolution.ok_or_else(|| need("resolution"))?;
    (y.origin, at.origin) = origin.ok_or_else(|| need("origin"))?;
    if !(y.resolution.is_finite() && y.resolution > 0.0) {
        let m = "resolution must be > 0".into();
        return Err(bad(path, src, at.resolution, "resolution", m));
    }
    if let Some((m, m_at)) = mode {
        if !matches!(m.as_str(), "trinary" | "scale" | "raw") {
            let msg = format!("mode must be trinary, scale or raw, got `{m}`");
            return Err(bad(path, src, m_at, "mode", msg));
        }
        y.mode = m;
    }
    Ok((y, at))
}

/// The byte offset of the `chars`-th character of `src` (the parser counts characters).
fn byte_at(src: &str, chars: usize) -> usize {
    src.char_indices().nth(chars).map_or(src.len(), |(b, _)| b)
}

/// Reads the values of one YAML text, each error at its value with the value's text.
struct Values<'a> {
    src: &'a str,
    path: &'a Path,
}

impl Values<'_> {
    fn error(&self, node: &MarkedYaml, field: &str, expected: &str) -> MapError {
        let got = match &node.data {
            YamlData::Sequence(xs) => format!("a list of {} values", xs.len()),
            YamlData::Mapping(_) => "a mapping".into(),
            _ => match self.source(node).trim() {
                "" => "nothing".into(),
                t => format!("`{t}`"),
            },
        };
        let msg = format!("expected {expected}, got {got}");
        let at = byte_at(self.src, node.span.start.index());
        bad(self.path, self.src, at, field, msg)
    }

    /// The node's text as written (for a scalar; a collection's span ends before its last
    /// bracket).
    fn source(&self, node: &MarkedYaml) -> String {
        let (from, to) = (node.span.start.index(), node.span.end.index());
        self.src.chars().skip(from).take(to - from).collect()
    }

    /// The scalar's text as written (a number or a truth value included).
    fn text(&self, field: &str, node: &MarkedYaml) -> Result<String, MapError> {
        match &node.data {
            YamlData::Value(Scalar::String(s)) => Ok(s.to_string()),
            YamlData::Value(Scalar::Null) => Err(self.error(node, field, "a text")),
            YamlData::Value(_) => Ok(self.source(node)),
            _ => Err(self.error(node, field, "a text")),
        }
    }

    fn number(&self, field: &str, node: &MarkedYaml) -> Result<f64, MapError> {
        let x = match &node.data {
            YamlData::Value(Scalar::FloatingPoint(x)) => Some(x.into_inner()),
            YamlData::Value(Scalar::Integer(i)) => Some(*i as f64),
            // Quoted: yaml-cpp reads the text as a number all the same.
            YamlData::Value(Scalar::String(s)) => s.trim().parse().ok(),
            _ => None,
        };
        x.ok_or_else(|| self.error(node, field, "a number"))
    }

    fn truth(&self, field: &str, node: &MarkedYaml) -> Result<bool, MapError> {
        match &node.data {
            YamlData::Value(Scalar::Boolean(b)) => Ok(*b),
            YamlData::Value(Scalar::Integer(i @ (0 | 1))) => Ok(*i == 1),
            YamlData::Value(Scalar::String(s)) => match s.as_ref() {
                "0" | "false" | "False" => Ok(false),
                "1" | "true" | "True" => Ok(true),
                _ => Err(self.error(node, field, "0 or 1")),
            },
            _ => Err(self.error(node, field, "0 or 1")),
        }
    }

    fn origin(&self, node: &MarkedYaml) -> Result<[f64; 3], MapError> {
        match &node.data {
            YamlData::Sequence(xs) if xs.len() == 3 => Ok([
                self.number("origin", &xs[0])?,
                self.number("origin", &xs[1])?,
                self.number("origin", &xs[2])?,
            ]),
            _ => Err(self.error(node, "origin", "[x, y, yaw]")),
        }
    }
}

/// A greyscale image, row 0 at the top.
struct Grey {
    w: usize,
    h: usize,
    max: u32,
    px: Vec<u32>,
}

fn parse_pgm(bytes: &[u8]) -> Result<Grey, String> {
    let mut pos = 0;
    let token = |pos: &mut usize| -> Option<String> {
        loop {
            while *pos < bytes.len() && bytes[*pos].is_ascii_whitespace() {
                *pos += 1;
            }
            if *pos < bytes.len() && bytes[*pos] == b'#' {
                while *pos < bytes.len() && bytes[*pos] != b'\n' {
                    *pos += 1;
                }
                continue;
            }
            break;
        }
        let st = *pos;
        while *pos < bytes.len() && !bytes[*pos].is_ascii_whitespace() {
            *pos += 1;
        }
        (st < *pos).then(|| String::from_utf8_lossy(&bytes[st..*pos]).into_owned())
    };
    let magic = token(&mut pos).ok_or("empty image")?;
    let num = |t: Option<String>| -> Result<u32, String> {
        t.ok_or("truncated PGM header")?
            .parse::<u32>()
            .map_err(|e| format!("bad PGM header number: {e}"))
    };
    let w = num(token(&mut pos))? as usize;
    let h = num(token(&mut pos))? as usize;
    let max = num(token(&mut pos))?;
    if w == 0 || h == 0 || max == 0 || max > 65535 {
        return Err(format!("bad PGM size {w}x{h} or maxval {max}"));
    }
    let n = pixels(w, h)?;
    let px = match magic.as_str() {
        "P2" => {
            let mut v = Vec::with_capacity(n);
            for _ in 0..n {
                v.push(num(token(&mut pos))?.min(max));
            }
            v
        }
        "P5" => {
            pos += 1; // single whitespace after maxval
            let bpp = if max > 255 { 2 } else { 1 };
            let data = bytes
                .get(pos..pos + n * bpp)
                .ok_or("truncated PGM pixel data")?;
            if bpp == 1 {
                data.iter().map(|&b| b as u32).collect()
            } else {
                data.chunks(2)
                    .map(|c| ((c[0] as u32) << 8) | c[1] as u32)
                    .collect()
            }
        }
        m => {
            return Err(format!(
                "unsupported image type `{m}` (expected P2 or P5 PGM, or PNG)"
            ))
        }
    };
    Ok(Grey { w, h, max, px })
}

/// The most pixels a map image may have (4096 × 4096).
pub const MAX_IMAGE_PIXELS: usize = 1 << 24;

/// `w × h`, refused above [`MAX_IMAGE_PIXELS`] before anything is allocated for it.
fn pixels(w: usize, h: usize) -> Result<usize, String> {
    match w.checked_mul(h) {
        Some(n) if n <= MAX_IMAGE_PIXELS => Ok(n),
        _ => Err(format!(
            "a {w}×{h} image is larger than the {MAX_IMAGE_PIXELS} pixels a map may have"
        )),
    }
}

fn parse_png(bytes: &[u8]) -> Result<Grey, String> {
    // The header's size, checked before the image is decoded.
    if let (Some(w), Some(h)) = (bytes.get(16..20), bytes.get(20..24)) {
        let dim = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize;
        pixels(dim(w), dim(h))?;
    }
    let pm = tiny_skia::Pixmap::decode_png(bytes).map_err(|e| format!("PNG: {e}"))?;
    let px = pm
        .pixels()
        .iter()
        .map(|p| {
            let c = p.demultiply();
            // map_server averages the colour channels.
            (c.red() as u32 + c.green() as u32 + c.blue() as u32) / 3
        })
        .collect();
    Ok(Grey {
        w: pm.width() as usize,
        h: pm.height() as usize,
        max: 255,
        px,
    })
}

/// Loads a map_server map: YAML, its image, and start/goal from `start_goal` or from the side
/// file `<stem>.toml` next to the YAML (`[robot] start`, optional robot overrides, `[goal]`).
/// Occupied cells become merged boxes; unknown cells (between the thresholds) are treated as
/// occupied. The world is the image's extent, without border walls.
pub fn load_ros_map(yaml: &Path, start_goal: Option<RosStartGoal>) -> Result<Map, MapError> {
    let src = crate::syntax::read_text(yaml)?;
    let (y, at) = parse_located(&src, yaml)?;
    let img = read_image(yaml, &src, &y, at.image)?;
    let mut robot = RobotParams::default();
    let mut name = yaml
        .file_stem()
        .map_or("ros".into(), |s| s.to_string_lossy().into_owned());
    let side = yaml.with_extension("toml");
    let (sg, side_src) = match start_goal {
        Some(sg) => (sg, None),
        None => {
            let (sg, text) = side_file(&side, &mut robot, &mut name)?;
            (sg, Some(text))
        }
    };
    let res = y.resolution;
    let (wm, hm) = (img.w as f64 * res, img.h as f64 * res);
    if !(wm <= super::map::MAX_WORLD_SIZE && hm <= super::map::MAX_WORLD_SIZE) {
        let msg = format!(
            "a {}×{} image at {res} m per pixel is {wm}×{hm} m, more than the {} m a world side \
             may have",
            img.w,
            img.h,
            super::map::MAX_WORLD_SIZE
        );
        return Err(bad(yaml, &src, at.resolution, "resolution", msg));
    }
    let occ = occupancy(&img, &y, sg.unknown_occupied);
    let (boxes, bounds) = boxes_and_bounds(&img, &occ, &y);
    let m = Map {
        name,
        bounds,
        walls: false,
        start: sg.start,
        goal: sg.goal,
        goal_radius: sg.goal_radius,
        robot,
        boxes,
        circles: Vec::new(),
        polygons: Vec::new(),
        wall_lines: Vec::new(),
        source: Some(yaml.to_path_buf()),
    };
    m.check_semantics().map_err(|(field, message)| {
        // Start, goal and robot come from the side file: errors about them point there.
        match &side_src {
            Some(text) if field.starts_with("robot") || field.starts_with("goal") => {
                let at = crate::syntax::keys::toml_key(text, &field).map_or(0, |k| k.start);
                MapError::at(&side.display().to_string(), text, at, &field, message)
            }
            // The rest follows from the YAML: the world from `origin`, the obstacles from
            // the image at `resolution`.
            _ => {
                let here = if field == "world" {
                    at.origin
                } else {
                    at.resolution
                };
                bad(yaml, &src, here, &field, message)
            }
        }
    })?;
    Ok(m)
}

/// The YAML's image (PNG or PGM), read from beside the YAML; an unreadable file is an error at
/// the YAML's `image` value (`image_at`), a malformed one an error of the image file.
fn read_image(yaml: &Path, src: &str, y: &RosMapYaml, image_at: usize) -> Result<Grey, MapError> {
    let img_path = yaml.parent().unwrap_or(Path::new(".")).join(&y.image);
    let bytes = crate::syntax::source::read_bytes_limited(
        &img_path,
        crate::syntax::source::MAX_SOURCE_BYTES,
        "map image",
    )
    .map_err(|e| bad(yaml, src, image_at, "image", e.to_string()))?;
    if bytes.starts_with(b"\x89PNG") {
        parse_png(&bytes)
    } else {
        parse_pgm(&bytes)
    }
    .map_err(|m| MapError::Invalid {
        path: img_path.display().to_string(),
        field: "image".into(),
        message: m,
    })
}

/// Which cells are occupied, by the YAML's mode and thresholds.
fn occupancy(img: &Grey, y: &RosMapYaml, unknown_occupied: bool) -> Vec<bool> {
    img.px
        .iter()
        .map(|&v| {
            let v = v as f64 / img.max as f64;
            if y.mode == "raw" {
                // Raw: the value is the occupancy in percent.
                let pct = v * img.max as f64;
                return pct > y.occupied_thresh * 100.0 || pct > 100.0;
            }
            let p = if y.negate { v } else { 1.0 - v };
            // Occupied above occupied_thresh, free below free_thresh, unknown between.
            p > y.occupied_thresh || (unknown_occupied && p >= y.free_thresh)
        })
        .collect()
}

/// The occupied cells merged into boxes, and the world's bounds: the image's extent placed at
/// `origin` and turned by its yaw.
fn boxes_and_bounds(img: &Grey, occ: &[bool], y: &RosMapYaml) -> (Vec<BoxObs>, [f64; 4]) {
    let res = y.resolution;
    let (wm, hm) = (img.w as f64 * res, img.h as f64 * res);
    let [ox, oy, yaw] = y.origin;
    let (sy, cy) = yaw.sin_cos();
    let rot = |x: f64, yy: f64| [ox + cy * x - sy * yy, oy + sy * x + cy * yy];
    let mut boxes = Vec::new();
    for (c0, r0, nc, nr) in merge_cells(img.w, img.h, occ) {
        let x = (c0 as f64 + nc as f64 / 2.0) * res;
        let yy = ((img.h - r0) as f64 - nr as f64 / 2.0) * res;
        boxes.push(BoxObs {
            center: rot(x, yy),
            size: [nc as f64 * res, nr as f64 * res],
            angle: yaw,
        });
    }
    let corners = [rot(0.0, 0.0), rot(wm, 0.0), rot(wm, hm), rot(0.0, hm)];
    let bounds = [
        corners.iter().map(|c| c[0]).fold(f64::INFINITY, f64::min),
        corners.iter().map(|c| c[1]).fold(f64::INFINITY, f64::min),
        corners
            .iter()
            .map(|c| c[0])
            .fold(f64::NEG_INFINITY, f64::max),
        corners
            .iter()
            .map(|c| c[1])
            .fold(f64::NEG_INFINITY, f64::max),
    ];
    (boxes, bounds)
}

/// Start, goal and robot from a ROS map's side file, with the file's text.
fn side_file(
    side: &Path,
    robot: &mut RobotParams,
    name: &mut String,
) -> Result<(RosStartGoal, String), MapError> {
    let ssrc = crate::syntax::read_text(side).map_err(|e| MapError::Invalid {
        path: side.display().to_string(),
        field: "start/goal".into(),
        message: format!(
            "a ROS map needs start and goal: give them programmatically or in this side file ({e})"
        ),
    })?;
    let sp = side.display().to_string();
    let f: SideFile = toml::from_str(&ssrc).map_err(|e| {
        MapError::at(
            &sp,
            &ssrc,
            e.span().map_or(0, |s| s.start),
            "",
            e.message().trim().into(),
        )
    })?;
    if let Some(n) = f.name {
        *name = n;
    }
    let r = f.robot.ok_or_else(|| MapError::Invalid {
        path: sp.clone(),
        field: "robot.start".into(),
        message: "missing [robot] start".into(),
    })?;
    let rs = r.span();
    let r = r.into_inner();
    *robot = r.params();
    let start = r
        .start
        .ok_or_else(|| MapError::at(&sp, &ssrc, rs.start, "robot.start", "missing".into()))?;
    let g: GoalFile = f
        .goal
        .ok_or_else(|| MapError::Invalid {
            path: sp.clone(),
            field: "goal".into(),
            message: "missing [goal]".into(),
        })?
        .into_inner();
    let unknown_occupied = match f.ros.as_ref().and_then(|r| r.unknown.as_deref()) {
        None | Some("occupied") => true,
        Some("free") => false,
        Some(o) => {
            return Err(MapError::Invalid {
                path: sp,
                field: "ros.unknown".into(),
                message: format!("expected \"occupied\" or \"free\", got {o:?}"),
            })
        }
    };
    let sg = RosStartGoal {
        start: Pose::from_array(start),
        goal: g.at,
        goal_radius: g.radius.unwrap_or(DEFAULT_GOAL_RADIUS),
        unknown_occupied,
    };
    Ok((sg, ssrc))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_parse() {
        let y = parse_ros_yaml(
            "image: m.pgm\nresolution: 0.05 # m\norigin: [-1.0, -2.0, 0.0]\nnegate: 1\n",
            Path::new("m.yaml"),
        )
        .unwrap();
        assert_eq!(y.origin, [-1.0, -2.0, 0.0]);
        assert!(y.negate);
        let e = parse_ros_yaml("image: m.pgm\nresolution: x\n", Path::new("m.yaml")).unwrap_err();
        assert_eq!(e.position(), Some((2, 13)));
        assert!(
            e.to_string()
                .contains("resolution: expected a number, got `x`"),
            "{e}"
        );
        // Quoted values, integers, `true`, comments and unknown keys, as map_server reads them.
        let y = parse_ros_yaml(
            "# a map\nimage: \"my map.pgm\"\nresolution: '0.5'\norigin: [0, -1, 0.5]\n\
             negate: true\nmode: scale\nextra: {a: 1}\n",
            Path::new("m.yaml"),
        )
        .unwrap();
        assert_eq!(
            (y.image.as_str(), y.resolution, y.origin, y.negate),
            ("my map.pgm", 0.5, [0.0, -1.0, 0.5], true)
        );
        assert_eq!((y.mode.as_str(), y.occupied_thresh), ("scale", 0.65));
    }

    #[test]
    fn yaml_errors_point_at_the_value() {
        // The error of `src`: at `line:col`, saying `says`.
        let check = |src: &str, line: usize, col: Option<usize>, says: &str| {
            let e = parse_ros_yaml(src, Path::new("m.yaml")).unwrap_err();
            let (l, c) = e.position().unwrap();
            assert_eq!((l, col.unwrap_or(c)), (line, c), "{e}");
            assert!(e.to_string().contains(says), "{e}");
        };
        let base = "image: m.pgm\nresolution: 0.5\n";
        let zero = "origin: expected a number, got `zero`";
        check(
            &format!("{base}origin: [1.0, zero, 0]\n"),
            3,
            Some(15),
            zero,
        );
        let two = "expected [x, y, yaw], got a list of 2 values";
        check(&format!("{base}origin: [1.0, 2.0]\n"), 3, Some(9), two);
        let negate = "negate: expected 0 or 1, got `2`";
        check(
            &format!("{base}origin: [0, 0, 0]\nnegate: 2\n"),
            4,
            Some(9),
            negate,
        );
        let mode = "mode must be trinary, scale or raw, got `fancy`";
        check(
            &format!("{base}origin: [0, 0, 0]\nmode: fancy\n"),
            4,
            Some(7),
            mode,
        );
        let res = "resolution: resolution must be > 0";
        check(
            "image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
            2,
            Some(13),
            res,
        );
        let missing = "missing `resolution`";
        check("image: m.pgm\norigin: [0, 0, 0]\n", 1, Some(1), missing);
        // Not YAML, or not a mapping, or a key twice: errors where the parser stopped.
        check("image: m.pgm\nresolution: [0.5\n", 3, None, "flow sequence");
        check("- a\n- b\n", 1, None, "expected `key: value` lines");
        check("image: m.pgm\nimage: n.pgm\n", 2, None, "duplicated key");
    }
}
