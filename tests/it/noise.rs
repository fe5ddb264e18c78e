//! Noise through the binary: `gpc bench --noise` off is the exact bench, on is the same for
//! any thread count and changes outcomes; bad noise files and experiment keys are located;
//! evolution under noise is the same on one thread and two, and resumes exactly.

use crate::common::gpc;
use crate::runs::{
    assert_same_run, evolve_into, on_one_and_two_threads, read, resume_to, stats_without_wall,
    tiny_config,
};
use serde_json::Value;

fn bench_json(extra: &[&str]) -> Value {
    let mut args = vec![
        "bench",
        "controllers/recipe.tree",
        "--suite",
        "gen:kind=boxes,n=6,seed=77",
        "--time",
        "40",
        "--json",
    ];
    args.extend_from_slice(extra);
    let (code, out, err) = gpc(&args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn no_noise_is_the_exact_bench_and_noise_is_the_same_on_any_thread_count() {
    let exact = bench_json(&[]);
    assert_eq!(bench_json(&["--noise", "none"]), exact);
    let one = bench_json(&["--noise", "real", "--noise-seeds", "3", "--threads", "1"]);
    let two = bench_json(&["--noise", "real", "--noise-seeds", "3", "--threads", "2"]);
    assert_eq!(one, two);
    let suite = &one["suites"][0];
    assert_eq!(suite["maps"], 18, "6 maps × 3 noise seeds");
    assert_eq!(suite["noise"]["latency_steps"], 1);
    assert!(exact["suites"][0].get("noise").is_none());
    let maps = suite["controllers"][0]["maps"].as_array().unwrap();
    assert!(maps[0]["map"].as_str().unwrap().ends_with("~1"));
    assert!(maps[2]["map"].as_str().unwrap().ends_with("~3"));
    // The copies of a map draw different noise: their paths differ.
    let path = |i: usize| maps[i]["path_length"].as_f64().unwrap();
    assert!(path(0) != path(1) || path(1) != path(2), "{maps:?}");
}

#[test]
fn a_noisy_bench_page_replays_the_episodes_the_bench_scored() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("b.html");
    let (code, _, err) = gpc(&[
        "bench",
        "controllers/recipe.tree",
        "--suite",
        "gen:kind=boxes,n=4,seed=77",
        "--time",
        "40",
        "--noise",
        "real",
        "--noise-seeds",
        "2",
        "--html",
        page.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("under noise real"));
    assert!(
        !html.contains("WARNING: the replay"),
        "the viewer cast all beams, the bench only the read ones: same noise per beam"
    );
}

#[test]
fn sim_and_view_show_noisy_episodes_of_their_seed() {
    let sim = |extra: &[&str]| {
        let mut args = vec![
            "sim",
            "controllers/recipe.tree",
            "--map",
            "maps/barn/barn_10.json",
            "--time",
            "60",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = gpc(&args);
        assert_eq!(code, 0, "{err}");
        out
    };
    let exact = sim(&[]);
    let noisy = sim(&["--noise", "real"]);
    assert_ne!(exact, noisy);
    assert_eq!(noisy, sim(&["--noise", "real"]));
    assert_ne!(noisy, sim(&["--noise", "real", "--noise-seed", "9"]));
    assert_eq!(exact, sim(&["--noise", "none"]));
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("v.html");
    let (code, out, err) = gpc(&[
        "view",
        "controllers/recipe.tree",
        "--map",
        "maps/barn/barn_10.json",
        "--noise",
        "real",
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("WARNING"), "{out}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("\"cmd_l\""),
        "the page has no commanded wheels"
    );
}

/// Under noise a trace has the commanded wheels beside the executed ones (one step of latency
/// and wheel noise apart); the exact simulator's trace has no such columns.
#[test]
fn a_noisy_trace_shows_commanded_and_executed_wheels() {
    let dir = tempfile::tempdir().unwrap();
    let trace = |extra: &[&str]| {
        let path = dir.path().join("t.csv");
        let p = path.to_str().unwrap();
        let mut args = vec![
            "sim",
            "controllers/recipe.tree",
            "--map",
            "maps/fig5-random.toml",
        ];
        args.extend_from_slice(&["--time", "10", "--trace", p]);
        args.extend_from_slice(extra);
        let (code, _, err) = gpc(&args);
        assert_eq!(code, 0, "{err}");
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        (head, rows)
    };
    let (head, _) = trace(&[]);
    assert_eq!(
        head.join(","),
        "t,x,y,theta,wheel_l,wheel_r,laser_min,goal_dist,contact"
    );
    let (head, rows) = trace(&["--noise", "real"]);
    assert_eq!(&head[9..], ["cmd_l", "cmd_r"]);
    // `real` has one step of latency: the first step executes nothing, the second about what
    // the first commanded (within the wheel noise).
    assert_eq!((rows[0][4], rows[0][5]), (0.0, 0.0));
    assert!(rows[0][9] != 0.0 || rows[0][10] != 0.0, "{:?}", rows[0]);
    let off = |k: usize| (rows[k][4] - rows[k - 1][9]).abs() / rows[k - 1][9].abs().max(0.1);
    assert!(
        off(1) < 0.5,
        "executed {:?} after commanded {:?}",
        rows[1],
        rows[0]
    );
    assert!(rows.iter().any(|r| r[4] != r[9]));
}

#[test]
fn a_noise_file_is_read_and_its_errors_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("noise.toml");
    std::fs::write(&good, "latency_steps = 2\n[laser]\nsigma = 0.03\n").unwrap();
    let n = bench_json(&["--noise", good.to_str().unwrap(), "--noise-seeds", "1"]);
    assert_eq!(n["suites"][0]["noise"]["laser"]["sigma"], 0.03);
    assert_eq!(n["suites"][0]["noise"]["latency_steps"], 2);

    let bench_with = |noise: &str| {
        gpc(&[
            "bench",
            "reactive",
            "--suite",
            "barn-test",
            "--noise",
            noise,
        ])
    };
    // Each bad file is refused with exit 2 at the line of the key it names.
    let bad = dir.path().join("bad.toml");
    for (text, at, key) in [
        (
            "[laser]\nsigma = 0.01\ndropout = 1.5\n",
            "bad.toml:3:1",
            "laser.dropout",
        ),
        ("[laser]\nsgima = 0.01\n", "bad.toml:2:1", "sgima"),
        (
            "[motion]\nslip = 0.1\nperiod_jitter = 0.7\n",
            "bad.toml:3:1",
            "motion.period_jitter",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let (code, _, err) = bench_with(bad.to_str().unwrap());
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(at) && err.contains(key), "{err}");
    }

    let (code, _, err) = bench_with("loud");
    assert_eq!(code, 2);
    assert!(err.contains("none, mild, real"), "{err}");
}

#[test]
fn slip_and_period_jitter_change_episodes_the_same_on_any_thread_count() {
    // The shipped example: `real` with slip and jitter.
    let f = "examples/noise/rough.toml";
    let one = bench_json(&["--noise", f, "--noise-seeds", "2", "--threads", "1"]);
    let two = bench_json(&["--noise", f, "--noise-seeds", "2", "--threads", "2"]);
    assert_eq!(one, two);
    assert_eq!(one["suites"][0]["noise"]["motion"]["slip_loss"], 0.5);
    assert_eq!(one["suites"][0]["noise"]["motion"]["period_jitter"], 0.2);
    // Against the same maps under `real` alone, the paths differ.
    let real = bench_json(&["--noise", "real", "--noise-seeds", "2"]);
    assert_ne!(paths(&one), paths(&real));
}

/// The path lengths of the first controller's episodes, map by map.
fn paths(v: &Value) -> Vec<f64> {
    let maps = v["suites"][0]["controllers"][0]["maps"].as_array().unwrap();
    maps.iter()
        .map(|m| m["path_length"].as_f64().unwrap())
        .collect()
}

#[test]
fn evolution_under_noise_is_deterministic_and_resumes_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny_config(dir.path());
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, format!("noise = \"real\"\n{text}")).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    on_one_and_two_threads(&cfg, &a, &b);
    assert_same_run(&a, &b);
    let c = dir.path().join("c");
    evolve_into(&cfg, &c, &["--generations", "3"]);
    resume_to(&c, "6");
    assert_same_run(&a, &c);
    // The same run in the exact world is another run.
    let exact_cfg = dir.path().join("exact.toml");
    std::fs::write(&exact_cfg, text).unwrap();
    let d = dir.path().join("d");
    evolve_into(exact_cfg.to_str().unwrap(), &d, &[]);
    let stats = |p: &std::path::Path| std::fs::read_to_string(p.join("stats.csv")).unwrap();
    assert_ne!(stats(&a).lines().nth(3), stats(&d).lines().nth(3));
}

#[test]
fn an_unknown_noise_preset_in_an_experiment_names_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny_config(dir.path());
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, format!("noise = \"loud\"\n{text}")).unwrap();
    let (code, _, err) = gpc(&["evolve", "--config", &cfg, "--dry-run"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("noise") && err.contains("tiny.toml:1:"),
        "{err}"
    );
}

#[test]
fn noise_levels_are_deterministic_resume_exactly_and_level_zero_is_the_exact_world() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny_config(dir.path());
    let text = std::fs::read_to_string(&cfg).unwrap();
    let with = |name: &str, head: &str| {
        let p = dir.path().join(format!("{name}.toml"));
        std::fs::write(&p, format!("{head}\n{text}")).unwrap();
        p.display().to_string()
    };
    let ranged = with("ranged", "noise = \"real\"\nnoise_level = [0.0, 1.0]");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    on_one_and_two_threads(&ranged, &a, &b);
    assert_same_run(&a, &b);
    let c = dir.path().join("c");
    evolve_into(&ranged, &c, &["--generations", "3"]);
    resume_to(&c, "6");
    assert_same_run(&a, &c);
    assert!(read(&a.join("config.toml")).contains("noise_level = [\n    0.0,\n    1.0,\n]"));
    // Other runs than the model's own level and than the exact world.
    let full = dir.path().join("full");
    evolve_into(&with("full", "noise = \"real\""), &full, &[]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&full));
    let exact = dir.path().join("exact");
    evolve_into(&with("exact", ""), &exact, &[]);
    assert_ne!(stats_without_wall(&a), stats_without_wall(&exact));
    // Level 0 leaves nothing: every episode is the exact one, bit for bit.
    let zero = dir.path().join("zero");
    evolve_into(
        &with("zero", "noise = \"real\"\nnoise_level = [0.0, 0.0]"),
        &zero,
        &[],
    );
    assert_eq!(stats_without_wall(&zero), stats_without_wall(&exact));
    assert_eq!(
        read(&zero.join("best.tree")),
        read(&exact.join("best.tree"))
    );
}

#[test]
fn a_noise_level_needs_noise_and_an_ordered_range() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny_config(dir.path());
    let text = std::fs::read_to_string(&cfg).unwrap();
    for (head, want) in [
        ("noise_level = [0.0, 1.0]", "it needs a `noise`"),
        (
            "noise = \"real\"\nnoise_level = [0.8, 0.2]",
            "0 ≤ lo ≤ hi ≤ 2, not [0.8, 0.2]",
        ),
        ("noise = \"real\"\nnoise_level = [0.0, 3.0]", "not [0, 3]"),
    ] {
        std::fs::write(&cfg, format!("{head}\n{text}")).unwrap();
        let (code, _, err) = gpc(&["evolve", "--config", &cfg, "--dry-run"]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("noise_level") && err.contains(want),
            "{head}: {err}"
        );
    }
}
