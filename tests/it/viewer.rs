//! The HTML viewer's files, without a browser (tests/browser.rs has that): a 30 s episode
//! page stays under 1 MB, its embedded data decodes to what the simulator saw (the scan in
//! millimetres, the trajectory, the branches), the page names no outside resource, and the
//! run and bench pages carry their sections.

use crate::common;

use common::gpc;
use gpc::inputs::{SCAN, SCAN_BEAMS};
use gpc::sim::{Map, Sim};
use serde_json::Value;
use std::path::Path;

const TREE: &str = "examples/viewer-demo.tree";
const MAP: &str = "maps/fig5-rooms.toml";

fn view_ok(args: &[&str]) {
    let (code, _, err) = gpc(args);
    assert_eq!(code, 0, "gpc {args:?}: {err}");
}

/// The page's embedded JSON.
fn data(html: &str) -> Value {
    let start = html
        .find(r#"<script type="application/json" id="gpc-data">"#)
        .unwrap();
    let start = start + html[start..].find('>').unwrap() + 1;
    let end = start + html[start..].find("</script>").unwrap();
    let text = &html[start..end];
    let v: Value = serde_json::from_str(text).unwrap();
    // The records declare their fields in the sorted order of their keys (docs/viewer.md):
    // the data reads the same as when it is written again from a `Value`, which sorts them.
    let again = serde_json::to_string(&v).unwrap().replace('<', "\\u003c");
    assert!(again == text, "the page's data is not in sorted key order");
    v
}

fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk
            .iter()
            .map(|&c| if c == b'=' { 0 } else { u32::from(val(c)) })
            .fold(0u32, |n, v| n << 6 | v);
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    out
}

/// A run of nav.cfg on its embedded default maps, with 5 s episodes.
fn evolve_nav(run: &Path, population: &str, generations: &str) {
    view_ok(&[
        "evolve",
        "grammars/nav.cfg",
        "--population",
        population,
        "--generations",
        generations,
        "--t-sim",
        "5",
        "-q",
        "--out",
        run.to_str().unwrap(),
    ]);
}

fn episode_page(dir: &Path) -> String {
    let page = dir.join("ep.html");
    view_ok(&["view", TREE, "--map", MAP, "-o", page.to_str().unwrap()]);
    std::fs::read_to_string(page).unwrap()
}

#[test]
fn a_30_s_episode_is_under_a_megabyte_and_decodes() {
    let dir = tempfile::tempdir().unwrap();
    let html = episode_page(dir.path());
    assert!(html.len() < 1_000_000, "{} bytes", html.len());
    let d = data(&html);
    assert_eq!(d["kind"], "episodes");
    let ep = &d["episodes"][0];
    let rows = ep["x"].as_array().unwrap().len();
    assert_eq!(rows, 301, "300 control steps of 0.1 s and the final state");
    for k in ["y", "theta", "wheel_l", "wheel_r", "laser_min", "goal_dist"] {
        assert_eq!(ep[k].as_array().unwrap().len(), rows, "{k}");
    }
    assert_eq!(ep["contact"].as_str().unwrap().len(), rows);
    // The scan at a few steps is what the simulator casts at that pose, in millimetres.
    let bytes = unbase64(ep["scan"].as_str().unwrap());
    assert_eq!(bytes.len(), rows * SCAN_BEAMS * 2);
    let mm = |row: usize, beam: usize| {
        let i = 2 * (row * SCAN_BEAMS + beam);
        u16::from_le_bytes([bytes[i], bytes[i + 1]])
    };
    // Exact poses from the experiment's engine (the JIT), as `gpc sim` runs it.
    let (g, tf) = gpc::files::tree_file::load_with_grammar(Path::new(TREE), None).unwrap();
    let exp = gpc::evolve::Experiment {
        maps: vec![MAP.into()],
        ..gpc::evolve::Experiment::default()
    };
    let eval = gpc::evolve::SimEvaluator::new(g, &exp, Path::new("")).unwrap();
    let trace = eval.episodes(&tf.tree, true).remove(0).trace.unwrap();
    assert_eq!(trace.len(), rows);
    let map = Map::load(Path::new(MAP)).unwrap();
    let mut sim = Sim::new(&map, &map.robot);
    let mut buf = gpc::inputs::new_buffer();
    for row in [0, 57, 150, rows - 1] {
        let r = trace[row];
        assert!((ep["x"][row].as_f64().unwrap() - r.x).abs() <= 0.5e-4);
        assert!((ep["theta"][row].as_f64().unwrap() - r.theta).abs() <= 0.5e-4);
        let pose = gpc::sim::Pose {
            x: r.x,
            y: r.y,
            theta: r.theta,
        };
        sim.sense(pose, [0.0, 0.0], None, &mut buf);
        for beam in 0..SCAN_BEAMS {
            let want = (buf[SCAN + beam] * 1000.0).round() as u16;
            assert_eq!(mm(row, beam), want, "row {row} beam {beam}");
        }
        let lmin = (0..SCAN_BEAMS).map(|b| mm(row, b)).min().unwrap();
        assert_eq!(f64::from(lmin), (r.laser_min * 1000.0).round());
    }
    // Two conditionals: the ifGrDelay (with its timer) and the ifGreater below it.
    let ctl = &d["controllers"][0];
    assert_eq!(ctl["expr"]["t"], "ifGrDelay");
    assert_eq!(ctl["expr"]["f"], true, "the template's frozen top");
    assert_eq!(ctl["expr"]["a"][4]["t"], "ifGreater");
    let (top, inner) = (
        ctl["expr"]["c"].as_u64().unwrap() as usize,
        ctl["expr"]["a"][4]["c"].as_u64().unwrap() as usize,
    );
    let b = ep["branches"].as_array().unwrap();
    assert_eq!(b[top]["kind"], "ifGrDelay");
    assert_eq!(b[inner]["kind"], "ifGreater");
    assert_eq!(b[top]["then"].as_str().unwrap().len(), rows - 1);
    // A manoeuvre of ones = 1 s holds 9 more steps after it starts.
    let start = b[top]["start"]
        .as_str()
        .unwrap()
        .find('1')
        .expect("a manoeuvre");
    assert_eq!(b[top]["hold"][start], 9);
    assert_eq!(b[top]["hold"][start + 1], 8);
    assert_eq!(
        &b[top]["then"].as_str().unwrap()[start..start + 10],
        "0000000000"
    );
    assert_eq!(
        ctl["beams"],
        serde_json::json!([[136, 544]]),
        "the three front fifths"
    );
}

#[test]
fn the_page_names_no_outside_resource() {
    let dir = tempfile::tempdir().unwrap();
    let html = episode_page(dir.path());
    // The one URL is the SVG namespace, a name rather than a resource.
    let urls: Vec<&str> = html
        .match_indices("http")
        .map(|(i, _)| &html[i..(i + 40).min(html.len())])
        .filter(|u| !u.starts_with("http://www.w3.org/2000/svg") && !u.starts_with("http-equiv"))
        .collect();
    assert!(urls.is_empty(), "{urls:?}");
    for banned in [
        "src=",
        "@import",
        "url(",
        "fetch(",
        "XMLHttpRequest",
        "import(",
        "//cdn",
    ] {
        assert!(!html.contains(banned), "the page contains `{banned}`");
    }
    assert!(
        html.contains("default-src 'none'"),
        "the CSP forbids loading anything"
    );
}

#[test]
fn run_page_has_the_fitness_curve_and_history() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    evolve_nav(&run, "10", "2");
    let page = dir.path().join("run.html");
    view_ok(&["view", run.to_str().unwrap(), "-o", page.to_str().unwrap()]);
    let d = data(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(d["kind"], "run");
    let r = &d["run"];
    assert_eq!(r["fitness"], "f3");
    assert_eq!(r["stats"]["generation"], serde_json::json!([0.0, 1.0, 2.0]));
    let h = r["history"].as_array().unwrap();
    assert_eq!(h.len(), 3);
    assert_eq!(
        r["quality"],
        serde_json::json!([]),
        "no quality.csv, no curve"
    );
    assert!(h
        .iter()
        .all(|e| e["tree"].as_str().is_some_and(|t| !t.is_empty())));
    // The run's own maps (the embedded default's two) and episode length (5 s: 51 rows).
    assert_eq!(d["episodes"].as_array().unwrap().len(), 2);
    assert_eq!(d["episodes"][0]["x"].as_array().unwrap().len(), 51);
    // A run directory is not a tree: no --map needed, and a tree without maps is an error.
    let (code, _, err) = gpc(&["view", TREE, "-o", page.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("--map"), "{err}");
}

#[test]
fn run_page_has_the_search_quality_curve() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let cfg = crate::runs::quality_config(&dir.path().join("cfg"), 1);
    crate::runs::evolve_into(&cfg, &run, &[]);
    let page = dir.path().join("run.html");
    view_ok(&["view", run.to_str().unwrap(), "-o", page.to_str().unwrap()]);
    let d = data(&std::fs::read_to_string(&page).unwrap());
    let q = d["run"]["quality"].as_array().unwrap();
    // Generations 0, 2, 4 and 5 on two suites, as quality.csv has them.
    assert_eq!(q.len(), 8, "{q:?}");
    assert_eq!(q[0]["generation"], 0);
    assert_eq!(q[0]["episodes"], 20);
    assert_eq!(q[0]["maps"], 4);
    assert_eq!(
        q[1]["suite"],
        "gen:kind=mixed;n=3;seed=700;size=6x6;obstacles=6"
    );
    assert_eq!(q[7]["generation"], 5);
    // A quality.csv that does not read is an error naming the file and line, not a page.
    std::fs::write(
        run.join("quality.csv"),
        "generation,episodes,evaluations,suite,maps,successes,rate\n0,x,1,s,1,1,1\n",
    )
    .unwrap();
    let (code, _, err) = gpc(&["view", run.to_str().unwrap(), "-o", page.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("quality.csv:2:"), "{err}");
}

#[test]
fn bench_page_puts_failures_first_and_embeds_them() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("bench.html");
    let (code, _, err) = gpc(&[
        "bench",
        TREE,
        "reactive",
        "--suite",
        "gen:kind=boxes,n=4,seed=3",
        MAP,
        "--time",
        "30",
        "--html",
        page.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let d = data(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(d["kind"], "bench");
    let suites = d["bench"]["suites"].as_array().unwrap();
    assert_eq!(suites.len(), 2);
    let mut embedded = 0;
    for s in suites {
        for c in s["contenders"].as_array().unwrap() {
            let items = c["items"].as_array().unwrap();
            let order: Vec<u8> = items
                .iter()
                .map(|i| match i["kind"].as_str().unwrap() {
                    "collision" => 0,
                    "timeout" => 1,
                    _ => 2,
                })
                .collect();
            assert!(order.windows(2).all(|w| w[0] <= w[1]), "{order:?}");
            for it in items {
                if let Some(k) = it["episode"].as_u64() {
                    embedded += 1;
                    let ep = &d["episodes"][k as usize];
                    assert_eq!(ep["map"], it["map"]);
                    assert!(ep["scan"].is_string());
                }
            }
        }
    }
    // The demo tree collides on fig5-rooms: its episode is embedded with the branches.
    let tree_rooms = &suites[1]["contenders"][0]["items"][0];
    assert_eq!(tree_rooms["kind"], "collision");
    let ep = &d["episodes"][tree_rooms["episode"].as_u64().unwrap() as usize];
    assert!(ep["branches"].is_array());
    assert!(embedded >= 2);
    assert!(
        d["notes"][1].is_null(),
        "no replay disagreed: {}",
        d["notes"]
    );
}

const STILL: &str = "# gpc tree\ngrammar = \"nav\"\n---\nzeros\n";

#[test]
fn long_episodes_thin_the_laser_and_past_an_hour_are_refused_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let still = dir.path().join("still.tree");
    std::fs::write(&still, STILL).unwrap();
    let (still, page) = (
        still.to_str().unwrap(),
        dir.path().join("vs.html").display().to_string(),
    );
    let view = |time: &str| {
        let args = [
            "view",
            still,
            "-g",
            "grammars/nav.cfg",
            "--map",
            "maps/fig5-random.toml",
            "--time",
            time,
            "-o",
            &page,
        ];
        gpc(&args)
    };
    // 1,000 s: 10,001 rows, the scan of every second one (a page embeds 6,000 scans).
    let (code, _, err) = view("1000");
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&page).unwrap();
    let ep = &data(&html)["episodes"][0];
    assert_eq!(ep["x"].as_array().unwrap().len(), 10_001);
    assert_eq!(ep["scan_stride"], 2);
    let scans = unbase64(ep["scan"].as_str().unwrap()).len() / (2 * SCAN_BEAMS);
    assert_eq!(scans, 5_001);
    assert!(html.len() < 12_000_000, "{} bytes", html.len());
    std::fs::remove_file(&page).unwrap();
    // Past an hour, nothing is simulated or written.
    for time in ["3600.1", "100000"] {
        let (code, _, err) = view(time);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("a viewer page plays at most 36000 steps an episode (3600 s)")
                && err.contains("give a shorter --time"),
            "{err}"
        );
        assert!(!Path::new(&page).exists());
    }
    // Many maps of an hour pass the page's cells: the message says what fits.
    let mut args = vec!["view", still, "-g", "grammars/nav.cfg", "--time", "3600"];
    args.extend(["-o", &page, "--map"]);
    let maps: Vec<String> = (0..11).map(|_| "maps/fig5-random.toml".into()).collect();
    args.extend(maps.iter().map(String::as_str));
    let (code, _, err) = gpc(&args);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("a viewer page holds at most 2500000") && err.contains("at most 3246.6 s"),
        "{err}"
    );
}

#[test]
fn a_run_with_long_episodes_and_a_bench_page_are_checked_before_they_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    evolve_nav(&run, "4", "0");
    let cfg = run.join("config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    let long = text.replace("t_sim = 5.0", "t_sim = 10000.0");
    assert_ne!(long, text, "{text}");
    std::fs::write(&cfg, long).unwrap();
    let page = dir.path().join("run.html").display().to_string();
    let (code, _, err) = gpc(&["view", run.to_str().unwrap(), "-o", &page]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("view the run with --time T"), "{err}");
    view_ok(&["view", run.to_str().unwrap(), "--time", "20", "-o", &page]);
    let d = data(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(d["episodes"][0]["x"].as_array().unwrap().len(), 201);
    // A bench page: the episode length and the page's folder, before any episode runs.
    let bench = |time: &str, html: &str| {
        gpc(&[
            "bench", "reactive", "--suite", "gen:n=2", "--time", time, "--html", html,
        ])
    };
    let (code, _, err) = bench("10000", &page);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("at most 36000 steps"), "{err}");
    let missing = dir.path().join("missing/b.html");
    let (code, out, err) = bench("30", missing.to_str().unwrap());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!(
            "{}: the folder {} does not exist",
            missing.display(),
            dir.path().join("missing").display()
        )),
        "{err}"
    );
    assert!(out.is_empty(), "the bench ran: {out}");
}
