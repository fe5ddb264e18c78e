//! `gpc eval` through the binary against hand-computed vectors: every Table 4 operation, the
//! unequal-length cases, the edge-case rules, and ifGrDelay's timer over a JSONL sequence.

use crate::common;
use std::path::Path;

use common::gpc;

fn write_tree(dir: &Path, name: &str, expr: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, format!("# gpc tree\ngrammar = \"nav\"\n---\n{expr}\n")).unwrap();
    p.display().to_string()
}

/// Scan beam i reads i/100 m: 0.00 at the leftmost beam, 6.79 at the rightmost.
fn inputs_json(dir: &Path) -> String {
    let scan: Vec<String> = (0..680)
        .map(|i| format!("{}", f64::from(i) / 100.0))
        .collect();
    let text = format!(
        "{{\"wheels\": [1, 2], \"goal\": [3, 4, 0], \"goal_tan\": [-1.5], \"goal_dist\": [5], \"scan\": [{}]}}",
        scan.join(",")
    );
    let p = dir.join("inputs.json");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn every_operation_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = inputs_json(dir.path());
    let cases: &[(&str, &str)] = &[
        ("plusLong(wheels, goal)", "[4.0, 6.0, 0.0]"),
        ("plusLong(goal, wheels)", "[4.0, 6.0, 0.0]"),
        // The tail of a longer b enters negated: −0.0 for b3 = 0.
        ("minusLong(wheels, goal)", "[-2.0, -2.0, -0.0]"),
        ("minusLong(goal, wheels)", "[2.0, 2.0, 0.0]"),
        ("productLong(wheels, goal)", "[3.0, 8.0, 0.0]"),
        ("ratioLong(goal, wheels)", "[3.0, 2.0, 0.0]"),
        (
            "ratioLong(goal_dist, goal)",
            "[1.6666666666666667, 4.0, 0.0]",
        ),
        ("plusShort(goal, wheels)", "[4.0, 6.0]"),
        ("minusShort(wheels, goal)", "[-2.0, -2.0]"),
        ("productShort(goal, wheels)", "[3.0, 8.0]"),
        ("ratioShort(wheels, goal)", "[0.3333333333333333, 0.5]"),
        ("mergeVectors(wheels, goal_dist)", "[1.0, 2.0, 5.0]"),
        ("plusNumber(goal, goal_tan)", "[1.5, 2.5, -1.5]"),
        ("minusNumber(goal, goal_tan)", "[4.5, 5.5, 1.5]"),
        ("productNumber(goal, goal_tan)", "[-4.5, -6.0, -0.0]"),
        ("ratioNumber(wheels, zeros)", "[\"inf\", \"inf\"]"),
        ("ratioNumber(zeros, zeros)", "[\"NaN\", \"NaN\"]"),
        ("min(goal)", "[0.0]"),
        ("max(goal)", "[4.0]"),
        ("mean(goal)", "[2.3333333333333335]"),
        // centralThird of 680 beams: the table's a_227 … a_453, i.e. beams 226..=452.
        ("min(centralThird(scan))", "[2.26]"),
        ("max(centralThird(scan))", "[4.52]"),
        ("min(leftThird(scan))", "[0.0]"),
        ("max(leftThird(scan))", "[2.26]"),
        ("min(rightThird(scan))", "[4.52]"),
        ("max(scan_mid)", "[4.07]"),
        ("min(scan_right)", "[5.44]"),
        // cutLeft of [3, 4, 0] starts at a_ceil(3/2) = a_2.
        ("cutLeft(goal)", "[4.0, 0.0]"),
        ("cutRight(goal)", "[3.0]"),
        ("cutLeft(cutRight(goal))", "[3.0]"),
        ("leftThird(goal)", "[3.0]"),
        ("centralThird(goal)", "[3.0, 4.0]"),
        ("rightThird(goal)", "[4.0, 0.0]"),
        ("double(goal)", "[6.0, 8.0, 0.0]"),
        ("plusMinus(goal, wheels)", "[4.0, 3.0, 1.0]"),
        ("plusMinus(wheels, goal)", "[4.0, -1.0]"),
        ("mergeFirst(goal, scan)", "[3.0, 0.0]"),
        (
            "ifGreater(goal_dist, laser_range, ones, zeros)",
            "[0.0, 0.0]",
        ),
        (
            "ifGreater(laser_range, goal_dist, goal, zeros)",
            "[3.0, 4.0, 0.0]",
        ),
        // cutRight of a length-1 vector is empty; an empty b reads b1 = 0.
        ("cutRight(cutRight(wheels))", "[]"),
        ("plusShort(cutRight(cutRight(wheels)), ones)", "[]"),
        ("plusLong(cutRight(cutRight(wheels)), ones)", "[1.0, 1.0]"),
        ("min(cutRight(cutRight(wheels)))", "[]"),
        ("plusNumber(wheels, cutRight(goal_dist))", "[1.0, 2.0]"),
        ("mergeFirst(cutRight(goal_dist), wheels)", "[0.0, 1.0]"),
        (
            "ifGrDelay(goal_dist, danger, ones, goal_tan, zeros)",
            "[1.0, 1.0]",
        ),
    ];
    for (i, (expr, want)) in cases.iter().enumerate() {
        let tree = write_tree(dir.path(), &format!("t{i}.tree"), expr);
        let (code, out, err) = gpc(&[
            "eval",
            &tree,
            "--inputs",
            &inputs,
            "--grammar",
            "grammars/nav.cfg",
        ]);
        assert_eq!(code, 0, "{expr}: {err}");
        assert_eq!(out.trim(), *want, "{expr}");
    }
}

#[test]
fn delay_holds_across_steps() {
    let dir = tempfile::tempdir().unwrap();
    let tree = write_tree(
        dir.path(),
        "d.tree",
        "ifGrDelay(goal_dist, danger, ones, goal_tan, zeros)",
    );
    // An obstacle (distance 0.1 < 0.2) starts a 0.25 s manoeuvre: three steps of `zeros`, the
    // test not looked at meanwhile; then normal output again. A reset-free 0.05 s step at
    // the end shows `dt` being read.
    let lines = [
        r#"{"goal_dist": [1.0], "goal_tan": [0.25]}"#,
        r#"{"goal_dist": [0.1], "goal_tan": [0.25]}"#,
        r#"{"goal_dist": [1.0], "goal_tan": [9.0]}"#,
        r#"{"goal_dist": [1.0], "goal_tan": [9.0]}"#,
        r#"{"goal_dist": [1.0], "goal_tan": [9.0]}"#,
        r#"{"goal_dist": [0.1], "goal_tan": [0.1], "dt": 0.05}"#,
        r#"{"goal_dist": [1.0], "goal_tan": [0.1], "dt": 0.05}"#,
        r#"{"goal_dist": [1.0], "goal_tan": [0.1], "dt": 0.05}"#,
    ];
    let steps = dir.path().join("steps.jsonl");
    std::fs::write(&steps, lines.join("\n")).unwrap();
    let (code, out, err) = gpc(&[
        "eval",
        &tree,
        "--steps",
        steps.to_str().unwrap(),
        "-g",
        "grammars/nav.cfg",
    ]);
    assert_eq!(code, 0, "{err}");
    let got: Vec<&str> = out.lines().collect();
    assert_eq!(
        got,
        vec![
            "[1.0, 1.0]",
            "[0.0, 0.0]",
            "[0.0, 0.0]",
            "[0.0, 0.0]",
            "[1.0, 1.0]",
            "[0.0, 0.0]",
            "[0.0, 0.0]",
            "[1.0, 1.0]"
        ]
    );
}

#[test]
fn bad_inputs_name_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let tree = write_tree(dir.path(), "m.tree", "plusLong(wheels, scan_mid)");
    let p = dir.path().join("in.json");
    // Each bad input file exits with status 2 and a message that names the input.
    let bad = |json: &str, message: &str| {
        std::fs::write(&p, json).unwrap();
        let args = [
            "eval",
            &tree,
            "--inputs",
            p.to_str().unwrap(),
            "-g",
            "grammars/nav.cfg",
        ];
        let (code, _, err) = gpc(&args);
        assert_eq!(code, 2, "{json}: {err}");
        assert!(err.contains(message), "{json}: wanted {message:?} in {err}");
    };
    bad(
        r#"{"wheels": [1, 2]}"#,
        "missing input `scan_mid` (in12), 136 values",
    );
    bad(
        r#"{"wheels": [1, 2, 3]}"#,
        "input `wheels` (in1) needs 2 values, got 3",
    );
    bad(
        r#"{"wheels": [1, "x"]}"#,
        "input `wheels`[1] is not a number",
    );
    bad(
        r#"{"wheels": [1, 2], "lidar": [1]}"#,
        "unknown input `lidar`",
    );
    bad(
        "{\"wheels\": [1, 2],\n \"ones\": [2, 2]}",
        "input `ones` is the constant [1.0, 1.0]",
    );
    bad("{\"wheels\": [1, 2,\n", "in.json:2:");
}

/// A tree outside a run directory finds `grammars/<name>.cfg` beside a folder above it, so a
/// checkout's `controllers/x.tree` works from any working directory; a missing grammar names
/// the file it expected.
#[test]
fn a_tree_finds_its_grammar_from_any_folder() {
    let dir = tempfile::tempdir().unwrap();
    let project = dir.path().join("project");
    std::fs::create_dir_all(project.join("grammars")).unwrap();
    std::fs::create_dir_all(project.join("controllers")).unwrap();
    let nav =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("grammars/nav.cfg"))
            .unwrap();
    std::fs::write(
        project.join("grammars/elsewhere.cfg"),
        nav.replace("grammar nav;", "grammar elsewhere;"),
    )
    .unwrap();
    let tree = project.join("controllers/x.tree");
    std::fs::write(
        &tree,
        "# gpc tree\ngrammar = \"elsewhere\"\n---\nplusMinus(ones, goal_tan)\n",
    )
    .unwrap();
    let other = dir.path().join("somewhere-else");
    std::fs::create_dir_all(&other).unwrap();
    let show = |t: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gpc"))
            .args(["show", t.to_str().unwrap()])
            .current_dir(&other)
            .output()
            .unwrap()
    };
    let out = show(&tree);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("plusMinus(ones, goal_tan)"));

    std::fs::remove_file(project.join("grammars/elsewhere.cfg")).unwrap();
    let out = show(&tree);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("grammars/elsewhere.cfg"), "{err}");
}
