//! The `[robot]` table of a map or side file: read into `RobotParams` (also from a file of its
//! own, for `gpc compile --robot`) with errors at their key, and written with only the
//! parameters that differ from the default.

use super::{exact_opt, MapError};
use crate::sim::motion::Pose;
use crate::sim::RobotParams;
use crate::syntax::read_text;
use serde::{Deserialize, Serialize};
use std::path::Path;
use toml::Spanned;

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
    pub(super) fn of(start: Pose, r: &RobotParams) -> RobotSection {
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
pub(super) fn robot_error(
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
