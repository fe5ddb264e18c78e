//! Shipped maps: they load, are solvable (grid BFS and the reactive controller), their fast laser
//! cast equals the reference cast, and pictures of the reactive controller are written.

use gpc::baseline::ReactiveController;
use gpc::inputs::SCAN_BEAMS;
use gpc::render::{write_png, write_svg, Panel};
use gpc::sim::mapgen::{bfs_path, generate, MapKind};
use gpc::sim::{run_episode, EpisodeConfig, Geometry, Laser, Map};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::path::PathBuf;

fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps")
}

fn shipped() -> Vec<Map> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(maps_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v.iter()
        .map(|p| Map::load(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

const NAMES: [&str; 11] = [
    "fig4-random",
    "fig4-rooms",
    "fig5-random",
    "fig5-rooms",
    "fig6-a",
    "fig6-b",
    "fig26-ahead",
    "fig26-left",
    "fig26-right",
    "fig26-behind",
    "testing",
];

#[test]
fn all_shipped_maps_exist_and_are_solvable() {
    let maps = shipped();
    for n in NAMES {
        let m = maps
            .iter()
            .find(|m| m.name == n)
            .unwrap_or_else(|| panic!("missing {n}"));
        assert!(bfs_path(m, 0.05).is_some(), "{n} not solvable");
        let s = m.size();
        assert!(
            s[0] >= 5.0 && s[0] <= 8.0 && s[1] >= 5.0 && s[1] <= 8.0,
            "{n} size {s:?}"
        );
    }
}

#[test]
fn reactive_reaches_every_goal_and_pictures() {
    // The pictures go to a folder of their own, removed after the test.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let cfg = EpisodeConfig {
        time_limit: 120.0,
        trace: true,
        ..Default::default()
    };
    for m in shipped() {
        let mut c = ReactiveController::new(&m.robot);
        let ep = run_episode(&m, &m.robot, &mut c, &cfg);
        let trace = ep.trace.as_deref().unwrap();
        let title = format!("{} (reactive controller)", m.name);
        let panel = Panel {
            map: &m,
            trace: Some(trace),
            title: &title,
        };
        write_png(&dir.join(format!("{}.png", m.name)), &[panel]).unwrap();
        write_svg(&dir.join(format!("{}.svg", m.name)), &[panel]).unwrap();
        let png = std::fs::metadata(dir.join(format!("{}.png", m.name))).unwrap();
        assert!(png.len() > 1000, "{}: a {} byte picture", m.name, png.len());
        assert!(
            ep.reached,
            "{}: not reached, final distance {:.2}",
            m.name, ep.final_distance
        );
        assert!(
            ep.min_clearance >= -1e-9,
            "{}: penetration {}",
            m.name,
            ep.min_clearance
        );
    }
}

fn random_pose(m: &Map, g: &Geometry, rng: &mut ChaCha8Rng) -> ([f64; 2], f64) {
    let [x0, y0, x1, y1] = m.bounds;
    loop {
        let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
        if !g.inside_solid(p) {
            return (p, rng.random_range(-3.5..3.5));
        }
    }
}

fn fast_equals_reference(m: &Map, poses: usize, seed: u64) {
    let g = m.geometry();
    let mut laser = Laser::new();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut fast = vec![0.0; SCAN_BEAMS];
    let mut reference = vec![0.0; SCAN_BEAMS];
    for _ in 0..poses {
        let (p, th) = random_pose(m, &g, &mut rng);
        laser.scan(&g, p, th, None, &mut fast);
        Laser::scan_reference(&g, p, th, &mut reference);
        for i in 0..SCAN_BEAMS {
            assert!(
                (fast[i] - reference[i]).abs() <= 1e-9,
                "{}: pose {p:?} {th}: beam {i}: fast {} reference {}",
                m.name,
                fast[i],
                reference[i]
            );
        }
    }
}

#[test]
fn fast_cast_equals_reference_on_shipped_maps() {
    for (k, m) in shipped().iter().enumerate() {
        fast_equals_reference(m, 300, k as u64);
    }
}

#[test]
fn fast_cast_equals_reference_on_generated_and_barn_maps() {
    for (k, kind) in [MapKind::Boxes, MapKind::Circles, MapKind::Rooms]
        .into_iter()
        .enumerate()
    {
        let m = generate(11 + k as u64, [7.0, 7.0], 40, kind).unwrap();
        fast_equals_reference(&m, 200, k as u64);
    }
    // Two BARN worlds (MIT, copied from the shared benchmark with their licence).
    for (i, name) in ["barn_1.json", "barn_100.json"].iter().enumerate() {
        let m = Map::load(PathBuf::from("tests/data/barn").join(name)).unwrap();
        assert!(m.circles.len() > 50, "{name}: {} circles", m.circles.len());
        fast_equals_reference(&m, 100, 99 + i as u64);
    }
}
