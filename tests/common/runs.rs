//! The tiny experiment and the run-directory comparisons shared by the evolve and MPI tests
//! (each test crate uses only some of them).
#![allow(dead_code)]

use super::common::gpc;
use std::path::Path;

pub const TINY: &str = r#"
name = "tiny"
grammar = "GRAMMAR"
subsets = [1, 2]
maps = ["MAP_A", "MAP_B"]
fitness = "f3"
population = 12
generations = 6
p_mut = 0.1
t_sim = 6.0
seed = 42
"#;

pub fn tiny_config(dir: &Path) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = TINY
        .replace("GRAMMAR", &format!("{root}/grammars/nav.cfg"))
        .replace("MAP_A", &format!("{root}/maps/fig6-a.toml"))
        .replace("MAP_B", &format!("{root}/maps/fig5-rooms.toml"));
    let p = dir.join("tiny.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// The columns of stats.csv but `skip`, named by its header, one line per generation.
pub fn stats_without(dir: &Path, skip: &[&str]) -> String {
    let text = std::fs::read_to_string(dir.join("stats.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !skip.contains(&header[i]))
        .collect();
    std::iter::once(header.join(","))
        .chain(lines.map(|l| {
            let cols: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cols[i]).collect::<Vec<_>>().join(",")
        }))
        .collect::<Vec<_>>()
        .join("\n")
}

/// stats.csv without the column that measures the machine rather than the run: a resumed
/// run's counters (evaluations, cache hits, steps) are the uninterrupted run's.
pub fn stats_without_wall(dir: &Path) -> String {
    stats_without(dir, &["wall_seconds"])
}

/// Runs `gpc` and insists that it succeeds.
pub fn evolve_ok(args: &[&str]) {
    let (code, _, err) = gpc(args);
    assert_eq!(code, 0, "gpc {args:?}: {err}");
}

/// Runs the experiment `cfg` into `a` on one thread and into `b` on two.
pub fn on_one_and_two_threads(cfg: &str, a: &Path, b: &Path) {
    for (dir, threads) in [(a, "1"), (b, "2")] {
        evolve_ok(&[
            "evolve",
            "--config",
            cfg,
            "--out",
            dir.to_str().unwrap(),
            "--threads",
            threads,
            "--quiet",
        ]);
    }
}

pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `gpc evolve --config cfg --out dir -q` and `extra` flags, insisting that it succeeds.
pub fn evolve_into(cfg: &str, dir: &Path, extra: &[&str]) {
    let mut args = vec![
        "evolve",
        "--config",
        cfg,
        "--out",
        dir.to_str().unwrap(),
        "-q",
    ];
    args.extend_from_slice(extra);
    evolve_ok(&args);
}

/// `gpc evolve --resume dir --generations generations -q`, insisting that it succeeds.
pub fn resume_to(dir: &Path, generations: &str) {
    evolve_ok(&[
        "evolve",
        "--resume",
        dir.to_str().unwrap(),
        "--generations",
        generations,
        "-q",
    ]);
}

/// The files of two runs that must not depend on how many threads or processes computed
/// them.
pub fn assert_same_run(a: &Path, b: &Path) {
    let read = |p: std::path::PathBuf| std::fs::read_to_string(&p).unwrap();
    assert_eq!(read(a.join("best.tree")), read(b.join("best.tree")));
    assert_eq!(
        stats_without(a, &["wall_seconds"]),
        stats_without(b, &["wall_seconds"])
    );
    assert_eq!(read(a.join("history.jsonl")), read(b.join("history.jsonl")));
}

/// The tiny experiment in `dir` with the `(from, to)` replacements made and `extra` appended.
pub fn tiny_edited(dir: &Path, replace: &[(&str, &str)], extra: &str) -> String {
    std::fs::create_dir_all(dir).unwrap();
    let cfg = tiny_config(dir);
    let mut text = std::fs::read_to_string(&cfg).unwrap();
    for (from, to) in replace {
        text = text.replace(from, to);
    }
    std::fs::write(&cfg, format!("{text}\n{extra}\n")).unwrap();
    cfg
}

/// Runs `cfg` on one and two threads (`tmp/a`, `tmp/b`) and stopped after generation 2 then
/// resumed (`tmp/split`), checks the three are the same run, and returns `tmp/a`.
pub fn same_on_any_threads_and_resumed(cfg: &str, tmp: &Path) -> std::path::PathBuf {
    let (a, b) = (tmp.join("a"), tmp.join("b"));
    on_one_and_two_threads(cfg, &a, &b);
    assert_same_run(&a, &b);
    let split = tmp.join("split");
    evolve_into(cfg, &split, &["--generations", "2"]);
    resume_to(&split, "6");
    assert_eq!(read(&a.join("best.tree")), read(&split.join("best.tree")));
    assert_eq!(stats_without_wall(&a), stats_without_wall(&split));
    assert_eq!(
        read(&a.join("history.jsonl")),
        read(&split.join("history.jsonl"))
    );
    a
}

/// The tiny experiment on navplus with evolved constants (subsets 1 and 6), plus `extra`.
pub fn with_constants(dir: &Path, extra: &str) -> String {
    let replace = [
        ("grammars/nav.cfg", "grammars/navplus.cfg"),
        ("subsets = [1, 2]", "subsets = [1, 6]"),
        ("p_mut = 0.1", "p_mut = 0.6"),
    ];
    tiny_edited(dir, &replace, extra)
}

/// A tiny run with a validation suite and a search-quality curve every 2 generations.
pub fn quality_config(dir: &Path, seed: u64) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = format!(
        r#"
name = "quality-tiny"
grammar = "{root}/grammars/nav.cfg"
subsets = [1, 2, 3]
maps = ["{root}/maps/fig6-a.toml"]
train_suites = ["gen:kind=mixed,n=20,seed=1,size=6x6,obstacles=6"]
maps_per_generation = 2
validation_suites = ["gen:kind=mixed,n=4,seed=600,size=6x6,obstacles=6", "gen:kind=mixed,n=3,seed=700,size=6x6,obstacles=6"]
validate_top = 2
quality_every = 2
end_on_contact = true
proximity = "clearance"
fitness = "success"
population = 10
generations = 5
t_sim = 10.0
seed = {seed}
[selection]
kind = "lexicase"
"#
    );
    std::fs::create_dir_all(dir).unwrap();
    let cfg = dir.join("quality.toml");
    std::fs::write(&cfg, text).unwrap();
    cfg.to_str().unwrap().to_string()
}
