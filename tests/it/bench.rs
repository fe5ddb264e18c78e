//! `gpc bench` through the binary: outcomes and the BARN score checked by hand on small maps,
//! the same numbers for any thread count, a compiled controller benched through its pipe
//! agreeing with its tree, and a tiny evolution benched end to end.

use crate::common;

use common::gpc;
use std::path::Path;

/// A 4 × 2 m corridor: start (0.5, 1) facing +x, goal (3.5, 1); `wall` puts a box of that
/// height across it from the floor (2.0: closed; less: a gap above it).
fn corridor(dir: &Path, name: &str, wall: Option<f64>) -> String {
    let mut text = format!(
        "name = \"{name}\"\n[world]\nsize = [4.0, 2.0]\nwalls = true\n[robot]\nstart = [0.5, 1.0, 0.0]\n\
         [goal]\nat = [3.5, 1.0]\nradius = 0.25\n"
    );
    if let Some(h) = wall {
        text.push_str(&format!(
            "[[box]]\ncenter = [2.0, {}]\nsize = [0.2, {h}]\n",
            h / 2.0
        ));
    }
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn tree(dir: &Path, name: &str, expr: &str) -> String {
    let p = dir.join(format!("{name}.tree"));
    std::fs::write(&p, format!("# gpc tree\ngrammar = \"nav\"\n---\n{expr}\n")).unwrap();
    p.display().to_string()
}

fn bench_json(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["bench"];
    all.extend_from_slice(args);
    all.push("--json");
    let (code, out, err) = gpc(&all);
    assert_eq!(code, 0, "gpc {all:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

#[test]
fn success_collision_timeout_and_the_barn_score_by_hand() {
    let tmp = tempfile::tempdir().unwrap();
    corridor(tmp.path(), "open", None);
    corridor(tmp.path(), "walled", Some(2.0));
    corridor(tmp.path(), "gap", Some(1.2));
    let list = tmp.path().join("maps.txt");
    std::fs::write(&list, "open.toml\nwalled.toml\ngap.toml\n").unwrap();
    // Straight ahead at 1 rad/s: 0.043 m/s, 2.75 m to the goal region in 64 s.
    let slow = tree(tmp.path(), "slow", "ones");
    let still = tree(tmp.path(), "still", "zeros");
    let v = bench_json(&[
        &slow,
        &still,
        "--suite",
        list.to_str().unwrap(),
        "--time",
        "100",
    ]);
    let c = &v["suites"][0]["controllers"];
    let ep = |k: usize, m: usize| &c[k]["maps"][m];
    // slow: reaches the open corridor's goal, hits the wall in the other.
    assert_eq!(ep(0, 0)["outcome"], "success");
    let t = ep(0, 0)["time"].as_f64().unwrap();
    assert!((t - 64.0).abs() <= 0.1, "{t}");
    assert_eq!(ep(0, 1)["outcome"], "collision");
    // The wall's face is at x = 1.9, the body touches at 1.8: after (1.8 − 0.5) / 0.043 s.
    let hit = ep(0, 1)["time"].as_f64().unwrap();
    assert!((hit - 1.3 / 0.043).abs() <= 0.2, "{hit}");
    assert_eq!(ep(0, 2)["outcome"], "collision");
    // still: never arrives, never touches.
    for m in 0..3 {
        assert_eq!(ep(1, m)["outcome"], "timeout");
    }
    // BARN score: the straight path is 2.75 m at the top speed 0.043 × 6.98 m/s, so
    // OT = 9.16 s; 64 s is beyond 2·OT and within 8·OT: OT / AT. A collision scores 0.
    let ot = ep(0, 0)["optimal_time"].as_f64().unwrap();
    let vmax = 0.043 * 400f64.to_radians();
    assert!((ot - 2.75 / vmax).abs() < 0.02, "{ot}");
    let score = ep(0, 0)["barn_score"].as_f64().unwrap();
    assert!((score - ot / t).abs() < 1e-12, "{score}");
    // A collision where a path exists scores 0; where none exists there is no score.
    assert!(ep(0, 2)["optimal_time"].as_f64().unwrap() > ot);
    assert_eq!(ep(0, 2)["barn_score"], 0.0);
    assert!(ep(0, 1)["optimal_time"].is_null());
    assert!(ep(0, 1)["barn_score"].is_null());
    // Rates: one success in three, with Wilson's interval (hand-computed: 0.0615, 0.7923).
    let s = &c[0]["success"];
    assert_eq!(s["count"], 1);
    let ci = s["ci95"].as_array().unwrap();
    assert!((ci[0].as_f64().unwrap() - 0.0615).abs() < 1e-3, "{ci:?}");
    assert!((ci[1].as_f64().unwrap() - 0.7923).abs() < 1e-3, "{ci:?}");
    assert_eq!(c[1]["timeout"]["count"], 3);
}

#[test]
fn the_score_clips_at_2_and_8_times_the_optimal_time() {
    let tmp = tempfile::tempdir().unwrap();
    let open = corridor(tmp.path(), "open", None);
    // Full speed: 2.75 m in 9.2 s, faster than 2·OT: the score is capped at 1/2.
    let fast = tree(tmp.path(), "fast", "double(double(plusShort(ones, ones)))");
    // 0.5 rad/s: 128 s, beyond 8·OT (73 s): the score floors at 1/8.
    let crawl = tree(tmp.path(), "crawl", "ratioNumber(ones, double(ones))");
    let v = bench_json(&[&fast, &crawl, "--suite", &open, "--time", "200"]);
    let c = &v["suites"][0]["controllers"];
    assert_eq!(c[0]["maps"][0]["outcome"], "success");
    assert_eq!(c[0]["maps"][0]["barn_score"], 0.5);
    assert_eq!(c[1]["maps"][0]["outcome"], "success");
    assert_eq!(c[1]["maps"][0]["barn_score"], 0.125);
}

#[test]
fn same_numbers_for_any_thread_count() {
    let a = bench_json(&[
        "reactive",
        "dwa",
        "--suite",
        "gen:n=12,seed=5000",
        "--threads",
        "1",
    ]);
    let b = bench_json(&[
        "reactive",
        "dwa",
        "--suite",
        "gen:n=12,seed=5000",
        "--threads",
        "2",
    ]);
    assert_eq!(a, b);
}

#[test]
fn a_compiled_controller_benches_like_its_tree() {
    let tmp = tempfile::tempdir().unwrap();
    // A reactive tree: cruise, turn away from the nearer side, spin when blocked.
    let t = tree(
        tmp.path(),
        "avoid",
        "ifGreater(min(centralThird(scan)), double(danger), plusShort(double(ones), \
         mergeVectors(ratioNumber(min(scan_left_front), laser_range), \
         ratioNumber(min(scan_right_front), laser_range))), mergeVectors(ones, minusShort(zeros, ones)))",
    );
    let exe = tmp.path().join("avoid");
    let (code, _, err) = gpc(&["compile", &t, "-o", exe.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let suite = "gen:kind=boxes,n=6,seed=5100";
    let v = bench_json(&[&t, exe.to_str().unwrap(), "--suite", suite, "--time", "30"]);
    let c = &v["suites"][0]["controllers"];
    let (tree_maps, exe_maps) = (&c[0]["maps"], &c[1]["maps"]);
    assert_eq!(tree_maps.as_array().unwrap().len(), 6);
    for (a, b) in tree_maps
        .as_array()
        .unwrap()
        .iter()
        .zip(exe_maps.as_array().unwrap())
    {
        for key in [
            "outcome",
            "time",
            "path_length",
            "min_clearance",
            "final_distance",
        ] {
            assert_eq!(a[key], b[key], "{key} on {}", a["map"]);
        }
    }
}

#[test]
fn a_tiny_evolution_then_bench() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let (code, _, err) = gpc(&[
        "evolve",
        "grammars/nav.cfg",
        "--out",
        run.to_str().unwrap(),
        "--generations",
        "2",
        "--population",
        "8",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let sheet = tmp.path().join("sheet.png");
    let (code, out, err) = gpc(&[
        "bench",
        run.to_str().unwrap(),
        "reactive",
        "--suite",
        "gen:n=4,seed=5200",
        "--per-map",
        "--png",
        sheet.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("success [95% CI]") && out.contains("gen-"),
        "{out}"
    );
    assert_eq!(out.matches("reactive").count(), 1 + 4, "{out}");
    assert!(std::fs::read(&sheet).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn bad_suites_and_controllers_are_clear_errors() {
    let (code, _, err) = gpc(&["bench", "reactive", "--suite", "gen:kind=blobs"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown map kind `blobs`"), "{err}");
    let (code, _, err) = gpc(&["bench", "no-such.tree", "--suite", "barn-test"]);
    assert_eq!(code, 2);
    assert!(err.contains("not a tree, run directory"), "{err}");
    let (code, _, err) = gpc(&["bench", "dwa", "--suite", "nowhere"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("not a map, folder, list or named suite"),
        "{err}"
    );
}

#[test]
fn barn_style_worlds_from_map_gen_and_as_a_suite() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("b.toml");
    let f = file.to_str().unwrap();
    let (code, out, err) = gpc(&["map", "gen", "--kind", "barn", "--seed", "7", "-o", f]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("obstacles"), "{out}");
    // The file and the suite's first world are the same map: the same episode, bit for bit.
    let one = bench_json(&["dwa", "--suite", f]);
    let suite = bench_json(&["dwa", "--suite", "gen:seed=7,kind=barn,n=2"]);
    assert_eq!(suite["suites"][0]["suite"], "gen:kind=barn,n=2,seed=7");
    let maps = &suite["suites"][0]["controllers"][0]["maps"];
    assert_eq!(maps[0]["map"], "gen-barn-7");
    assert_eq!(maps[1]["map"], "gen-barn-8");
    let solo = &one["suites"][0]["controllers"][0]["maps"][0];
    for key in [
        "outcome",
        "time",
        "path_length",
        "min_clearance",
        "optimal_time",
    ] {
        assert_eq!(solo[key], maps[0][key], "{key}");
    }
    // BARN's layout: 1 m goal radius 10 m ahead, so the optimal time is over 30 s.
    assert!(maps[0]["optimal_time"].as_f64().unwrap() > 30.0);
    for (args, msg) in [
        (
            vec![
                "map",
                "gen",
                "--kind",
                "barn",
                "--seed",
                "1",
                "--obstacles",
                "5",
                "-o",
                f,
            ],
            "--obstacles does not apply to --kind barn",
        ),
        (
            vec!["bench", "dwa", "--suite", "gen:kind=barn,size=8x8"],
            "`size` does not apply to kind=barn",
        ),
    ] {
        let (code, _, err) = gpc(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(err.contains(msg), "{err}");
    }
}

#[test]
fn deceptive_worlds_from_map_gen_and_as_suites_with_their_episode_length() {
    let tmp = tempfile::tempdir().unwrap();
    for kind in ["maze", "trap", "office"] {
        let file = tmp.path().join(format!("{kind}.toml"));
        let f = file.to_str().unwrap();
        let args = [
            "map", "gen", "--kind", kind, "--seed", "3", "--size", "8,8", "-o", f,
        ];
        let (code, out, err) = gpc(&args);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("walls)"), "{out}");
        // The file is the suite's first map: the same episode, bit for bit, and both run for
        // the deceptive kinds' 300 s unless --time says otherwise.
        let spec = format!("gen:kind={kind},n=2,seed=3,size=8x8");
        let both = bench_json(&["reactive", "--suite", f, &spec]);
        let [solo, suite] = [&both["suites"][0], &both["suites"][1]];
        assert_eq!(solo["time_limit"], 100.0, "a map file gets BARN's length");
        assert_eq!(suite["time_limit"], 300.0);
        assert_eq!(suite["suite"], spec.as_str());
        let timed = bench_json(&["reactive", "--suite", f, "--time", "300"]);
        let (a, b) = (
            &timed["suites"][0]["controllers"][0]["maps"][0],
            &suite["controllers"][0]["maps"][0],
        );
        assert_eq!(b["map"], format!("gen-{kind}-3"));
        for key in ["outcome", "time", "path_length", "min_clearance"] {
            assert_eq!(a[key], b[key], "{kind} {key}");
        }
        let (code, _, err) = gpc(&["bench", "dwa", "--suite", &format!("{spec},obstacles=4")]);
        assert_eq!(code, 2);
        assert!(
            err.contains(&format!("`obstacles` does not apply to kind={kind}")),
            "{err}"
        );
    }
    let (code, _, err) = gpc(&[
        "map",
        "gen",
        "--kind",
        "maze",
        "--seed",
        "1",
        "--obstacles",
        "3",
        "-o",
        "x.toml",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--obstacles does not apply to --kind maze"),
        "{err}"
    );
    assert!(!Path::new("x.toml").exists());
}
