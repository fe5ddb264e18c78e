//! Golden tests: `gpc check` and `gpc show` output compared with files in tests/golden/.
//! After an intended change, regenerate with `GPC_BLESS=1 cargo test --release --test golden`
//! and review the diff.

use std::process::Command;

fn golden(name: &str, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_gpc"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("gpc runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got = String::from_utf8(out.stdout).expect("utf-8");
    let path = format!("{}/tests/golden/{name}", env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("GPC_BLESS").is_some() {
        std::fs::write(&path, &got).unwrap();
        return;
    }
    let want =
        std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("missing {path}; bless it"));
    assert_eq!(got, want, "output of {args:?} differs from {name}");
}

const ALL_OPS: &str = "tests/data/trees/good_all_ops.tree";

#[test]
fn check_nav() {
    golden("check_nav.txt", &["check", "grammars/nav.cfg"]);
}

#[test]
fn check_goal() {
    golden("check_goal.txt", &["check", "grammars/goal.cfg"]);
}

#[test]
fn check_restricted_with_subsets() {
    golden(
        "check_restricted.txt",
        &["check", "grammars/restricted.cfg", "--subsets", "1,2"],
    );
}

#[test]
fn show_expression() {
    golden(
        "show_all_ops.txt",
        &["show", ALL_OPS, "-g", "grammars/nav.cfg"],
    );
}

#[test]
fn show_narrow_expression() {
    golden(
        "show_all_ops_w40.txt",
        &["show", ALL_OPS, "-g", "grammars/nav.cfg", "--width", "40"],
    );
}

#[test]
fn show_tree() {
    golden(
        "show_all_ops_tree.txt",
        &["show", ALL_OPS, "-g", "grammars/nav.cfg", "--tree"],
    );
}

#[test]
fn show_dot() {
    golden(
        "show_all_ops.dot",
        &["show", ALL_OPS, "-g", "grammars/nav.cfg", "--dot"],
    );
}

#[test]
fn show_stats() {
    golden(
        "show_all_ops_stats.txt",
        &["show", ALL_OPS, "-g", "grammars/nav.cfg", "--stats"],
    );
}

#[test]
fn show_simplified() {
    golden(
        "show_simplify.txt",
        &[
            "show",
            "tests/data/trees/foldable.tree",
            "-g",
            "grammars/nav.cfg",
            "--simplify",
        ],
    );
}

#[test]
fn show_goal_tree() {
    golden("show_goal_best.txt", &["show", "grammars/goal_best.tree"]);
}
