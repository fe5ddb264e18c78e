//! The HTML viewer in a real browser: headless Chromium loads pages made by `gpc view` and
//! `gpc bench --html` from disk. The page's own self-test (`#selftest`) moves the slider and
//! writes a JSON report into `<pre id=result>`, read back with `--dump-dom`: no script errors,
//! the slider moves the drawn robot, every beam is drawn. A screenshot at the last step
//! (`#step=last`) must show the robot (the page's only pure magenta) where the episode's final
//! pose, as `gpc sim` computes it with the JIT, maps to on the screen.
//!
//! It needs Chromium (the Debian package `chromium`, or `$CHROMIUM`): `.ci/run` installs it
//! if missing before the README's test command. Without Chromium it fails, naming what is
//! missing.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
mod common;

#[path = "common/runs.rs"]
mod runs;

const GPC: &str = env!("CARGO_BIN_EXE_gpc");
const WINDOW: &str = "1280,900";

fn chromium() -> PathBuf {
    let candidates = [
        std::env::var("CHROMIUM").unwrap_or_default(),
        "/usr/bin/chromium".into(),
        "/usr/bin/chromium-browser".into(),
    ];
    candidates
        .iter()
        .filter(|c| !c.is_empty())
        .map(PathBuf::from)
        .find(|p| p.is_file())
        .expect(
            "Chromium not found (tried $CHROMIUM, /usr/bin/chromium, /usr/bin/chromium-browser): \
             install the Debian package `chromium`, as .ci/run does",
        )
}

/// Runs headless Chromium on `url` with `args` (a fresh profile each time); its stdout.
fn browse(profile: &Path, url: &str, args: &[&str]) -> String {
    let out = Command::new("timeout")
        .arg("120")
        .arg(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--window-size={WINDOW}"))
        .args(args)
        .arg(url)
        .output()
        .expect("running chromium");
    assert!(
        out.status.success(),
        "chromium failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn gpc(args: &[&str]) -> String {
    let out = Command::new(GPC).args(args).output().expect("running gpc");
    assert!(
        out.status.success(),
        "gpc {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn url(page: &Path, hash: &str) -> String {
    format!("file://{}#{hash}", page.canonicalize().unwrap().display())
}

/// The self-test's report from the dumped DOM.
fn selftest(profile: &Path, page: &Path) -> Value {
    let dom = browse(profile, &url(page, "selftest"), &["--dump-dom"]);
    let start = dom
        .find(r#"<pre id="result">"#)
        .unwrap_or_else(|| panic!("no self-test result in the DOM (did a script fail?)"))
        + r#"<pre id="result">"#.len();
    let end = start + dom[start..].find("</pre>").expect("end of the result");
    let text = dom[start..end]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert_eq!(v["errors"], serde_json::json!([]), "script errors: {v}");
    v
}

/// The centroid of the pure magenta pixels inside `rect` (left, top, width, height) of a PNG.
fn magenta_centroid(png: &Path, rect: [f64; 4]) -> Option<[f64; 2]> {
    let pm = tiny_skia::Pixmap::load_png(png).expect("a PNG screenshot");
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    let x0 = rect[0].max(0.0) as u32;
    let y0 = rect[1].max(0.0) as u32;
    let x1 = ((rect[0] + rect[2]) as u32).min(pm.width());
    let y1 = ((rect[1] + rect[3]) as u32).min(pm.height());
    for y in y0..y1 {
        for x in x0..x1 {
            let p = pm.pixel(x, y).unwrap();
            if p.red() > 215 && p.green() < 60 && p.blue() > 215 {
                sx += x as f64 + 0.5;
                sy += y as f64 + 0.5;
                n += 1.0;
            }
        }
    }
    (n > 10.0).then(|| [sx / n, sy / n])
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn episode_page_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("episode.html");
    let (tree, map) = ("examples/viewer-demo.tree", "maps/fig5-rooms.toml");
    gpc(&["view", tree, "--map", map, "-o", page.to_str().unwrap()]);
    let sim: Value = serde_json::from_str(&gpc(&["sim", tree, "--map", map, "--json"])).unwrap();
    let pose = &sim[0]["episode"]["final_pose"];
    let (fx, fy) = (num(&pose["x"]), num(&pose["y"]));

    let r = selftest(&dir.path().join("p1"), &page);
    assert_eq!(r["steps"], 301, "{r}");
    assert!(
        num(&r["moved"]) > 20.0,
        "the slider did not move the robot: {r}"
    );
    assert_eq!(num(&r["beams_read"]) + num(&r["beams_other"]), 680.0, "{r}");
    assert_eq!(r["beams_read"], 3 * 136, "the three front fifths: {r}");
    assert_eq!(r["plots"], 3, "{r}");
    assert!(num(&r["taken"]) >= 2.0, "no branch highlighted: {r}");

    // Where the final pose lies on the screen, by the map's own transform (metres, y up, to
    // SVG units (x, -y), to pixels).
    let m: Vec<f64> = r["ctm"].as_array().unwrap().iter().map(num).collect();
    let want = [m[0] * fx - m[2] * fy + m[4], m[1] * fx - m[3] * fy + m[5]];
    let shot = dir.path().join("last.png");
    let arg = format!("--screenshot={}", shot.display());
    browse(&dir.path().join("p2"), &url(&page, "step=last"), &[&arg]);
    let rect: Vec<f64> = r["map_rect"].as_array().unwrap().iter().map(num).collect();
    let got = magenta_centroid(&shot, [rect[0], rect[1], rect[2], rect[3]])
        .unwrap_or_else(|| panic!("no robot (magenta) in the screenshot {}", shot.display()));
    let off = (got[0] - want[0]).hypot(got[1] - want[1]);
    assert!(
        off < 3.0,
        "the robot is drawn at {got:?}, the final pose ({fx}, {fy}) is at {want:?} px ({off:.1} px away)"
    );
    // And the page's own idea of it agrees.
    let page_px: Vec<f64> = r["last_px"].as_array().unwrap().iter().map(num).collect();
    assert!(
        (page_px[0] - want[0]).hypot(page_px[1] - want[1]) < 1.0,
        "{r}"
    );
}

#[test]
fn run_and_bench_pages_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let run_s = run.to_str().unwrap();
    gpc(&[
        "evolve",
        "grammars/nav.cfg",
        "--population",
        "12",
        "--generations",
        "3",
        "--t-sim",
        "8",
        "--quiet",
        "--out",
        run_s,
    ]);
    let page = dir.path().join("run.html");
    gpc(&["view", run_s, "-o", page.to_str().unwrap()]);
    let r = selftest(&dir.path().join("p1"), &page);
    assert_eq!(r["kind"], "run", "{r}");
    assert_eq!(r["history_rows"], 4, "generations 0..=3: {r}");
    assert!(num(&r["episodes"]) >= 1.0, "{r}");
    assert_eq!(r["quality_lines"], 0, "no quality.csv: {r}");

    // A run with a search-quality curve: one line per validation suite and one pooled.
    let qrun = dir.path().join("qrun");
    runs::evolve_into(
        &runs::quality_config(&dir.path().join("cfg"), 1),
        &qrun,
        &[],
    );
    let qpage = dir.path().join("qrun.html");
    gpc(&[
        "view",
        qrun.to_str().unwrap(),
        "-o",
        qpage.to_str().unwrap(),
    ]);
    let r = selftest(&dir.path().join("p3"), &qpage);
    assert_eq!(r["quality_lines"], 3, "{r}");

    let bench = dir.path().join("bench.html");
    gpc(&[
        "bench",
        "examples/viewer-demo.tree",
        "reactive",
        "--suite",
        "gen:kind=boxes,n=3,seed=5",
        "--time",
        "20",
        "--html",
        bench.to_str().unwrap(),
    ]);
    let r = selftest(&dir.path().join("p2"), &bench);
    assert_eq!(r["kind"], "bench", "{r}");
    assert_eq!(r["thumbs"], 6, "two contenders on three maps: {r}");
    assert!(num(&r["moved"]) > 0.0, "{r}");
}
