//! The smaller reproducers (issue 31, item 9), one test each.

use super::{fails_with, mkfifo, tmp};
use crate::common::gpc;

#[test]
fn viewing_a_missing_file_says_so() {
    fails_with(
        &["view", "/nonexistent", "-o", "/tmp/x.html"],
        &["/nonexistent: no such file or directory"],
    );
    fails_with(
        &[
            "view",
            "examples/viewer-demo.tree",
            "-o",
            "/nonexistent/x.html",
        ],
        &["/nonexistent/x.html: the folder /nonexistent does not exist"],
    );
}

#[test]
fn a_device_or_fifo_output_is_written_without_a_size() {
    let (code, out, err) = gpc(&[
        "view",
        "examples/viewer-demo.tree",
        "--map",
        "maps/fig6-a.toml",
        "--time",
        "2",
        "-o",
        "/dev/null",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote /dev/null: open it"), "{out}");
    let d = tmp();
    let fifo = mkfifo(d.path());
    let reader = {
        let f = fifo.clone();
        std::thread::spawn(move || std::fs::read(f).unwrap().len())
    };
    let (code, _, err) = gpc(&[
        "bench",
        "reactive",
        "--suite",
        "gen:n=1",
        "--time",
        "2",
        "--html",
        fifo.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(reader.join().unwrap() > 1000);
    assert!(
        err.contains(&format!("wrote {}\n", fifo.display())),
        "{err}"
    );
}

#[test]
fn a_run_killed_before_its_config_is_restarted_in_place_not_resumed() {
    let d = tmp();
    let run = d.path().join("run");
    // What a run has written in its first milliseconds: copies, no config.toml.
    std::fs::create_dir_all(run.join("maps")).unwrap();
    std::fs::copy("grammars/nav.cfg", run.join("grammar.cfg")).unwrap();
    std::fs::copy("maps/fig6-a.toml", run.join("maps/0-fig6-a.toml")).unwrap();
    std::fs::write(run.join("maps/.1-x.toml.tmp99999999"), "half").unwrap();
    let dir = run.to_str().unwrap();
    fails_with(
        &["evolve", "--resume", dir],
        &["the run was stopped before it wrote config.toml", "--out"],
    );
    let args = [
        "evolve",
        "grammars/nav.cfg",
        "--population",
        "4",
        "--generations",
        "1",
        "--t-sim",
        "2",
        "-q",
        "--out",
        dir,
    ];
    let (code, _, err) = gpc(&args);
    assert_eq!(code, 0, "{err}");
    assert!(run.join("config.toml").is_file());
    assert!(
        !run.join("maps/0-fig6-a.toml").exists(),
        "the old copies were cleared"
    );
    // Once it has started, the folder is a run: --out refuses it again.
    fails_with(&args, &["holds a run already"]);
    // A folder with anything else in it stays refused.
    let other = d.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("grammar.cfg"), "").unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let mut args = args;
    args[10] = other.to_str().unwrap();
    fails_with(&args, &["is not empty"]);
}

#[test]
fn a_torn_history_line_is_placed_by_its_own_line_and_column() {
    let d = tmp();
    let run = d.path().join("run");
    let (code, _, err) = gpc(&[
        "evolve",
        "grammars/nav.cfg",
        "--population",
        "4",
        "--generations",
        "2",
        "--t-sim",
        "2",
        "-q",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let h = run.join("history.jsonl");
    let text = std::fs::read_to_string(&h).unwrap();
    let torn = format!("{}{}", text, &text[..20]);
    std::fs::write(&h, torn).unwrap();
    let page = d.path().join("p.html");
    let err = fails_with(
        &["view", run.to_str().unwrap(), "-o", page.to_str().unwrap()],
        &[&format!("--> {}:4:20", h.display()), "EOF while parsing"],
    );
    assert!(!err.contains("at line 1 column"), "{err}");
}

#[test]
fn a_cc_path_with_spaces_is_one_program() {
    let d = tmp();
    let dir = d.path().join("my tools");
    std::fs::create_dir(&dir).unwrap();
    let cc = dir.join("gcc");
    let real = std::process::Command::new("sh")
        .args(["-c", "command -v cc"])
        .output()
        .unwrap();
    let real = String::from_utf8(real.stdout).unwrap();
    std::os::unix::fs::symlink(real.trim(), &cc).unwrap();
    let out = d.path().join("ctl");
    let run = |cc_var: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gpc"))
            .args([
                "compile",
                "controllers/recipe.tree",
                "-o",
                out.to_str().unwrap(),
            ])
            .env("CC", cc_var)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    let r = run(cc.to_str().unwrap());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // Quoted, with an argument after it.
    let r = run(&format!("'{}' -O1", cc.display()));
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let r = run(&format!("'{}", cc.display()));
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("has an unclosed quote"));
}

#[test]
fn a_suite_key_given_twice_or_a_size_without_its_height_is_refused() {
    fails_with(
        &["bench", "reactive", "--suite", "gen:n=2,n=3"],
        &["`n` is given twice"],
    );
    fails_with(
        &["bench", "reactive", "--suite", "gen:size=8"],
        &["`size` must be WxH in metres (8x8), got `8`"],
    );
}
