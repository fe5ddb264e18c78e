//! A seeded mutation fuzzer over every file kind gpc reads: grammars, trees, maps (TOML, BARN
//! JSON, ROS YAML and PGM), experiments, checkpoints and `eval` inputs; and generated cases
//! of what those cannot reach: templates nesting near the reader's limit around includes and
//! holes, viewer pages of long episodes on many maps, and external controllers that hang,
//! babble or exit. Each case goes through the real binary under a time and memory limit;
//! every run must end with status 0 or 2, never a panic, a signal or a timeout, every error
//! about a case's file must say where (`--> path:line:col`), and a page stays under 40 MB.
//!
//! `GPC_FUZZ_MUTANTS` sets the number of mutants (default 5,000); `GPC_FUZZ_SEED` the seed. A
//! failing mutant is kept and its path printed, with the seed that made it.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// Wall time one gpc run may take.
const TIME_LIMIT: Duration = Duration::from_secs(20);
/// Address space one gpc run may use (KiB).
const MEMORY_LIMIT_KB: u64 = 4 << 20;

/// What a mutant is and how gpc is asked to read it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Grammar,
    Tree,
    MapToml,
    MapBarn,
    MapRos,
    RosImage,
    Experiment,
    Inputs,
    Steps,
    Checkpoint,
    /// A template nesting near the reader's limit around an include or a hole.
    DeepTemplate,
    /// A viewer page of episodes from a second to days long, on one to a dozen maps.
    LongView,
    /// An external controller that hangs, babbles, answers half a line or exits.
    External,
}

/// The shipped files each kind starts from.
fn seeds(kind: Kind) -> Vec<PathBuf> {
    let files = |dir: &str, ext: &str| -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == ext))
            .collect();
        v.sort();
        v
    };
    let root = Path::new(ROOT);
    match kind {
        Kind::Grammar => files("grammars", "cfg"),
        Kind::Tree => {
            let mut v = files("tests/data/trees", "tree");
            v.retain(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("good"))
            });
            v.push(root.join("grammars/goal_best.tree"));
            v
        }
        Kind::MapToml => files("maps", "toml"),
        Kind::MapBarn => files("tests/data/barn", "json"),
        Kind::MapRos | Kind::RosImage | Kind::DeepTemplate | Kind::LongView | Kind::External => {
            vec![]
        }
        Kind::Experiment => files("examples", "toml"),
        Kind::Inputs => vec![root.join("examples/inputs.json")],
        Kind::Steps => vec![root.join("examples/steps.jsonl")],
        Kind::Checkpoint => vec![],
    }
}

/// Fragments worth inserting: brackets, quotes, numbers at the edges, keywords.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    "\"",
    ",",
    ";",
    "=",
    "::=",
    "|",
    "..",
    "?R",
    "#",
    "\n",
    "-",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0.0",
    "4294967295",
    "18446744073709551616",
    "999999999999",
    "min(",
    "ifGrDelay(",
    "include(\"x.tree\")",
    "include(\"/dev/zero\")",
    "\u{ff}",
    "\u{0}",
    "é",
    "[robot]",
    "[[box]]",
    "[goal]",
    "true",
    "t_sim = 1e308",
    "population = 1000000000000",
    "dt = 1e-300",
    "size = [7.0, 7.0, 99.0]",
    "grammar",
    "start",
    "subset 9 {",
    "template",
    "---",
    "in15",
    "in0",
    "\r\n",
    "\t",
];

fn mutate(rng: &mut ChaCha8Rng, src: &[u8], other: &[u8]) -> Vec<u8> {
    let mut v = src.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        let at = if v.is_empty() {
            0
        } else {
            rng.random_range(0..=v.len())
        };
        match rng.random_range(0..10) {
            0 => {
                // Flip a byte (invalid UTF-8 included).
                if !v.is_empty() {
                    let i = rng.random_range(0..v.len());
                    v[i] = rng.random();
                }
            }
            1 | 2 => {
                let t = TOKENS[rng.random_range(0..TOKENS.len())];
                v.splice(at..at, t.bytes());
            }
            3 => {
                let end = (at + rng.random_range(1..40)).min(v.len());
                v.drain(at..end);
            }
            4 => {
                // Duplicate a stretch (duplicate keys, rules, obstacles).
                let end = (at + rng.random_range(1..200)).min(v.len());
                let piece = v[at..end].to_vec();
                let to = rng.random_range(0..=v.len());
                v.splice(to..to, piece);
            }
            5 => v.truncate(at),
            6 => {
                // A line from another file of the same kind.
                let lines: Vec<&[u8]> = other.split(|&b| b == b'\n').collect();
                let l = lines[rng.random_range(0..lines.len())];
                v.splice(at..at, l.iter().copied().chain([b'\n']));
            }
            7 => {
                // Deep nesting.
                let n = rng.random_range(100..30_000);
                let open = ["min(", "(", "[", "{"][rng.random_range(0..4)];
                v.splice(at..at, open.repeat(n).bytes());
            }
            8 => {
                // Replace a number with an extreme one.
                let t = ["1e308", "-1e308", "nan", "0", "-1", "1e-300", "4294967296"]
                    [rng.random_range(0..7)];
                let s = String::from_utf8_lossy(&v).into_owned();
                if let Some(pos) = s.find(|c: char| c.is_ascii_digit()) {
                    let end = s[pos..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                        .map_or(s.len(), |e| pos + e);
                    v = format!("{}{t}{}", &s[..pos], &s[end..]).into_bytes();
                }
            }
            _ => {
                // A very long line.
                let n = rng.random_range(1000..200_000);
                v.splice(at..at, std::iter::repeat_n(b'x', n));
            }
        }
    }
    v
}

/// The outcome of one gpc run.
struct Ran {
    code: Option<i32>,
    stderr: String,
    timed_out: bool,
}

fn run_gpc(args: &[&str], cwd: &Path) -> Ran {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_LIMIT_KB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_gpc"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("gpc runs");
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        // The first megabyte is enough to judge; the rest is drained so gpc never blocks.
        let _ = (&mut err).take(1 << 20).read_to_end(&mut s);
        let _ = std::io::copy(&mut err, &mut std::io::sink());
        s
    });
    let started = Instant::now();
    let (code, timed_out) = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break (status.code(), false);
        }
        if started.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stderr = String::from_utf8_lossy(&reader.join().unwrap()).into_owned();
    Ran {
        code,
        stderr,
        timed_out,
    }
}

/// A prepared workspace: a run directory whose checkpoint is mutated, a ROS map.
struct Fixtures {
    dir: tempfile::TempDir,
    checkpoint: Vec<u8>,
    run: PathBuf,
}

fn fixtures() -> Fixtures {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let r = run_gpc(
        &[
            "evolve",
            "grammars/nav.cfg",
            "--out",
            run.to_str().unwrap(),
            "--generations",
            "1",
            "--population",
            "4",
            "--t-sim",
            "3",
            "-q",
        ],
        Path::new(ROOT),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let checkpoint = std::fs::read(run.join("checkpoint.json")).unwrap();
    let ros = dir.path().join("ros");
    std::fs::create_dir(&ros).unwrap();
    let mut pgm = String::from("P2\n# a 20x20 room\n20 20\n255\n");
    for y in 0..20 {
        for x in 0..20 {
            let wall = x == 0 || y == 0 || x == 19 || y == 19 || (x == 10 && y < 12);
            pgm.push_str(if wall { "0 " } else { "254 " });
        }
        pgm.push('\n');
    }
    std::fs::write(ros.join("room.pgm"), pgm).unwrap();
    std::fs::write(
        ros.join("room.yaml"),
        "image: room.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
    )
    .unwrap();
    std::fs::write(
        ros.join("room.toml"),
        "[robot]\nstart = [0.5, 0.5, 0.0]\n[goal]\nat = [1.5, 1.5]\n",
    )
    .unwrap();
    Fixtures {
        dir,
        checkpoint,
        run,
    }
}

/// Errors that are not about a file's content, so have no place in one: a page past the
/// viewer's bounds, a `max_depth` given on no file's line (the command line's default).
fn unplaced_allowed(kind: Kind, stderr: &str) -> bool {
    match kind {
        Kind::LongView => stderr.contains("a viewer page"),
        Kind::DeepTemplate => stderr.contains("max_depth may be at most"),
        _ => false,
    }
}

/// `open` `n` deep around `inner`.
fn nest(n: usize, inner: &str) -> String {
    format!("{}{inner}{}", "min(".repeat(n), ")".repeat(n))
}

/// A generated case of the kinds that are not mutated files: the file errors must be placed
/// in (`work` for any file in it), and the arguments.
fn generated(kind: Kind, rng: &mut ChaCha8Rng, work: &Path) -> (PathBuf, Vec<String>) {
    use std::os::unix::fs::PermissionsExt;
    let root = Path::new(ROOT);
    let s = |p: &Path| p.display().to_string();
    match kind {
        Kind::DeepTemplate => {
            let inner = if rng.random_bool(0.5) {
                let depth = rng.random_range(1..=300);
                let tree = format!(
                    "# gpc tree\ngrammar = \"nav\"\n---\n{}\n",
                    nest(depth, "wheels")
                );
                std::fs::write(work.join("inc.tree"), tree).unwrap();
                "include(\"inc.tree\")".to_string()
            } else {
                "?R".to_string()
            };
            let nav = std::fs::read_to_string(root.join("grammars/nav.cfg")).unwrap();
            let depth = rng.random_range(0..=300);
            let g = work.join("deep.cfg");
            std::fs::write(
                &g,
                format!("{nav}\ntemplate deep = {};\n", nest(depth, &inner)),
            )
            .unwrap();
            let args = match rng.random_range(0..3) {
                0 => vec!["check".into(), s(&g)],
                _ => vec![
                    "evolve".into(),
                    s(&g),
                    "--template".into(),
                    "deep".into(),
                    "--dry-run".into(),
                    "-q".into(),
                ],
            };
            (work.to_path_buf(), args)
        }
        Kind::LongView => {
            let tree = work.join("still.tree");
            std::fs::write(&tree, "# gpc tree\ngrammar = \"nav\"\n---\nzeros\n").unwrap();
            let time = 10f64.powf(rng.random_range(0.0..5.5));
            let mut args = vec![
                "view".into(),
                s(&tree),
                "-g".into(),
                s(&root.join("grammars/nav.cfg")),
                "--time".into(),
                format!("{time:.1}"),
                "-o".into(),
                s(&work.join("v.html")),
                "--map".into(),
            ];
            for _ in 0..rng.random_range(1..=12) {
                args.push(s(&root.join("maps/fig5-random.toml")));
            }
            (tree, args)
        }
        _ => {
            let body = [
                "sleep 1000",
                "while read l; do echo garbage; done",
                "while read l; do printf '[1, '; done",
                "read l; echo '[0.1, 0.1]'; exit 3",
                "while read l; do echo '[NaN, 1e309]'; done",
                "exec yes '[0.5, 0.5]'",
                "read l; sleep 1000",
                "exit 0",
            ][rng.random_range(0..8)];
            let ctl = work.join("ctl.sh");
            std::fs::write(&ctl, format!("#!/bin/sh\n{body}\n")).unwrap();
            std::fs::set_permissions(&ctl, std::fs::Permissions::from_mode(0o755)).unwrap();
            let args = vec![
                "bench".into(),
                s(&ctl),
                "--suite".into(),
                format!("gen:n={}", rng.random_range(1..=3)),
                "--time".into(),
                "3".into(),
                "--answer-timeout".into(),
                "0.3".into(),
            ];
            (ctl, args)
        }
    }
}

/// One mutant: writes it, runs gpc on it, and says what went wrong, if anything.
fn check_one(kind: Kind, idx: usize, seed: u64, fx: &Fixtures) -> Option<String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (idx as u64).wrapping_mul(0x9E37_79B9));
    let work = fx.dir.path().join(format!("m{idx}"));
    std::fs::create_dir_all(&work).unwrap();
    let root = Path::new(ROOT);
    let (file, args): (PathBuf, Vec<String>) = match kind {
        Kind::DeepTemplate | Kind::LongView | Kind::External => generated(kind, &mut rng, &work),
        Kind::Checkpoint => {
            let run = work.join("run");
            copy_dir(&fx.run, &run);
            let m = mutate(&mut rng, &fx.checkpoint, &fx.checkpoint);
            let f = run.join("checkpoint.json");
            std::fs::write(&f, m).unwrap();
            let args = vec![
                "evolve",
                "--resume",
                run.to_str().unwrap(),
                "-q",
                "--generations",
                "2",
            ];
            (f, args.into_iter().map(String::from).collect())
        }
        Kind::MapRos | Kind::RosImage => {
            let ros = work.join("ros");
            copy_dir(&fx.dir.path().join("ros"), &ros);
            let name = if kind == Kind::MapRos {
                "room.yaml"
            } else {
                "room.pgm"
            };
            let f = ros.join(name);
            let src = std::fs::read(&f).unwrap();
            std::fs::write(&f, mutate(&mut rng, &src, &src)).unwrap();
            let args = vec![
                "map".to_string(),
                "show".into(),
                ros.join("room.yaml").display().to_string(),
                "--svg".into(),
                "/dev/null".into(),
            ];
            (f, args)
        }
        _ => {
            let pool = seeds(kind);
            let base = &pool[rng.random_range(0..pool.len())];
            let other = &pool[rng.random_range(0..pool.len())];
            let src = std::fs::read(base).unwrap();
            let mut m = mutate(&mut rng, &src, &std::fs::read(other).unwrap());
            if kind == Kind::Experiment {
                // Relative paths of the examples, made absolute so the mutant can live
                // anywhere; after mutating, so the mutants do not depend on the checkout's
                // path.
                let abs = format!("{ROOT}/").into_bytes();
                let mut out = Vec::with_capacity(m.len());
                let mut i = 0;
                while i < m.len() {
                    if m[i..].starts_with(b"../") {
                        out.extend_from_slice(&abs);
                        i += 3;
                    } else {
                        out.push(m[i]);
                        i += 1;
                    }
                }
                m = out;
            }
            let ext = base.extension().unwrap().to_string_lossy().into_owned();
            let f = work.join(format!("mutant.{ext}"));
            std::fs::write(&f, m).unwrap();
            let p = f.display().to_string();
            let nav = root.join("grammars/nav.cfg").display().to_string();
            let all_ops = root
                .join("tests/data/trees/good_all_ops.tree")
                .display()
                .to_string();
            let args: Vec<String> = match kind {
                Kind::Grammar => vec!["check".into(), p],
                Kind::Tree => {
                    let mut a = vec!["show".into(), p, "-g".into()];
                    a.push(if base.ends_with("goal_best.tree") {
                        root.join("grammars/goal.cfg").display().to_string()
                    } else {
                        nav
                    });
                    if idx.is_multiple_of(3) {
                        a.push("--simplify".into());
                    }
                    a
                }
                Kind::MapToml | Kind::MapBarn => {
                    vec![
                        "map".into(),
                        "show".into(),
                        p,
                        "--svg".into(),
                        "/dev/null".into(),
                    ]
                }
                Kind::Experiment => {
                    vec![
                        "evolve".into(),
                        "--config".into(),
                        p,
                        "--dry-run".into(),
                        "-q".into(),
                    ]
                }
                Kind::Inputs => vec![
                    "eval".into(),
                    all_ops,
                    "-g".into(),
                    nav,
                    "--inputs".into(),
                    p,
                ],
                Kind::Steps => vec![
                    "eval".into(),
                    all_ops,
                    "-g".into(),
                    nav,
                    "--steps".into(),
                    p,
                ],
                _ => unreachable!(),
            };
            (f, args)
        }
    };
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = run_gpc(&argv, root);
    let problem = if r.timed_out {
        Some("timed out".to_string())
    } else if r.stderr.contains("panicked") || r.stderr.contains("RUST_BACKTRACE") {
        Some("panicked".to_string())
    } else {
        match r.code {
            Some(0) => (kind == Kind::LongView
                && std::fs::metadata(work.join("v.html")).map_or(0, |m| m.len()) > 40 << 20)
                .then(|| "a viewer page past 40 MB".to_string()),
            Some(2) => {
                // A generated case's errors may be in any of its files.
                let here = if file == work {
                    format!("--> {}/", work.display())
                } else {
                    format!("--> {}:", file.display())
                };
                // A ROS map is three files: an error may be in any of them, and an image has
                // no lines, so naming it is its place.
                let ros = work.join("ros");
                let located = r.stderr.contains(&here)
                    || (matches!(kind, Kind::MapRos | Kind::RosImage)
                        && (r.stderr.contains(&format!("--> {}", ros.display()))
                            || r.stderr
                                .contains(&format!("{}: image", ros.join("room.pgm").display()))));
                (!located && !unplaced_allowed(kind, &r.stderr))
                    .then(|| "an error without its place".to_string())
            }
            Some(c) => Some(format!("exit status {c}")),
            None => Some("killed by a signal".to_string()),
        }
    };
    match problem {
        None => {
            let _ = std::fs::remove_dir_all(&work);
            None
        }
        Some(p) => {
            let kept = std::env::temp_dir().join(format!("gpc-fuzz-{seed}-{idx}"));
            let _ = std::fs::remove_dir_all(&kept);
            copy_dir(&work, &kept);
            let tail: String = r.stderr.chars().take(600).collect();
            Some(format!(
                "{kind:?} mutant {idx} (seed {seed}): {p}\n  gpc {}\n  kept in {}\n  stderr: {tail}",
                args.join(" "),
                kept.display()
            ))
        }
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

#[test]
fn mutants_of_every_file_kind_never_crash_and_always_say_where() {
    let n: usize = std::env::var("GPC_FUZZ_MUTANTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5000);
    let seed: u64 = std::env::var("GPC_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261213);
    let fx = fixtures();
    // Shares of the mutants: the cheap file kinds most, resumed checkpoints least.
    let plan: Vec<Kind> = (0..n)
        .map(|i| match i % 44 {
            0..=6 => Kind::Grammar,
            7..=14 => Kind::Tree,
            15..=21 => Kind::MapToml,
            22..=24 => Kind::MapBarn,
            25..=26 => Kind::MapRos,
            27 => Kind::RosImage,
            28..=32 => Kind::Experiment,
            33..=35 => Kind::Inputs,
            36..=38 => Kind::Steps,
            39 => Kind::Checkpoint,
            40 | 41 => Kind::DeepTemplate,
            42 => Kind::LongView,
            _ => Kind::External,
        })
        .collect();
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .max(2);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= plan.len() {
                    break;
                }
                if let Some(f) = check_one(plan[i], i, seed, &fx) {
                    failures.lock().unwrap().push(f);
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    eprintln!(
        "fuzz: {n} mutants (seed {seed}), {} failures",
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {n} mutants failed:\n{}",
        failures.len(),
        failures
            .iter()
            .take(20)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}
