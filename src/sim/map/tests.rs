//! Unit tests of the map format: parsing, the written layout, `[robot]` tables, error places.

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
    let e =
        robot_params_from_toml_str("[robot]\nbody_radius = 0.1\naxle_length = -1.0\n", "r.toml")
            .unwrap_err();
    assert_eq!(e.position(), Some((3, 1)), "{e}");
    assert!(
        e.to_string()
            .contains("robot.axle_length must be finite and > 0"),
        "{e}"
    );
    let e = robot_params_from_toml_str("[robot]\nwheel_radius = \"big\"\n", "r.toml").unwrap_err();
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
