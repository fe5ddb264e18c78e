//! The spatial index through the real binary: `gpc bench --spatial-index always` and `never`
//! give the same bytes for the shipped controllers and both baselines, on the held-out BARN
//! worlds and on generated worlds large enough to be indexed by default; `gpc map gen` reaches
//! the map limits; a 4096 × 4096 map_server image loads and runs.

use crate::common::gpc;

/// `gpc bench ... --json --per-map --spatial-index MODE` on `suite`.
fn bench(suite: &str, mode: &str) -> String {
    let (code, out, err) = gpc(&[
        "bench",
        "controllers/barn-best.tree",
        "controllers/recipe.tree",
        "controllers/free.tree",
        "reactive",
        "dwa",
        "--suite",
        suite,
        "--json",
        "--per-map",
        "--spatial-index",
        mode,
    ]);
    assert_eq!(code, 0, "{err}");
    out
}

#[test]
fn bench_results_do_not_depend_on_the_index() {
    for (suite, modes) in [
        ("barn-test", ["always", "never"]),
        // 1,600 discs: indexed under `auto`.
        (
            "gen:kind=circles,n=4,seed=1000,size=40x40,obstacles=1600",
            ["auto", "never"],
        ),
        (
            "gen:kind=office,n=4,seed=1000,size=30x30",
            ["always", "never"],
        ),
    ] {
        let [a, b] = modes.map(|m| bench(suite, m));
        assert!(a.contains("\"success\""), "{a}");
        assert!(
            a == b,
            "{suite}: --spatial-index {} and {} differ",
            modes[0],
            modes[1]
        );
    }
}

/// The collision test, the time of impact and the clearance through a geometry's index are
/// bit for bit those over every primitive: random poses and wheel speeds (fast and slow,
/// turning and straight) in worlds of discs, boxes and walls, many near or touching an
/// obstacle.
#[test]
fn motion_and_clearance_agree_with_and_without_the_index() {
    use gpc::sim::mapgen::{generate, MapKind};
    use gpc::sim::motion::{centre_distance, step, MotionScratch, Pose};
    use gpc::sim::{Indexing, RobotParams};
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(2);
    let params = RobotParams::default();
    for (kind, n) in [
        (MapKind::Circles, 900),
        (MapKind::Boxes, 500),
        (MapKind::Rooms, 300),
    ] {
        let map = generate(5, [30.0, 30.0], n, kind).unwrap();
        let (mut never, mut always) = (map.geometry(), map.geometry());
        never.set_indexing(Indexing::Never);
        always.set_indexing(Indexing::Always);
        let (mut sa, mut sb) = (MotionScratch::default(), MotionScratch::default());
        let mut hits = 0;
        for _ in 0..3000 {
            let p = [rng.random_range(-1.0..31.0), rng.random_range(-1.0..31.0)];
            let (da, db) = (centre_distance(&always, p), centre_distance(&never, p));
            assert_eq!(da.to_bits(), db.to_bits(), "{p:?}");
            let pose = Pose {
                x: p[0],
                y: p[1],
                theta: rng.random_range(-4.0..4.0),
            };
            let w = [rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0)];
            let w = if rng.random_bool(0.3) {
                [w[0], w[0]]
            } else {
                w
            };
            let (a, b) = (
                step(&always, &params, pose, w, 0.1, &mut sa),
                step(&never, &params, pose, w, 0.1, &mut sb),
            );
            let bits = |r: &gpc::sim::StepResult| {
                [r.pose.x, r.pose.y, r.pose.theta, r.moved, r.path].map(f64::to_bits)
            };
            assert_eq!((bits(&a), a.hit), (bits(&b), b.hit), "{pose:?} {w:?}");
            hits += a.hit as u32;
        }
        assert!(hits > 100, "{hits} contacts");
    }
}

#[test]
fn map_gen_reaches_the_map_limits() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.toml");
    let o = out.to_str().unwrap();
    let (code, stdout, err) = gpc(&[
        "map",
        "gen",
        "--kind",
        "circles",
        "--seed",
        "7",
        "--size",
        "316,316",
        "--obstacles",
        "100000",
        "-o",
        o,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("100000 obstacles"), "{stdout}");
    let (code, out, err) = gpc(&[
        "sim",
        "controllers/recipe.tree",
        "--map",
        o,
        "--time",
        "20",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"steps\": 200"), "{out}");
    let (code, _, err) = gpc(&["map", "gen", "--seed", "1", "--size", "1001,10", "-o", o]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("and 1000 m"), "{err}");
}

/// A 4096 × 4096 office plan with furniture and speckle: it loads and a controller runs on it.
#[test]
fn a_4096_square_map_server_image_loads_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let n = 4096;
    let mut px = vec![254u8; n * n];
    let mut rect = |x0: usize, y0: usize, w: usize, h: usize| {
        for y in y0..(y0 + h).min(n) {
            px[y * n + x0..y * n + (x0 + w).min(n)].fill(0);
        }
    };
    for k in (256..n).step_by(256) {
        for s in (0..n).step_by(256) {
            // Walls every 256 cells, each with a door of 40.
            rect(s, k, 100, 3);
            rect(s + 140, k, 116, 3);
            rect(k, s, 3, 100);
            rect(k, s + 140, 3, 116);
        }
    }
    for i in 0..20_000usize {
        let (x, y) = ((i * 7919) % n, (i * 104_729 / 7) % n);
        if x > 400 || y > 400 {
            rect(x, y, 1 + i % 9, 1 + i % 5);
        }
    }
    let mut img = format!("P5\n{n} {n}\n255\n").into_bytes();
    img.extend_from_slice(&px);
    std::fs::write(dir.path().join("floor.pgm"), img).unwrap();
    std::fs::write(
        dir.path().join("floor.yaml"),
        "image: floor.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("floor.toml"),
        "[robot]\nstart = [2.0, 2.0, 0.7]\n[goal]\nat = [10.0, 10.0]\n",
    )
    .unwrap();
    let yaml = dir.path().join("floor.yaml");
    let map = gpc::sim::Map::load(&yaml).unwrap();
    assert!(map.boxes.len() > 10_000, "{} boxes", map.boxes.len());
    let (code, out, err) = gpc(&[
        "sim",
        "controllers/barn-best.tree",
        "--map",
        yaml.to_str().unwrap(),
        "--time",
        "60",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("floor"), "{out}");
}
