//! Map errors: syntax and type errors and semantic errors name the file, line:col and field.

use gpc::sim::{Map, MapError};

fn err(src: &str) -> MapError {
    Map::from_toml_str(src, "maps/bad.toml").unwrap_err()
}

const HEAD: &str = "[world]\nsize = [6.0, 6.0]\n[robot]\nstart = [0.5, 0.5, 0.0]\n";

#[test]
fn type_error_has_position_and_caret() {
    let e = err(&format!("{HEAD}[goal]\nat = [1.0, \"x\"]\n"));
    assert_eq!(e.position(), Some((6, 12)));
    let s = e.to_string();
    assert!(s.contains(" --> maps/bad.toml:6:12"), "{s}");
    assert!(s.contains("6 | at = [1.0, \"x\"]"), "{s}");
    assert!(s.lines().last().unwrap().ends_with("           ^"), "{s}");
}

#[test]
fn unknown_field_is_reported() {
    let e = err(&format!("{HEAD}[goal]\nat = [1.0, 1.0]\n[[circle]]\ncenter = [2.0, 2.0]\nradius = 0.2\ncolour = 1\n"));
    assert_eq!(e.position(), Some((10, 1)));
    assert!(e.to_string().contains("unknown field `colour`"), "{e}");
}

#[test]
fn negative_radius() {
    let e = err(&format!(
        "{HEAD}[goal]\nat = [1.0, 1.0]\n[[circle]]\ncenter = [2.0, 2.0]\nradius = -0.2\n"
    ));
    let s = e.to_string();
    assert!(
        s.contains("circle[0].radius: radius must be finite and > 0, got -0.2"),
        "{s}"
    );
    assert_eq!(e.position().unwrap().0, 7);
}

#[test]
fn goal_outside_world() {
    let e = err(&format!("{HEAD}[goal]\nat = [7.0, 1.0]\n"));
    let s = e.to_string();
    assert!(
        s.contains("goal.at: goal [7.0, 1.0] is outside the world"),
        "{s}"
    );
    assert_eq!(e.position(), Some((5, 1)));
}

#[test]
fn start_inside_obstacle() {
    let e = err(&format!(
        "{HEAD}[goal]\nat = [5.0, 5.0]\n[[box]]\ncenter = [0.5, 0.5]\nsize = [0.4, 0.4]\n"
    ));
    let s = e.to_string();
    assert!(
        s.contains("robot.start: start [0.5, 0.5] is inside an obstacle"),
        "{s}"
    );
    assert_eq!(e.position(), Some((3, 1)));
    let e = err(&format!(
        "{HEAD}[goal]\nat = [5.0, 5.0]\n[[circle]]\ncenter = [0.5, 0.62]\nradius = 0.05\n"
    ));
    assert!(e.to_string().contains("overlaps an obstacle"), "{e}");
}

#[test]
fn degenerate_polygon() {
    let e = err(&format!("{HEAD}[goal]\nat = [5.0, 5.0]\n[[polygon]]\npoints = [[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]\n"));
    assert!(
        e.to_string()
            .contains("polygon[0]: degenerate polygon (zero area)"),
        "{e}"
    );
    assert_eq!(e.position(), Some((7, 1)));
    let e = err(&format!(
        "{HEAD}[goal]\nat = [5.0, 5.0]\n[[polygon]]\npoints = [[1.0, 1.0], [2.0, 1.0]]\n"
    ));
    assert!(e.to_string().contains("at least 3 points"), "{e}");
}

#[test]
fn world_size_and_bounds() {
    let e = err("[world]\nsize = [6.0, 6.0]\nbounds = [0.0, 0.0, 1.0, 1.0]\n[robot]\nstart = [0.5, 0.5, 0.0]\n[goal]\nat = [0.6, 0.6]\n");
    assert!(
        e.to_string()
            .contains("world: give either `size` or `bounds`"),
        "{e}"
    );
    let e = err("[world]\nsize = [6.0, 6.0]\n[goal]\nat = [0.6, 0.6]\n");
    assert!(e.to_string().contains("robot.start: missing"), "{e}");
    let e = err(
        "[world]\nsize = [6.0, -1.0]\n[robot]\nstart = [0.5, 0.5, 0.0]\n[goal]\nat = [0.6, 0.6]\n",
    );
    assert!(e.to_string().contains("positive finite size"), "{e}");
}

#[test]
fn syntax_error() {
    let e = err("[world\nsize = 1\n");
    assert_eq!(e.position().unwrap().0, 1);
    assert!(e.to_string().contains(" --> maps/bad.toml:1:"), "{e}");
}

#[test]
fn file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.toml");
    std::fs::write(
        &p,
        "[world]\nsize = [6.0, 6.0]\n[robot]\nstart = [0.5, 0.5]\n[goal]\nat = [1.0, 1.0]\n",
    )
    .unwrap();
    let e = gpc::sim::Map::load(&p).unwrap_err();
    assert!(
        e.to_string().contains(&format!("{}:4:9", p.display())),
        "{e}"
    );
    let e = gpc::sim::Map::load(dir.path().join("nope.toml")).unwrap_err();
    assert!(e.to_string().contains("nope.toml"), "{e}");
    let e = gpc::sim::Map::load(dir.path().join("a.txt")).unwrap_err();
    assert!(e.to_string().contains("unknown map format"), "{e}");
}
