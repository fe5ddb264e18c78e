//! `gpc evolve` end to end through the binary: determinism across thread counts, resume equal
//! to an uninterrupted run, the run directory's files, and config errors naming the key.

use crate::common;
use std::path::Path;

use common::gpc;

use crate::runs::*;

#[test]
fn same_seed_same_result_for_any_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    on_one_and_two_threads(&cfg, &a, &b);
    assert_eq!(read(&a.join("best.tree")), read(&b.join("best.tree")));
    // Everything but the wall time is identical, cache counters and steps included.
    assert_eq!(
        stats_without(&a, &["wall_seconds"]),
        stats_without(&b, &["wall_seconds"])
    );
    for f in [
        "best.tree",
        "stats.csv",
        "fitness.svg",
        "fitness.png",
        "config.toml",
        "checkpoint.json",
        "best.svg",
        "best.png",
        "grammar.cfg",
    ] {
        assert!(a.join(f).exists(), "{f} missing");
    }
    assert_eq!(
        read(&a.join("stats.csv")).lines().count(),
        1 + 7,
        "header + generations 0..=6"
    );
    // The best tree loads and shows with the run's own grammar.
    let (code, out, err) = gpc(&["show", a.join("best.tree").to_str().unwrap(), "--stats"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("nodes:"), "{out}");
}

/// An interrupted and resumed run of `fitness` against an uninterrupted one.
fn resume_matches(fitness: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("fitness = \"f3\"", &format!("fitness = \"{fitness}\""));
    std::fs::write(&cfg, text).unwrap();
    let whole = tmp.path().join("whole");
    let split = tmp.path().join("split");
    evolve_into(&cfg, &whole, &[]);
    evolve_into(&cfg, &split, &["--generations", "2"]);
    // As if killed after writing history.jsonl for generation 3 but before its checkpoint,
    // in the middle of the next line: the resumed run cuts the history back to generation 2.
    let history = split.join("history.jsonl");
    let mut h = read(&history);
    h.push_str("{\"generation\":3,\"fitness\":0,\"size\":1,\"tree\":\"ones\"}\n{\"generat");
    std::fs::write(&history, h).unwrap();
    resume_to(&split, "6");
    assert_eq!(
        read(&whole.join("best.tree")),
        read(&split.join("best.tree"))
    );
    assert_eq!(stats_without_wall(&whole), stats_without_wall(&split));
    // The best of each generation, 0..=6, once each.
    let h = read(&whole.join("history.jsonl"));
    assert_eq!(h, read(&split.join("history.jsonl")));
    assert_eq!(h.lines().count(), 7, "{h}");
}

#[test]
fn resumed_equals_uninterrupted() {
    resume_matches("f3");
    // Eq. 2's γ grows with the generation: the resumed run must pick it up where it stopped.
    resume_matches("f2");
}

/// The tiny experiment with `[selection]` set to `table`.
fn with_selection(dir: &Path, table: &str) -> String {
    tiny_edited(dir, &[], &format!("[selection]\n{table}"))
}

#[test]
fn lexicase_is_deterministic_resumes_exactly_and_selects_differently() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = with_selection(tmp.path(), "kind = \"lexicase\"");
    let a = same_on_any_threads_and_resumed(&cfg, tmp.path());
    assert!(read(&a.join("config.toml")).contains("kind = \"lexicase\""));
    // The per-episode scores travel in the checkpoint, two maps: 32 hex digits each.
    let checkpoint = read(&a.join("checkpoint.json"));
    let cases = checkpoint
        .split("\"case_bits\":\"")
        .nth(1)
        .expect("case_bits");
    assert_eq!(
        cases.find('"'),
        Some(32),
        "{}",
        &cases[..40.min(cases.len())]
    );
    // The key is honoured: the same seed under tournaments breeds other generations, and its
    // checkpoint carries no case scores.
    let t = tmp.path().join("t");
    let tcfg = with_selection(&tmp.path().join("t-cfg"), "kind = \"tournament\"\nsize = 3");
    evolve_into(&tcfg, &t, &[]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&t));
    assert!(!read(&t.join("checkpoint.json")).contains("case_bits"));
}

#[test]
fn novelty_is_deterministic_resumes_exactly_and_keeps_its_archive() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = with_selection(tmp.path(), "kind = \"novelty\"\nk = 5\narchive_add = 2");
    let a = same_on_any_threads_and_resumed(&cfg, tmp.path());
    // Two behaviours joined the archive from each of the 6 generations bred from.
    let archive = read(&a.join("archive.csv"));
    let rows: Vec<&str> = archive.lines().collect();
    assert_eq!(
        rows[0],
        "island,generation,progress,wander,reached,collided"
    );
    assert_eq!(rows.len(), 1 + 2 * 6, "{archive}");
    assert!(
        rows[1..].iter().all(|r| r.split(',').count() == 6),
        "{archive}"
    );
    assert_eq!(read(&tmp.path().join("split/archive.csv")), archive);
    let checkpoint = read(&a.join("checkpoint.json"));
    assert!(checkpoint.contains("\"archive_bits\":\"") && checkpoint.contains("behaviour_bits"));
    // Novelty as lexicase's last case: the same guarantees, its own archive.
    let lex = tmp.path().join("lex");
    let lcfg = with_selection(&lex, "kind = \"lexicase\"\nnovelty_k = 5");
    let l = same_on_any_threads_and_resumed(&lcfg, &lex);
    assert_eq!(read(&l.join("archive.csv")).lines().count(), 1 + 3 * 6);
    assert_eq!(
        read(&lex.join("split/archive.csv")),
        read(&l.join("archive.csv"))
    );
    // Weight 0 is a tournament of 4 over the fitness rank: other generations than half novelty.
    let w0 = tmp.path().join("w0");
    let w0cfg = with_selection(&tmp.path().join("w0-cfg"), "kind = \"novelty\"\nweight = 0");
    evolve_into(&w0cfg, &w0, &[]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&w0));
}

#[test]
fn gaussian_constant_mutation_is_deterministic_resumes_exactly_and_is_honoured() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = with_constants(tmp.path(), "[constant_mutation]\nsigma = 0.05\nshare = 0.8");
    let a = same_on_any_threads_and_resumed(&cfg, tmp.path());
    assert!(read(&a.join("config.toml")).contains("[constant_mutation]"));
    // Without the table the same seed breeds other generations.
    let plain = tmp.path().join("plain");
    evolve_into(&with_constants(&tmp.path().join("p"), ""), &plain, &[]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&plain));
    assert!(!read(&plain.join("config.toml")).contains("constant_mutation"));
    // The flag sets sigma and keeps the file's share: the same run as the table's.
    let flagged = tmp.path().join("flagged");
    let other = "[constant_mutation]\nsigma = 0.3\nshare = 0.8";
    let fcfg = with_constants(&tmp.path().join("f"), other);
    evolve_into(&fcfg, &flagged, &["--constant-mutation", "0.05"]);
    assert_same_run(&a, &flagged);
}

#[test]
fn a_timer_in_r_and_at_the_top_resumes_exactly() {
    // navplus 3 and 8 derive `ifGrDelay(...)` at the top in two ways that print alike; a
    // checkpoint keeps trees as text, so a resumed run is the same only if evolution keeps
    // the derivation its text reads back as.
    let tmp = tempfile::tempdir().unwrap();
    let replace = [
        ("grammars/nav.cfg", "grammars/navplus.cfg"),
        ("subsets = [1, 2]", "subsets = [1, 3, 8]"),
        ("population = 12", "population = 40"),
        ("p_mut = 0.1", "p_mut = 0.5"),
        // Without the canonical form this seed's resumed run breeds other generations.
        ("seed = 42", "seed = 2"),
    ];
    let cfg = tiny_edited(tmp.path(), &replace, "");
    let a = same_on_any_threads_and_resumed(&cfg, tmp.path());
    assert!(read(&a.join("config.toml")).contains("    3,\n    8,\n]"));
    assert!(read(&a.join("grammar.cfg")).contains("grammar navplus;"));
}

#[test]
fn f2_gamma_grows_with_elite_rescored_every_generation() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let text = std::fs::read_to_string(&cfg).unwrap().replace(
        "fitness = \"f3\"",
        "fitness = \"f2\"\nrescore_elite = \"every-generation\"",
    );
    std::fs::write(&cfg, text).unwrap();
    let out = tmp.path().join("r");
    evolve_into(&cfg, &out, &[]);
    let stats = read(&out.join("stats.csv"));
    let gammas: Vec<&str> = stats
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap())
        .collect();
    assert_eq!(gammas.first(), Some(&"0.01"));
    assert_eq!(gammas.last(), Some(&"0.07"));
}

#[test]
fn elitism_keeps_the_best() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let out = tmp.path().join("e");
    evolve_ok(&[
        "evolve",
        "--config",
        &cfg,
        "--out",
        out.to_str().unwrap(),
        "--p-mut",
        "1.0",
        "-q",
    ]);
    let text = read(&out.join("stats.csv"));
    let best: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    // f3 is maximised, and the deterministic simulator gives the elite the same score again.
    for w in best.windows(2) {
        assert!(w[1] >= w[0], "best of generation fell: {best:?}");
    }
}

#[test]
fn config_errors_name_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("bad.toml");
    let bad = |toml: &str, wanted: &[&str]| {
        std::fs::write(&p, toml).unwrap();
        let (code, _, err) = gpc(&[
            "evolve",
            "grammars/nav.cfg",
            "--config",
            p.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(code, 2, "{toml}: {err}");
        for w in wanted {
            assert!(err.contains(w), "{toml}: wanted {w:?} in {err}");
        }
    };
    bad(
        "name = \"x\"\np_mut = 3.0\n",
        &["bad.toml:2:1", "`p_mut`: is a probability in [0, 1]"],
    );
    // Two migrants (the default) between islands of two: at the table, whose key is unwritten.
    bad(
        "population = 2\n[islands]\ncount = 2\n",
        &[
            "bad.toml:2:1",
            "`islands.migrants`: must be fewer than the population",
        ],
    );
    // One island has no migrants: a population of two is fine.
    std::fs::write(&p, "population = 2\n").unwrap();
    let (code, _, err) = gpc(&[
        "evolve",
        "grammars/nav.cfg",
        "--config",
        p.to_str().unwrap(),
        "--dry-run",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    bad(
        "name = \"x\"\n[init]\nmethod = \"ramped\"\nd_mn = 3\n",
        &["bad.toml:4:1", "unknown field `d_mn`"],
    );
    bad(
        "population = \"many\"\n",
        &["bad.toml:1:14", "invalid type"],
    );
    bad(
        "population = 10\n[islands]\ncount = 3\nmigrants = 10\n",
        &["bad.toml:4:1", "`islands.migrants`: must be fewer than"],
    );
    bad(
        "[islands]\ncount = 2\ntopology = \"star\"\n",
        &["bad.toml:3:12", "unknown variant `star`"],
    );
    bad(
        "[selection]\nkind = \"lexicase\"\nepsilon = -0.5\n",
        &[
            "bad.toml:3:1",
            "`selection.epsilon`: must be a finite number, 0 or more",
        ],
    );
    bad(
        "[selection]\nkind = \"lexicase\"\nsize = 3\n",
        &["bad.toml:1:1", "unknown field `size`"],
    );
    bad(
        "[selection]\nkind = \"novelty\"\nweight = 1.5\n",
        &[
            "bad.toml:3:1",
            "`selection.weight`: must be between 0 and 1",
        ],
    );
    bad(
        "[selection]\nkind = \"novelty\"\nk = 0\n",
        &[
            "bad.toml:3:1",
            "`selection.k`: must be between 1 and 10,000",
        ],
    );
    bad(
        "[selection]\nkind = \"novelty\"\nepsilon = 1\n",
        &["bad.toml:1:1", "unknown field `epsilon`"],
    );
    bad(
        "[constant_mutation]\nsigma = 0\n",
        &["bad.toml:2:1", "`constant_mutation.sigma`: must be above 0"],
    );
    bad(
        "[constant_mutation]\nsigma = 0.1\nshare = 1.5\n",
        &[
            "bad.toml:3:1",
            "`constant_mutation.share`: must be between 0 and 1",
        ],
    );
    bad(
        "[constant_mutation]\nshare = 0.5\n",
        &["bad.toml", "missing field `sigma`"],
    );
    let (code, _, err) = gpc(&["evolve", "grammars/nav.cfg", "--fitness", "f7", "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown fitness `f7`"), "{err}");
}

#[test]
fn two_stage_flow_on_a_tiny_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let s1 = tmp.path().join("s1");
    let s2 = tmp.path().join("s2");
    evolve_ok(&[
        "evolve",
        "--config",
        "examples/f5-goal.toml",
        "--out",
        s1.to_str().unwrap(),
        "--generations",
        "2",
        "--population",
        "6",
        "-q",
    ]);
    let include = s1.join("best.tree");
    evolve_ok(&[
        "evolve",
        "--config",
        "examples/f6-restricted.toml",
        "--include",
        include.to_str().unwrap(),
        "--out",
        s2.to_str().unwrap(),
        "--generations",
        "2",
        "--population",
        "6",
        "-q",
    ]);
    // Stage 2's best carries stage 1's tree frozen below double(...).
    let best = read(&s2.join("best.tree"));
    let goal_expr = read(&include);
    let goal_expr = goal_expr
        .split("---\n")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .collect::<String>();
    assert!(
        best.split_whitespace()
            .collect::<String>()
            .contains(&format!("{{double({goal_expr})}}")),
        "{best}"
    );
    assert!(best.contains("template = \"restricted\""), "{best}");
    let (code, out, err) = gpc(&["show", s2.join("best.tree").to_str().unwrap(), "--tree"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("[frozen]"), "{out}");
    let (code, out, err) = gpc(&["report", s1.to_str().unwrap(), s2.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("fig26-ahead") && out.contains("fig6-a"),
        "{out}"
    );
}

#[test]
fn report_resimulates_the_runs_own_setup() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    // A robot override and a control period other than the defaults: re-simulating with
    // either default would give other episodes and another score.
    let text = read(Path::new(&cfg))
        .replace("seed = 42", "seed = 42\ndt = 0.2\ngenerations = 3")
        .replace("generations = 6\n", "")
        + "\n[robot]\nbody_radius = 0.14\nwheel_radius = 0.05\n";
    std::fs::write(&cfg, text).unwrap();
    let run = tmp.path().join("r");
    evolve_into(&cfg, &run, &[]);
    let (code, out, err) = gpc(&["report", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
    let row = out.lines().nth(1).unwrap();
    let cols: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(
        cols[2], cols[3],
        "best and re-simulated score differ: {out}"
    );
    // Without the run's robot the same tree scores differently, and report says so.
    let config = run.join("config.toml");
    let edited = read(&config);
    let cut = edited
        .find("[robot]")
        .expect("the effective config keeps [robot]");
    std::fs::write(&config, &edited[..cut]).unwrap();
    let (code, out, err) = gpc(&["report", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let cols: Vec<String> = out
        .lines()
        .nth(1)
        .unwrap()
        .split_whitespace()
        .map(String::from)
        .collect();
    assert_ne!(cols[2], cols[3], "{out}");
    assert!(err.contains("re-simulating the best tree scores"), "{err}");
}

/// The recipe's machinery on a tiny budget: training maps drawn per generation from suites
/// (the same for 1 and 2 threads and after a resume), the final controller chosen on a
/// validation suite and benched on a test suite, bench.txt/bench.json written and shown by
/// `gpc report`.
#[test]
fn suites_draws_validation_and_test_on_a_tiny_budget() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = format!(
        r#"
name = "recipe-tiny"
grammar = "{root}/grammars/navplus.cfg"
template = "steer"
subsets = [1, 2, 3, 4]
maps = ["{root}/maps/fig6-a.toml"]
train_suites = ["gen:kind=mixed,n=20,seed=1,size=6x6,obstacles=6", "{root}/maps/fig5-rooms.toml"]
maps_per_generation = 3
validation_suites = ["gen:kind=mixed,n=4,seed=600,size=6x6,obstacles=6"]
validate_top = 3
test_suites = ["gen:kind=mixed,n=4,seed=1000,size=6x6,obstacles=6"]
end_on_contact = true
proximity = "clearance"
fitness = "success"
population = 10
generations = 3
p_mut = 0.2
t_sim = 15.0
seed = 3
"#
    );
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("recipe.toml");
    std::fs::write(&cfg, text).unwrap();
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let (code, out, err) = gpc(&[
            "evolve",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            err.contains("validating the 3 best distinct trees"),
            "{err}"
        );
        assert!(
            out.contains("test suite gen:kind=mixed,n=4,seed=1000"),
            "{out}"
        );
    }
    assert_eq!(read(&a.join("best.tree")), read(&b.join("best.tree")));
    assert_eq!(
        stats_without(&a, &["wall_seconds"]),
        stats_without(&b, &["wall_seconds"])
    );
    let bench = read(&a.join("bench.txt"));
    assert!(
        bench.contains("validation suite gen:kind=mixed,n=4,seed=600"),
        "{bench}"
    );
    let json: serde_json::Value = serde_json::from_str(&read(&a.join("bench.json"))).unwrap();
    assert_eq!(json["suites"].as_array().unwrap().len(), 2);
    // Stopped after generation 1 and resumed: the same draws, the same final controller.
    evolve_into(cfg.to_str().unwrap(), &c, &["--generations", "1"]);
    resume_to(&c, "3");
    assert_eq!(read(&a.join("best.tree")), read(&c.join("best.tree")));
    assert_eq!(read(&a.join("bench.txt")), read(&c.join("bench.txt")));
    let (code, out, err) = gpc(&["report", a.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("test suite gen:kind=mixed,n=4,seed=1000"),
        "{out}"
    );
    assert!(!err.contains("warning"), "{err}");
}

/// The README's main job: `gpc evolve` with neither an experiment nor a grammar runs the
/// embedded recipe (examples/recipe.toml).
#[test]
fn the_main_job_is_the_embedded_recipe() {
    let (code, out, err) = gpc(&["evolve", "--dry-run"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.trim(), "recipe: the experiment is ready to run");
    // A grammar without an experiment keeps the thesis's structure-free set-up.
    let (code, out, err) = gpc(&["evolve", "grammars/nav.cfg", "--dry-run"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.trim(), "default: the experiment is ready to run");
}

/// A bad validation or test suite is an error at its key before any generation runs.
#[test]
fn a_bad_suite_fails_before_the_run() {
    let root = env!("CARGO_MANIFEST_DIR");
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("bad.toml");
    std::fs::write(
        &cfg,
        format!(
            "name = \"x\"\ngrammar = \"{root}/grammars/nav.cfg\"\nmaps = [\"{root}/maps/fig6-a.toml\"]\n\
             test_suites = [\"gen:n=0\"]\n"
        ),
    )
    .unwrap();
    let out = tmp.path().join("run");
    let (code, _, err) = gpc(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:4:16"), "{err}");
    assert!(err.contains("`n` must be between 1 and 100000"), "{err}");
    assert!(!out.join("stats.csv").exists());
}

/// The tiny experiment on three islands migrating every second generation.
fn island_config(dir: &Path) -> String {
    let cfg = tiny_config(dir);
    let text = read(Path::new(&cfg))
        + "[islands]\ncount = 3\nmigration_interval = 2\nmigrants = 2\ntopology = \"ring\"\n";
    std::fs::write(&cfg, text).unwrap();
    cfg
}

#[test]
fn islands_are_deterministic_and_resume_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = island_config(tmp.path());
    let (a, b, c, one) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
        tmp.path().join("one"),
    );
    on_one_and_two_threads(&cfg, &a, &b);
    assert_eq!(read(&a.join("best.tree")), read(&b.join("best.tree")));
    assert_eq!(
        stats_without(&a, &["wall_seconds"]),
        stats_without(&b, &["wall_seconds"])
    );
    let cp: serde_json::Value = serde_json::from_str(&read(&a.join("checkpoint.json"))).unwrap();
    assert_eq!(
        cp["islands"].as_array().map(Vec::len),
        Some(2),
        "islands 1 and 2"
    );
    let streams: Vec<u64> = std::iter::once(&cp)
        .chain(cp["islands"].as_array().unwrap())
        .map(|i| i["rng_stream"].as_u64().unwrap())
        .collect();
    assert_eq!(streams, [0, 1, 2], "one generator stream per island");
    // Stopped between migrations (after generation 3) and resumed: the same run.
    evolve_into(&cfg, &c, &["--generations", "3"]);
    resume_to(&c, "6");
    assert_eq!(read(&a.join("best.tree")), read(&c.join("best.tree")));
    assert_eq!(stats_without_wall(&a), stats_without_wall(&c));
    // Three islands of 12 are a population of 36, not the one-island run.
    evolve_ok(&[
        "evolve",
        "--config",
        &tiny_config(tmp.path()),
        "--out",
        one.to_str().unwrap(),
        "-q",
    ]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&one));
}

/// Without the `mpi` feature, asking for MPI is an error, not three runs writing one folder.
#[cfg(not(feature = "mpi"))]
#[test]
fn mpi_without_the_feature_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let out = tmp.path().join("x");
    let (code, _, err) = gpc(&[
        "evolve",
        "--config",
        &cfg,
        "--out",
        out.to_str().unwrap(),
        "--mpi",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("built without MPI") && err.contains("--features mpi"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written");
}

/// The navplus `escape` template is a second stage: it keeps the four evolved parts of a
/// `steer` tree (controllers/recipe.tree by default, `--include` another), evolves only its
/// three holes, and the run directory carries the included tree so its trees show and resume.
#[test]
fn escape_builds_on_the_evolved_parts_of_a_steer_tree() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = format!(
        r#"
name = "escape-tiny"
grammar = "{root}/grammars/navplus.cfg"
template = "escape"
subsets = [1, 2, 3, 4, 5]
maps = ["{root}/maps/fig6-a.toml", "{root}/maps/fig5-rooms.toml"]
end_on_contact = true
fitness = "success"
population = 8
generations = 2
t_sim = 10.0
seed = 4
"#
    );
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("escape.toml");
    std::fs::write(&cfg, text).unwrap();
    let flat = |s: &str| s.split_whitespace().collect::<String>();
    // The evolved parts of a steer tree, as its file prints them.
    let parts = |tree: &str| -> Vec<String> {
        let body = flat(read(Path::new(tree)).split("---\n").nth(1).unwrap());
        let speed = body["{plusMinus}(".len()..body.find(",{productNumber}").unwrap()].to_string();
        let gain_at = body.rfind("{goal}),").unwrap() + "{goal}),".len();
        let gain = body[gain_at..body.len() - 2].to_string();
        vec![speed, gain]
    };
    for (include, dir) in [
        (None, tmp.path().join("default")),
        (
            Some(format!("{root}/controllers/recipe-x4.tree")),
            tmp.path().join("other"),
        ),
    ] {
        let mut args = vec!["evolve", "--config", cfg.to_str().unwrap()];
        args.extend(["--out", dir.to_str().unwrap(), "-q"]);
        if let Some(i) = &include {
            args.extend(["--include", i]);
        }
        evolve_ok(&args);
        let source = include
            .clone()
            .unwrap_or(format!("{root}/controllers/recipe.tree"));
        assert_eq!(read(&dir.join("include.tree")), read(Path::new(&source)));
        let best = flat(&read(&dir.join("best.tree")));
        for p in parts(&source) {
            assert!(best.contains(&format!("{{{p}}}")), "{p} frozen in {best}");
        }
        assert!(best.contains("{sinceBest}({goal_dist},"), "{best}");
        let (code, out, err) = gpc(&["show", dir.join("best.tree").to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("rotate"), "{out}");
    }
}

/// The navplus `squeeze` and `sway` templates (the previous and the present best recipe's
/// stage 2) with evolved constants (subset 6), trained on BARN-style worlds: their trees carry
/// constants drawn in `[-1, 1)`, which the run's files print and read back, so a stopped run
/// resumes into the same run as one that never stopped.
#[test]
fn stage_two_templates_evolve_constants_on_barn_style_worlds() {
    for template in ["squeeze", "sway"] {
        stage_two_template_evolves_constants(template);
    }
}

fn stage_two_template_evolves_constants(template: &str) {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = format!(
        r#"
name = "{template}-tiny"
grammar = "{root}/grammars/navplus.cfg"
template = "{template}"
subsets = [1, 2, 3, 4, 5, 6]
maps = ["{root}/maps/fig6-a.toml"]
train_suites = ["gen:kind=barn,n=4,seed=1"]
maps_per_generation = 2
end_on_contact = true
fitness = "success"
population = 12
generations = 3
t_sim = 8.0
seed = 4
"#
    );
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join(format!("{template}.toml"));
    std::fs::write(&cfg, text).unwrap();
    let cfg = cfg.to_str().unwrap().to_string();
    let whole = tmp.path().join("whole");
    let split = tmp.path().join("split");
    evolve_into(&cfg, &whole, &[]);
    evolve_into(&cfg, &split, &["--generations", "1"]);
    resume_to(&split, "3");
    assert_eq!(
        read(&whole.join("best.tree")),
        read(&split.join("best.tree"))
    );
    // Every literal of the population's evolved parts is an evolved constant in [-1, 1); the
    // frozen parts from controllers/recipe.tree hold none.
    let checkpoint: serde_json::Value =
        serde_json::from_str(&read(&whole.join("checkpoint.json"))).unwrap();
    let mut constants = Vec::new();
    for ind in checkpoint["population"].as_array().unwrap() {
        let body = ind["tree"].as_str().unwrap().split("---\n").nth(1).unwrap();
        let body: String = body.split_whitespace().collect();
        assert!(body.contains("{sinceBest}({goal_dist},"), "{body}");
        let mut rest = body.as_str();
        while let Some(at) = rest.find(|c: char| c.is_ascii_digit()) {
            let start = if rest[..at].ends_with('-') {
                at - 1
            } else {
                at
            };
            let len = rest[at..]
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                .unwrap_or(rest.len() - at);
            constants.push(rest[start..at + len].parse::<f64>().unwrap());
            rest = &rest[at + len..];
        }
    }
    assert!(constants.len() >= 3, "{template}: {constants:?}");
    assert!(
        constants.iter().all(|x| (-1.0..1.0).contains(x)),
        "{constants:?}"
    );
    let (code, out, err) = gpc(&["show", whole.join("best.tree").to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("{freeHeading}"), "{out}");
}
