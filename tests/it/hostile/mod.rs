//! Careless and hostile use, one named test per reproducer: outputs that are not plain files,
//! input that would drive recursion or memory past their limits, errors that must say where,
//! values that must be refused, and resuming after kills and Ctrl-C. `depth.rs` has the trees
//! gpc writes (templates, includes and evolution at the reader's nesting limit), `small.rs`
//! the smaller reproducers of issue 31's item 9.

use crate::common;
mod depth;
mod small;

use common::gpc;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn write(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// A FIFO named `pipe` in `dir`.
fn mkfifo(dir: &Path) -> std::path::PathBuf {
    let fifo = dir.join("pipe");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    fifo
}

/// Runs gpc and expects exit status 2 with every `wanted` fragment in stderr.
#[track_caller]
fn fails_with(args: &[&str], wanted: &[&str]) -> String {
    let (code, _, err) = gpc(args);
    assert_eq!(code, 2, "gpc {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in wanted {
        assert!(err.contains(w), "gpc {args:?}: wanted {w:?} in\n{err}");
    }
    err
}

const TREE_HEAD: &str = "# gpc tree\ngrammar = \"nav\"\n---\n";

#[test]
fn outputs_never_replace_devices_fifos_or_links() {
    let d = tmp();
    let (code, _, err) = gpc(&["map", "show", "maps/fig5-random.toml", "--svg", "/dev/null"]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
    // A symlink keeps being a link; its target gets the picture.
    let target = d.path().join("real.svg");
    let link = d.path().join("link.svg");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let (code, _, err) = gpc(&[
        "map",
        "show",
        "maps/fig5-random.toml",
        "--svg",
        link.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&target)
        .unwrap()
        .starts_with("<svg"));
    // A FIFO is written through, with a reader at the other end.
    let fifo = mkfifo(d.path());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(&fifo).unwrap())
    };
    let (code, _, err) = gpc(&[
        "map",
        "show",
        "maps/fig5-random.toml",
        "--svg",
        fifo.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(reader.join().unwrap().starts_with(b"<svg"));
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn forms_that_write_several_files_refuse_a_stream() {
    let d = tmp();
    let fifo = mkfifo(d.path());
    let f = fifo.to_str().unwrap();
    let tree = write(
        d.path(),
        "t.tree",
        "# gpc tree\ngrammar = \"nav\"\n---\nones\n",
    );
    let two_maps = [
        "sim",
        &tree,
        "-g",
        "grammars/nav.cfg",
        "--map",
        "maps/fig6-a.toml",
        "maps/fig5-rooms.toml",
        "--time",
        "1",
        "--trace",
        f,
    ];
    fails_with(
        &two_maps,
        &["--trace", "a device or FIFO takes one stream", "2 maps"],
    );
    for flag in ["--png", "--svg"] {
        let two_suites = [
            "bench",
            "reactive",
            "--suite",
            "gen:n=1",
            "gen:n=1,seed=5",
            "--time",
            "1",
            flag,
            f,
        ];
        fails_with(&two_suites, &[flag, "2 suites make 2 contact sheets"]);
    }
    for dev in [f, "/dev/null"] {
        let obj = [
            "compile",
            &tree,
            "-g",
            "grammars/nav.cfg",
            "--emit",
            "obj",
            "-o",
            dev,
        ];
        fails_with(&obj, &["device or FIFO", "its header"]);
    }
    assert!(!Path::new("/dev/null.h").exists());
    // Nothing was made beside the FIFO; it is still a FIFO.
    let mut names: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["pipe", "t.tree"]);
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn out_refuses_an_existing_run_or_foreign_files() {
    let d = tmp();
    let run = d.path().join("run");
    let args = |out: &str| {
        vec![
            "evolve".to_string(),
            "grammars/nav.cfg".into(),
            "--out".into(),
            out.into(),
            "--generations".into(),
            "1".into(),
            "--population".into(),
            "4".into(),
            "--t-sim".into(),
            "2".into(),
            "-q".into(),
        ]
    };
    let r = run.to_str().unwrap();
    let a: Vec<String> = args(r);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    assert_eq!(gpc(&a).0, 0);
    fails_with(&a, &["holds a run already", "--resume", "--force"]);
    let mut forced = a.clone();
    forced.push("--force");
    assert_eq!(gpc(&forced).0, 0);
    let mine = d.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    write(&mine, "best.tree", "my own tree");
    let b: Vec<String> = args(mine.to_str().unwrap());
    let b: Vec<&str> = b.iter().map(String::as_str).collect();
    fails_with(&b, &["is not empty"]);
    assert_eq!(
        std::fs::read_to_string(mine.join("best.tree")).unwrap(),
        "my own tree"
    );
}

#[test]
fn deep_nesting_is_a_located_error_for_every_command() {
    let d = tmp();
    for depth in [300, 9_000, 30_000] {
        let expr = format!("{}wheels{}", "min(".repeat(depth), ")".repeat(depth));
        let t = write(d.path(), "deep.tree", format!("{TREE_HEAD}{expr}\n"));
        let at = format!("{t}:4:");
        for cmd in [
            vec!["show", &t],
            vec!["eval", &t, "--inputs", "examples/inputs.json"],
            vec!["sim", &t, "--map", "maps/fig6-a.toml"],
            vec!["compile", &t, "-o", "/dev/null"],
        ] {
            let mut c = cmd.clone();
            c.extend(["-g", "grammars/nav.cfg"]);
            let err = fails_with(&c, &["nest more than 256 deep", &at]);
            // The same place every time.
            assert_eq!(err, fails_with(&c, &[]));
        }
    }
    let g = std::fs::read_to_string("grammars/restricted.cfg").unwrap()
        + &format!(
            "template deep = {}?R{};\n",
            "min(".repeat(10_000),
            ")".repeat(10_000)
        );
    let p = write(d.path(), "deep.cfg", g);
    fails_with(&["check", &p], &["nest more than 256 deep"]);
}

#[test]
fn closed_or_full_stdout_ends_cleanly() {
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "{} scan --map maps/fig5-random.toml | head -1",
            env!("CARGO_BIN_EXE_gpc")
        ))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    let full = Command::new(env!("CARGO_BIN_EXE_gpc"))
        .args(["check", "grammars/nav.cfg"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    assert_eq!(full.status.code(), Some(2));
    let err = String::from_utf8_lossy(&full.stderr);
    assert!(
        err.contains("cannot write to stdout") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn a_stderr_that_cannot_be_written_loses_the_message_not_the_exit_status() {
    let tmp = tmp();
    let run = tmp.path().join("run");
    let cases: [(Vec<&str>, i32); 4] = [
        (vec!["check", "/nonexistent.cfg"], 2),
        (vec!["evolve", "--config", "no-such.toml"], 2),
        (vec!["bench", "reactive", "--suite", "gen:n=1", "--json"], 0),
        (
            vec![
                "evolve",
                "grammars/nav.cfg",
                "--population",
                "10",
                "--generations",
                "1",
                "--out",
                run.to_str().unwrap(),
            ],
            0,
        ),
    ];
    for (args, code) in cases {
        // A full device, then a pipe whose reader is gone.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let sinks: [std::process::Stdio; 2] = [
            std::fs::File::create("/dev/full").unwrap().into(),
            writer.into(),
        ];
        for sink in sinks {
            let _ = std::fs::remove_dir_all(&run);
            let out = Command::new(env!("CARGO_BIN_EXE_gpc"))
                .args(&args)
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .stdout(std::process::Stdio::null())
                .stderr(sink)
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(code), "gpc {args:?}");
        }
    }
}

#[test]
fn external_controllers_that_hang_or_babble_fail_their_episodes_with_a_note() {
    use std::os::unix::fs::PermissionsExt;
    let d = tmp();
    let script = |name: &str, body: &str| {
        let p = write(d.path(), name, format!("#!/bin/sh\n{body}\n"));
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
        p
    };
    // A script whose command never answers: the step's limit stops it, and what it started.
    let hang = script("hang.sh", "sleep 987");
    let t0 = Instant::now();
    let args = [
        "bench",
        &hang,
        "--suite",
        "gen:n=1",
        "--time",
        "5",
        "--answer-timeout",
        "0.5",
    ];
    // The episode counts as a failure, with a note, and the bench goes on.
    let (code, out, err) = gpc(&[&args[..], &["--json"]].concat());
    assert_eq!(code, 0, "{err}");
    for w in [
        "warning: ",
        "on gen-boxes-1000: ",
        "hang.sh: no answer within 0.5 s",
        "--answer-timeout",
        "the episode counts as a failure",
    ] {
        assert!(err.contains(w), "wanted {w:?} in {err}");
    }
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let c = &json["suites"][0]["controllers"][0];
    assert_eq!(c["success"]["count"], 0);
    let why = c["maps"][0]["controller_error"].as_str().unwrap();
    assert!(why.contains("no answer within 0.5 s"), "{why}");
    assert!(t0.elapsed() < Duration::from_secs(8), "{:?}", t0.elapsed());
    std::thread::sleep(Duration::from_millis(200));
    let left = Command::new("pgrep")
        .args(["-f", "sleep 987"])
        .output()
        .unwrap();
    assert!(left.stdout.is_empty(), "the controller's child outlived it");
    let babble = script("babble.sh", "while read l; do echo garbage; done");
    let (code, _, err) = gpc(&["bench", &babble, "--suite", "gen:n=2", "--time", "5"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        err.matches("babble.sh: unreadable answer `garbage`")
            .count(),
        2,
        "one note per episode: {err}"
    );
    // One that floods its output without reading, one whose line never ends: both fail their
    // episode at once, in bounded memory (the fuzzer runs them under a 4 GiB limit).
    for (body, why) in [
        (
            "exec yes '[0.5, 0.5]'",
            "the controller does not read its requests",
        ),
        (
            "while true; do printf '[1, '; done",
            "an answer line longer than 64 KiB",
        ),
    ] {
        let ctl = script("flood.sh", body);
        let (code, _, err) = gpc(&["bench", &ctl, "--suite", "gen:n=1", "--time", "5"]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains(why), "{body}: {err}");
    }
    fails_with(
        &[
            "bench",
            &hang,
            "--suite",
            "gen:n=1",
            "--answer-timeout",
            "0",
        ],
        &["--answer-timeout must be a positive number of seconds"],
    );
}

#[test]
fn sizes_that_would_exhaust_memory_are_refused() {
    fails_with(
        &[
            "map",
            "gen",
            "--seed",
            "1",
            "--size",
            "1e308,1e308",
            "-o",
            "/dev/null",
        ],
        &["between 2x2 and 1000 m"],
    );
    fails_with(
        &[
            "map",
            "gen",
            "--seed",
            "1",
            "--size",
            "20000,20000",
            "-o",
            "/dev/null",
        ],
        &["between 2x2 and 1000 m"],
    );
    fails_with(
        &[
            "evolve",
            "grammars/nav.cfg",
            "--population",
            "1000000000000",
            "-q",
        ],
        &["`population`"],
    );
    let d = tmp();
    for header in ["P2 4294967295 4294967295 255\n", "P2 100000 100000 255\n"] {
        write(d.path(), "m.pgm", header);
        let y = write(d.path(), "m.yaml", "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
        write(
            d.path(),
            "m.toml",
            "[robot]\nstart = [1, 1, 0]\n[goal]\nat = [2, 2]\n",
        );
        fails_with(
            &["map", "show", &y, "--svg", "/dev/null"],
            &["larger than the 16777216 pixels"],
        );
    }
    let y = write(d.path(), "huge.yaml", "image: m.pgm\nresolution: 1e308\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    write(d.path(), "m.pgm", "P2 2 2 255\n254 254 254 254\n");
    write(
        d.path(),
        "huge.toml",
        "[robot]\nstart = [1, 1, 0]\n[goal]\nat = [2, 2]\n",
    );
    fails_with(
        &["map", "show", &y, "--svg", "/dev/null"],
        &["resolution", "huge.yaml:2:"],
    );
}

#[test]
fn devices_and_fifos_are_not_read() {
    let d = tmp();
    let g = std::fs::read_to_string("grammars/restricted.cfg")
        .unwrap()
        .replace("goal_best.tree", "/dev/zero");
    let p = write(d.path(), "zero.cfg", g);
    let started = Instant::now();
    fails_with(&["check", &p], &["/dev/zero", "not a regular file"]);
    assert!(started.elapsed() < Duration::from_secs(10));
    let fifo = d.path().join("g.cfg");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    fails_with(&["check", fifo.to_str().unwrap()], &["not a regular file"]);
}

#[test]
fn endless_episodes_and_huge_tournaments_are_refused() {
    let d = tmp();
    for (text, key) in [
        ("t_sim = 1e308\n", "`t_sim`"),
        ("dt = 1e-300\n", "`dt`"),
        (
            "[selection]\nkind = \"tournament\"\nsize = 1000000000000\n",
            "`selection.size`",
        ),
    ] {
        let p = write(
            d.path(),
            "e.toml",
            format!(
                "grammar = \"{}/grammars/nav.cfg\"\n{text}",
                env!("CARGO_MANIFEST_DIR")
            ),
        );
        fails_with(
            &["evolve", "--config", &p, "--dry-run"],
            &[key, &format!("{p}:")],
        );
    }
    fails_with(
        &[
            "sim",
            "grammars/goal_best.tree",
            "-g",
            "grammars/goal.cfg",
            "--map",
            "maps/fig6-a.toml",
            "--time",
            "1e308",
        ],
        &["t_sim", "--time"],
    );
}

#[test]
fn a_missing_grammar_and_a_bad_robot_override_point_at_their_key() {
    let d = tmp();
    let t = write(
        d.path(),
        "t.tree",
        "# gpc tree\ngrammar = \"nosuch\"\n---\nones\n",
    );
    for cmd in ["show", "sim"] {
        fails_with(
            &[cmd, &t, "--map", "maps/fig6-a.toml"][..if cmd == "show" { 2 } else { 4 }],
            &[&format!("{t}:2:1"), "names grammar `nosuch`", "--grammar"],
        );
    }
    let root = env!("CARGO_MANIFEST_DIR");
    let e = write(
        d.path(),
        "e.toml",
        format!(
            "grammar = \"{root}/grammars/nav.cfg\"\nmaps = [\"{root}/maps/fig6-a.toml\"]\n\
             [robot]\nwheel_radius = -1.0\n"
        ),
    );
    let out = d.path().join("o");
    fails_with(
        &["evolve", "--config", &e, "--out", out.to_str().unwrap()],
        &[
            &format!("{e}:4:1"),
            "`robot.wheel_radius`",
            "must be finite and > 0",
        ],
    );
    assert!(!out.exists(), "a refused experiment leaves no run folder");
    // A map past the limits of its world: at the [world] table.
    let head = "name = \"m\"\n[world]\nsize = [SIZE, 5.0]\nwalls = true\n[robot]\n\
                start = [0.5, 1.0, 0.0]\n[goal]\nat = [3.5, 1.0]\n";
    let big = write(d.path(), "big.toml", head.replace("SIZE", "1e9"));
    fails_with(
        &["map", "show", &big, "--svg", "/dev/null"],
        &[&format!("{big}:2:1"), "sides in (0, 1000] m"],
    );
    let mut many = head.replace("SIZE", "5.0");
    for i in 0..100_001 {
        many.push_str(&format!(
            "[[circle]]\ncenter = [{}, 4.0]\nradius = 0.01\n",
            i as f64 * 1e-4
        ));
    }
    let many = write(d.path(), "many.toml", many);
    fails_with(
        &["map", "show", &many, "--svg", "/dev/null"],
        &[
            &format!("{many}:2:1"),
            "100001 obstacles is more than the 100000",
        ],
    );
}

#[test]
fn error_reporting_stays_small_and_fast() {
    let d = tmp();
    let alts = vec!["min R"; 8000].join(" | ");
    let g = format!("grammar g;\nstart S;\ninputs {{ in1 wheels : 2; }}\nsubset 1 {{\n  S ::= R;\n  R ::= in1 | {alts};\n}}\n");
    let p = write(d.path(), "dup.cfg", g);
    let started = Instant::now();
    let err = fails_with(
        &["check", &p],
        &["duplicate production", "… and", "7999 errors"],
    );
    assert!(err.len() < 100_000, "{} bytes of errors", err.len());
    let mut g = String::from("grammar g;\nstart S;\ninputs { in1 wheels : 2; }\n");
    for _ in 0..80_000 {
        g.push_str("subset 1 { S ::= in1; }\n");
    }
    let p = write(d.path(), "many.cfg", g);
    fails_with(&["check", &p], &["duplicate production"]);
    let long = format!(
        "grammar g; start S; subset 1 {{ S ::= {} ; }}\n",
        "x".repeat(50 << 20 >> 4)
    );
    let p = write(d.path(), "long.cfg", long);
    let err = fails_with(&["check", &p], &["long.cfg:1:"]);
    assert!(err.len() < 10_000, "{} bytes", err.len());
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn invalid_utf8_is_located_in_every_file_kind() {
    let d = tmp();
    let bad = |name: &str, base: &str| {
        let mut bytes = std::fs::read(base).unwrap();
        // At the start of line 2.
        let at = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
        bytes.insert(at, 0xff);
        write(d.path(), name, bytes)
    };
    let g = bad("g.cfg", "grammars/nav.cfg");
    fails_with(&["check", &g], &[&format!("{g}:2:1"), "invalid UTF-8"]);
    let t = bad("t.tree", "tests/data/trees/good_all_ops.tree");
    fails_with(
        &["show", &t, "-g", "grammars/nav.cfg"],
        &[&format!("{t}:2:1")],
    );
    let m = bad("m.toml", "maps/fig6-a.toml");
    fails_with(
        &["map", "show", &m, "--svg", "/dev/null"],
        &[&format!("{m}:2:1")],
    );
    let s = bad("s.jsonl", "examples/steps.jsonl");
    fails_with(
        &[
            "eval",
            "grammars/goal_best.tree",
            "-g",
            "grammars/goal.cfg",
            "--steps",
            &s,
        ],
        &[&format!("{s}:2:1")],
    );
    let e = bad("e.toml", "examples/f3-fig5-a.toml");
    fails_with(
        &["evolve", "--config", &e, "--dry-run"],
        &[&format!("{e}:2:1")],
    );
}

#[test]
fn semantic_errors_point_at_the_line_that_caused_them() {
    let d = tmp();
    // A BARN world whose start is inside a cylinder, and one with a syntax error.
    let mut w: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("tests/data/barn/barn_1.json").unwrap())
            .unwrap();
    let c = w["circles"][40].clone();
    w["start"] = serde_json::json!([c[0], c[1], 0.0]);
    let b = write(
        d.path(),
        "b.json",
        serde_json::to_string_pretty(&w).unwrap(),
    );
    fails_with(
        &["map", "show", &b, "--svg", "/dev/null"],
        &["robot.start", &format!("{b}:")],
    );
    let b = write(
        d.path(),
        "c.json",
        "{\"name\": \"x\",\n \"bounds\": [0, 0, 1]}",
    );
    fails_with(
        &["map", "show", &b, "--svg", "/dev/null"],
        &[&format!("{b}:2:")],
    );
    // Experiment: a bad [robot], a missing map, an unknown template.
    let root = env!("CARGO_MANIFEST_DIR");
    let e = write(
        d.path(),
        "r.toml",
        format!("grammar = \"{root}/grammars/nav.cfg\"\n[robot]\nbody_radius = -1\n"),
    );
    fails_with(
        &["evolve", "--config", &e, "--dry-run"],
        &[&format!("{e}:3:1"), "`robot.body_radius`"],
    );
    let e = write(
        d.path(),
        "m.toml",
        format!("grammar = \"{root}/grammars/nav.cfg\"\nmaps = [\"nowhere.toml\"]\n"),
    );
    fails_with(
        &["evolve", "--config", &e, "--dry-run"],
        &[&format!("{e}:2:"), "nowhere.toml"],
    );
    let e = write(
        d.path(),
        "t.toml",
        format!("grammar = \"{root}/grammars/restricted.cfg\"\ntemplate = \"nope\"\n"),
    );
    fails_with(
        &["evolve", "--config", &e, "--dry-run"],
        &[&format!("{e}:2:"), "no template `nope`"],
    );
    // A subset or input the grammar lacks (fuzz mutant 1308 under another checkout path).
    let e = write(
        d.path(),
        "s.toml",
        format!("grammar = \"{root}/grammars/nav.cfg\"\nsubsets = [1, 20]\n"),
    );
    fails_with(
        &["evolve", "--config", &e, "--dry-run"],
        &[&format!("{e}:2:"), "subset 20"],
    );
    let e = write(
        d.path(),
        "i.toml",
        format!("grammar = \"{root}/grammars/nav.cfg\"\ninputs = [\"in1\", \"nope\"]\n"),
    );
    fails_with(
        &["evolve", "--config", &e, "--dry-run"],
        &[&format!("{e}:2:18"), "no input `nope`"],
    );
    // eval --inputs: a column past 0, and no integer underflow when in1 and wheels disagree.
    let i = write(d.path(), "i.json", "{\"in1\": [1, 2], \"wheels\": [3, 4]}");
    let err = fails_with(
        &[
            "eval",
            "tests/data/trees/good_all_ops.tree",
            "-g",
            "grammars/nav.cfg",
            "--inputs",
            &i,
        ],
        &["given twice"],
    );
    assert!(
        err.contains(&format!("{i}:1:"))
            && !err.contains(":1:0")
            && !err.contains("18446744073709551"),
        "{err}"
    );
    // A ROS map's start is read from its side file: the error names the side file.
    std::fs::write(
        d.path().join("r.pgm"),
        "P2 4 4 255\n0 0 0 0\n0 254 254 0\n0 254 254 0\n0 0 0 0\n",
    )
    .unwrap();
    let y = write(d.path(), "r.yaml", "image: r.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    let side = write(
        d.path(),
        "r.toml",
        "[robot]\nstart = [0.2, 0.2, 0]\n[goal]\nat = [1.0, 1.0]\n",
    );
    fails_with(
        &["map", "show", &y, "--svg", "/dev/null"],
        &[&format!("{side}:2:")],
    );
}

#[test]
fn values_that_were_wrongly_accepted_are_refused() {
    let d = tmp();
    let m = std::fs::read_to_string("maps/fig6-a.toml").unwrap();
    let sized = m.replacen("size = [", "size = [99.0, ", 1);
    let p = write(d.path(), "s.toml", &sized);
    fails_with(
        &["map", "show", &p, "--svg", "/dev/null"],
        &["exactly 2 numbers", &format!("{p}:")],
    );
    let poly = format!("{m}\n[[polygon]]\npoints = [[1.0, 1.0, 5.0], [2.0, 1.0], [2.0, 2.0]]\n");
    let p = write(d.path(), "p.toml", poly);
    fails_with(
        &["map", "show", &p, "--svg", "/dev/null"],
        &["points of exactly 2 numbers"],
    );
    let t = write(
        d.path(),
        "h.tree",
        "# gpc tree\ngrammar =)) \"nav\"\n---\nwheels\n",
    );
    fails_with(&["show", &t], &[&format!("{t}:2:")]);
    // [init] without `tries` takes the documented default.
    let root = env!("CARGO_MANIFEST_DIR");
    let e = write(d.path(), "i.toml", format!("grammar = \"{root}/grammars/nav.cfg\"\n[init]\nmethod = \"grow\"\nd_min = 3\nd_max = 5\n"));
    let (code, _, err) = gpc(&["evolve", "--config", &e, "--dry-run"]);
    assert_eq!(code, 0, "{err}");
}

fn tiny_run(dir: &Path, generations: &str) -> String {
    let run = dir.join("run");
    let r = run.to_str().unwrap().to_string();
    let (code, _, err) = gpc(&[
        "evolve",
        "grammars/nav.cfg",
        "--out",
        &r,
        "--generations",
        generations,
        "--population",
        "6",
        "--t-sim",
        "3",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    r
}

#[test]
fn resume_cleans_up_and_checks_its_checkpoint() {
    let d = tmp();
    let run = tiny_run(d.path(), "2");
    let dir = Path::new(&run);
    // A temporary file left by a killed writer goes away on resume.
    std::fs::write(dir.join(".checkpoint.json.tmp0"), "half").unwrap();
    let (code, _, err) = gpc(&["evolve", "--resume", &run, "--generations", "3", "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(!dir.join(".checkpoint.json.tmp0").exists());
    // An edited population no longer fits the checkpoint.
    let cfg = dir.join("config.toml");
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("population = 6", "population = 7");
    std::fs::write(&cfg, text).unwrap();
    fails_with(
        &["evolve", "--resume", &run, "--generations", "4", "-q"],
        &["does not fit", "7"],
    );
    // A checkpoint with an empty population is refused, not a panic.
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("population = 7", "population = 6");
    std::fs::write(&cfg, text).unwrap();
    let cp = dir.join("checkpoint.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cp).unwrap()).unwrap();
    v["population"] = serde_json::json!([]);
    std::fs::write(&cp, v.to_string()).unwrap();
    fails_with(
        &["evolve", "--resume", &run, "--generations", "4", "-q"],
        &["population is empty"],
    );
    // A run killed before its first checkpoint starts again from its seed.
    std::fs::remove_file(&cp).unwrap();
    let (code, _, err) = gpc(&["evolve", "--resume", &run, "--generations", "2", "-q"]);
    assert_eq!(code, 0, "{err}");
    let again = tiny_run(&d.path().join("fresh"), "2");
    assert_eq!(
        std::fs::read_to_string(dir.join("best.tree")).unwrap(),
        std::fs::read_to_string(Path::new(&again).join("best.tree")).unwrap()
    );
}

#[test]
fn ctrl_c_sigterm_and_sighup_stop_cleanly_with_status_130_and_the_run_resumes() {
    for signal in ["-INT", "-TERM", "-HUP"] {
        let d = tmp();
        let run = d.path().join("run");
        let mut child = Command::new(env!("CARGO_BIN_EXE_gpc"))
            .args([
                "evolve",
                "grammars/nav.cfg",
                "--out",
                run.to_str().unwrap(),
                "--generations",
                "100000",
                "--population",
                "6",
                "--t-sim",
                "3",
                "-q",
            ])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let started = Instant::now();
        while !run.join("checkpoint.json").exists() && started.elapsed() < Duration::from_secs(30) {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(300));
        assert!(Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap()
            .success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(130), "kill {signal}");
        let left: Vec<String> = std::fs::read_dir(&run)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect();
        assert!(left.is_empty(), "kill {signal} left {left:?}");
        let (code, _, err) = gpc(&[
            "evolve",
            "--resume",
            run.to_str().unwrap(),
            "--generations",
            "1",
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
    }
}

#[test]
fn a_compiled_controller_says_when_stdout_is_full() {
    let d = tmp();
    let exe = d.path().join("ctl");
    let (code, _, err) = gpc(&[
        "compile",
        "grammars/goal_best.tree",
        "-g",
        "grammars/goal.cfg",
        "-o",
        exe.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let scan = vec!["1.0"; 680].join(",");
    let line = format!("{{\"wheels\":[0,0],\"goal\":[1,0],\"scan\":[{scan}]}}\n");
    let input = write(d.path(), "in.jsonl", line.repeat(5000));
    let out = Command::new(&exe)
        .stdin(std::fs::File::open(&input).unwrap())
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("writing stdout") && !err.contains("reading stdin"),
        "{err}"
    );
}
