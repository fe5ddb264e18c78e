//! Duplicate removal, bloat control, MAP-Elites, age layers and the search-quality curve
//! through the binary: each deterministic for any thread count, resumed exactly, honoured
//! (another run than without it), and the curve written, reported and drawn.

use crate::common::gpc;
use crate::runs::*;
use std::path::Path;

/// A stats.csv column of every generation.
fn column(dir: &Path, name: &str) -> Vec<f64> {
    let text = read(&dir.join("stats.csv"));
    let mut lines = text.lines();
    let at = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == name)
        .unwrap();
    lines
        .map(|l| l.split(',').nth(at).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn duplicate_removal_is_deterministic_resumes_exactly_and_keeps_generations_distinct() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = tmp.path().join("plain");
    evolve_into(&tiny_edited(&tmp.path().join("p"), &[], ""), &plain, &[]);
    // The thesis's rule: bred generations may repeat a tree.
    assert!(column(&plain, "unique").iter().any(|&u| u < 12.0));
    for rule in ["structural", "semantic"] {
        let dir = tmp.path().join(rule);
        let cfg = tiny_edited(&dir, &[], &format!("duplicates = \"{rule}\""));
        let a = same_on_any_threads_and_resumed(&cfg, &dir);
        assert!(read(&a.join("config.toml")).contains(&format!("duplicates = \"{rule}\"")));
        assert!(
            column(&a, "unique").iter().all(|&u| u == 12.0),
            "{rule}: every generation holds 12 distinct trees"
        );
        assert_ne!(stats_without_wall(&a), stats_without_wall(&plain));
    }
    // A run of the default rule does not name it in its config.
    assert!(!read(&plain.join("config.toml")).contains("duplicates"));
}

#[test]
fn bloat_control_is_deterministic_resumes_exactly_and_is_honoured() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, selection, bloat) in [
        (
            "lexicographic",
            "kind = \"tournament\"\nsize = 3",
            "kind = \"lexicographic\"",
        ),
        (
            "tarpeian",
            "kind = \"lexicase\"",
            "kind = \"tarpeian\"\nrate = 0.5",
        ),
    ] {
        let dir = tmp.path().join(name);
        let sel = format!("[selection]\n{selection}");
        let cfg = tiny_edited(&dir, &[], &format!("{sel}\n[bloat]\n{bloat}"));
        let a = same_on_any_threads_and_resumed(&cfg, &dir);
        assert!(read(&a.join("config.toml")).contains("[bloat]"));
        let without = dir.join("without");
        evolve_into(&tiny_edited(&dir.join("w"), &[], &sel), &without, &[]);
        assert_ne!(
            stats_without_wall(&a),
            stats_without_wall(&without),
            "{name}"
        );
    }
}

#[test]
fn map_elites_is_deterministic_resumes_exactly_and_is_honoured() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("elites");
    let cfg = tiny_edited(&dir, &[], "[selection]\nkind = \"map-elites\"\nbins = 2");
    let a = same_on_any_threads_and_resumed(&cfg, &dir);
    assert!(read(&a.join("config.toml")).contains("kind = \"map-elites\""));
    let tournament = dir.join("tournament");
    let sel = "[selection]\nkind = \"tournament\"\nsize = 3";
    evolve_into(&tiny_edited(&dir.join("t"), &[], sel), &tournament, &[]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&tournament));
}

#[test]
fn age_layers_are_deterministic_resume_exactly_and_are_honoured() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("alps");
    // Restarts at generations 2, 4 and 6; the run stopped after generation 2 resumes just
    // after one.
    let alps = "[alps]\nlayers = 3\nage_gap = 2";
    let cfg = tiny_edited(&dir, &[], alps);
    let a = same_on_any_threads_and_resumed(&cfg, &dir);
    let config = read(&a.join("config.toml"));
    assert!(config.contains("[alps]") && config.contains("aging = \"polynomial\""));
    let checkpoint = read(&a.join("checkpoint.json"));
    assert!(checkpoint.contains("\"layers\"") && checkpoint.contains("\"age\""));
    let plain = dir.join("plain");
    evolve_into(&tiny_edited(&dir.join("p"), &[], ""), &plain, &[]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&plain));
    assert!(!read(&plain.join("checkpoint.json")).contains("\"layers\""));
    // Every island has its own layers; migrants land in them.
    let isl = tmp.path().join("islands");
    let islands = "[islands]\ncount = 2\nmigration_interval = 2\nmigrants = 1";
    let cfg = tiny_edited(&isl, &[], &format!("{alps}\n{islands}"));
    same_on_any_threads_and_resumed(&cfg, &isl);
}

#[test]
fn bloat_and_duplicate_errors_name_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    for (extra, want) in [
        (
            "[bloat]\nkind = \"lexicographic\"\n",
            "`bloat.kind`: lexicographic needs tournament, lexicase, novelty or map-elites selection",
        ),
        (
            "[selection]\nkind = \"lexicase\"\n[bloat]\nkind = \"tarpeian\"\nrate = 1.5\n",
            "`bloat.rate`: must be between 0 and 1",
        ),
        ("duplicates = \"exact\"\n", "unknown variant `exact`"),
        (
            "quality_every = 5\n",
            "`quality_every`: needs validation_suites",
        ),
        (
            "[selection]\nkind = \"map-elites\"\nbins = 0\n",
            "`selection.bins`: must be between 1 and 10",
        ),
        ("[alps]\nlayers = 1\n", "`alps.layers`: must be between 2 and 100"),
        ("[alps]\nlayers = 7\n", "`alps.layers`: leaves fewer than 2 individuals"),
        ("[alps]\nage_gap = 0\n", "`alps.age_gap`: must be between 1"),
        ("[alps]\naging = \"cubic\"\n", "unknown variant `cubic`"),
        (
            "[selection]\nkind = \"map-elites\"\n[alps]\n",
            "`alps`: does not combine with map-elites",
        ),
    ] {
        let cfg = tiny_edited(&tmp.path().join("e"), &[], extra);
        let out = tmp.path().join("unused");
        let (code, _, err) = gpc(&["evolve", "--config", &cfg, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 2, "{extra}: {err}");
        assert!(err.contains(want) && err.contains("tiny.toml:"), "{err}");
    }
}

#[test]
fn the_search_quality_curve_is_written_reported_and_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let runs: Vec<_> = [1, 2]
        .iter()
        .map(|&seed| {
            let dir = tmp.path().join(format!("lexicase-s{seed}"));
            evolve_into(&quality_config(&tmp.path().join("cfg"), seed), &dir, &[]);
            dir
        })
        .collect();
    let q = read(&runs[0].join("quality.csv"));
    let rows: Vec<&str> = q.lines().collect();
    assert_eq!(
        rows[0],
        "generation,episodes,evaluations,suite,maps,successes,rate"
    );
    // Generations 0, 2, 4 and the last, 5, each on both suites.
    assert_eq!(rows.len(), 1 + 4 * 2, "{q}");
    assert!(
        rows[1].starts_with("0,20,10,gen:kind=mixed;n=4;seed=600"),
        "{q}"
    );
    assert!(rows[8].starts_with("5,120,"), "{q}");
    assert!(rows[2].contains(",3,"), "{q}");
    let (code, out, err) = gpc(&["report", runs[0].to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("search quality (validation success): gen 0 (20 episodes): "),
        "{out}"
    );
    let svg = tmp.path().join("quality.svg");
    let mut args = vec!["report", "--quality-plot", svg.to_str().unwrap()];
    args.extend(runs.iter().map(|r| r.to_str().unwrap()));
    let (code, _, err) = gpc(&args);
    assert_eq!(code, 0, "{err}");
    let text = read(&svg);
    assert!(text.contains("lexicase (median of 2 seeds"), "{text}");
    assert_eq!(text.matches("<polyline").count(), 1, "one method");
    // A run without the curve is a clear error, not a silent gap.
    let plain = tmp.path().join("plain");
    evolve_into(&tiny_config(tmp.path()), &plain, &[]);
    let (code, _, err) = gpc(&[
        "report",
        "--quality-plot",
        svg.to_str().unwrap(),
        plain.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("no quality.csv"), "{err}");
}
