//! Interpreter speed: time per evaluation of random nav.cfg trees (depth 3–6, every subset, a
//! full 680-beam scan as input), reported per tree and per node; and nav-plus's freeHeading
//! (the costliest operation, which the interpreter, the JIT and compiled controllers all
//! call) on real laser scans of a BARN world.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gpc::expr::{self, Expr};
use gpc::gp::{self, InitMethod};
use gpc::grammar::{Grammar, Language, Selection};
use gpc::interp::Interpreter;
use rand::RngExt;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

fn bench(c: &mut Criterion) {
    let g = Arc::new(Grammar::load(Path::new("grammars/nav.cfg")).expect("nav.cfg"));
    let lang = Language::new(
        g.clone(),
        &Selection {
            subsets: vec![1, 2, 3],
            inputs: None,
        },
    )
    .expect("selection");
    let mut rng = gp::rng_from_seed(5);
    let mut inputs = gpc::inputs::new_buffer();
    for x in inputs.iter_mut().skip(gpc::inputs::SCAN) {
        *x = rng.random_range(0.1..5.6);
    }
    for x in inputs.iter_mut().take(7) {
        *x = rng.random_range(-2.0..2.0);
    }
    let mut group = c.benchmark_group("interp");
    for depth in 3..=6u32 {
        let trees: Vec<_> = (0..50)
            .map(|i| {
                let m = if i % 2 == 0 {
                    InitMethod::Grow
                } else {
                    InitMethod::Full
                };
                gp::individual(&lang, None, m, depth, &mut rng)
            })
            .collect();
        let nodes: usize = trees.iter().map(|t| t.len()).sum();
        let mut interps: Vec<Interpreter> = trees
            .iter()
            .map(|t| Interpreter::new(expr::lower(&Expr::from_tree(&g, t))))
            .collect();
        // Elements = tree nodes, so criterion's throughput reads as nodes per second.
        group.throughput(Throughput::Elements(nodes as u64));
        group.bench_with_input(
            BenchmarkId::new("50 trees, depth", depth),
            &depth,
            |b, _| {
                b.iter(|| {
                    for it in &mut interps {
                        black_box(it.step(black_box(&inputs), 0.1));
                    }
                })
            },
        );
        eprintln!(
            "depth {depth}: {nodes} nodes in 50 trees ({:.1} per tree)",
            nodes as f64 / 50.0
        );
    }
    group.finish();
}

/// freeHeading on 256 scans from random poses in BARN world 1, with the best recipe's
/// parameters (look-ahead 1 m, half-width 0.118 m), per call.
fn bench_free_heading(c: &mut Criterion) {
    use gpc::sim::{laser::Laser, Map};
    let map = Map::load(Path::new("maps/barn/barn_1.json")).expect("barn_1");
    let geom = map.geometry();
    let [x0, y0, x1, y1] = map.bounds;
    let mut rng = gp::rng_from_seed(9);
    let mut laser = Laser::new();
    let mut scans = Vec::new();
    while scans.len() < 256 {
        let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
        if geom.distance(p) < 0.2 {
            continue;
        }
        let mut s = vec![0.0; gpc::inputs::SCAN_BEAMS];
        laser.scan(&geom, p, rng.random_range(-3.1..3.1), None, &mut s);
        let goal = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        scans.push((s, goal));
    }
    let mut group = c.benchmark_group("free_heading");
    group.throughput(Throughput::Elements(scans.len() as u64));
    group.bench_function("barn_1 scans", |b| {
        b.iter(|| {
            for (s, goal) in &scans {
                black_box(gpc::ir::semantics::free_heading(
                    black_box(s),
                    1.0,
                    0.118,
                    goal,
                ));
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench, bench_free_heading);
criterion_main!(benches);
