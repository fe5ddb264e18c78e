//! Simulator benchmarks: 680-beam scans (full, minimum only, one masked fifth, the masked fifth
//! with the whole minimum, and the brute-force reference) on the Fig. 5 maps, a generated 200-circle map, the peer worlds
//! (10 boxes, 200 circles) and two BARN worlds, and whole control steps (scan + inputs +
//! kinematics + metrics) with a trivial controller.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use gpc::inputs::SCAN_BEAMS;
use gpc::sim::{Controller, EpisodeConfig, Laser, Map, Sim};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::path::Path;

fn maps() -> Vec<Map> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("maps");
    let mut v: Vec<Map> = ["fig5-random.toml", "fig5-rooms.toml"]
        .iter()
        .map(|f| Map::load(dir.join(f)).unwrap())
        .collect();
    // 200 small circles (r = 0.05..0.12) in an 8 m x 8 m walled world.
    let mut m = Map::load(dir.join("fig26-ahead.toml")).unwrap();
    m.name = "circles-200".into();
    m.bounds = [0.0, 0.0, 8.0, 8.0];
    m.start.x = 0.5;
    m.start.y = 0.5;
    m.goal = [7.5, 7.5];
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    while m.circles.len() < 200 {
        let c: [f64; 2] = [rng.random_range(0.3..7.7), rng.random_range(0.3..7.7)];
        if (c[0] - 0.5).hypot(c[1] - 0.5) < 0.6 || (c[0] - 7.5).hypot(c[1] - 7.5) < 0.6 {
            continue;
        }
        m.circles.push(gpc::sim::map::CircleObs {
            center: c,
            radius: rng.random_range(0.05..0.12),
        });
    }
    m.validate().unwrap();
    v.push(m);
    v.push(Map::load(dir.join("barn/barn_1.json")).unwrap());
    // The shared benchmark worlds live beside the checkout; skip them where they are absent.
    let shared = root.join("../shared/benchmarks");
    for f in [
        "peers/rects.toml",
        "peers/circles.toml",
        "barn/barn_250.json", // the densest BARN world (365 cylinders)
    ] {
        let p = shared.join(f);
        if p.exists() {
            let mut m = Map::load(&p).unwrap();
            if f.starts_with("peers/") {
                m.name = format!("peers-{}", m.name);
            }
            v.push(m);
        } else {
            eprintln!("note: {} not found, skipped", p.display());
        }
    }
    v
}

/// Constant wheel speeds, but not `stateless`: a robot stuck against an obstacle is simulated
/// step by step, so every step timed is a whole one.
struct Steady([f64; 2]);

impl Controller for Steady {
    fn reset(&mut self) {}
    fn step(&mut self, _inputs: &[f64], _dt: f64) -> &[f64] {
        &self.0
    }
}

fn poses(m: &Map, n: usize) -> Vec<([f64; 2], f64)> {
    let g = m.geometry();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let [x0, y0, x1, y1] = m.bounds;
    let mut v = Vec::new();
    while v.len() < n {
        let p: [f64; 2] = [
            rng.random_range(x0 + 0.2..x1 - 0.2),
            rng.random_range(y0 + 0.2..y1 - 0.2),
        ];
        if g.distance(p) > 0.1 {
            v.push((
                p,
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            ));
        }
    }
    v
}

fn bench(c: &mut Criterion) {
    // The middle fifth (in12), as a controller reading one view of the scan would cast.
    let fifth = SCAN_BEAMS / 5;
    let mask: Vec<bool> = (0..SCAN_BEAMS)
        .map(|i| (2 * fifth..3 * fifth).contains(&i))
        .collect();
    for m in maps() {
        let g = m.geometry();
        let ps = poses(&m, 256);
        let mut laser = Laser::new();
        let mut out = vec![0.0; SCAN_BEAMS];
        let mut grp = c.benchmark_group(format!("scan/{}", m.name));
        grp.throughput(Throughput::Elements(1));
        let mut k = 0;
        grp.bench_function("fast", |b| {
            b.iter(|| {
                let (p, th) = ps[k & 255];
                k += 1;
                black_box(laser.scan(&g, p, th, None, &mut out))
            })
        });
        grp.bench_function("min", |b| {
            b.iter(|| {
                let (p, th) = ps[k & 255];
                k += 1;
                black_box(laser.scan_min(&g, p, th))
            })
        });
        grp.bench_function("masked_fifth", |b| {
            b.iter(|| {
                let (p, th) = ps[k & 255];
                k += 1;
                black_box(laser.scan(&g, p, th, Some(&mask), &mut out))
            })
        });
        grp.bench_function("masked_fifth_min", |b| {
            b.iter(|| {
                let (p, th) = ps[k & 255];
                k += 1;
                black_box(laser.scan_masked_min(&g, p, th, &mask, &mut out))
            })
        });
        grp.bench_function("reference", |b| {
            b.iter(|| {
                let (p, th) = ps[k & 255];
                k += 1;
                Laser::scan_reference(&g, p, th, &mut out);
                black_box(out[0])
            })
        });
        grp.finish();
        // Whole episodes of 300 control steps (30 s), trivial controller; throughput = steps.
        let mut grp = c.benchmark_group(format!("steps/{}", m.name));
        grp.throughput(Throughput::Elements(300));
        let mut sim = Sim::new(&m, &m.robot);
        let cfg = EpisodeConfig::default();
        grp.bench_function("episode_300_steps", |b| {
            b.iter_batched(
                || Steady([2.0, 2.3]),
                |mut ctl| black_box(sim.run(&mut ctl, &cfg).steps),
                BatchSize::SmallInput,
            )
        });
        grp.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
