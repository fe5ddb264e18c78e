//! Loading map_server images of 4096 × 4096 cells (a 205 m square at 5 cm): the merge of the
//! occupied cells into the fewest boxes (`merge_cells`), and the whole `Map::load` (read the
//! PGM, threshold, merge, build the map). Three images: an office plan (walls with doors every
//! 256 cells and 20,000 pieces of furniture, as in tests/it/spatial_index.rs), rubble (30,000
//! overlapping rectangles of 1–40 cells, whose union has many reflex corners and chords), and
//! bars (vertical bars 2 cells wide in a staggered pattern). Each prints its box count once.
//! The figures are in docs/performance.md.

use criterion::{criterion_group, criterion_main, Criterion};
use gpc::sim::ros::merge_cells;
use gpc::sim::Map;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::time::Duration;

const N: usize = 4096;

/// A grey image, 254 free and 0 occupied, with `rect(x, y, w, h)` to fill.
struct Image(Vec<u8>);

impl Image {
    fn rect(&mut self, x0: usize, y0: usize, w: usize, h: usize) {
        for y in y0..(y0 + h).min(N) {
            self.0[y * N + x0..y * N + (x0 + w).min(N)].fill(0);
        }
    }
}

fn office() -> Image {
    let mut im = Image(vec![254; N * N]);
    for k in (256..N).step_by(256) {
        for s in (0..N).step_by(256) {
            im.rect(s, k, 100, 3);
            im.rect(s + 140, k, 116, 3);
            im.rect(k, s, 3, 100);
            im.rect(k, s + 140, 3, 116);
        }
    }
    for i in 0..20_000usize {
        let (x, y) = ((i * 7919) % N, (i * 104_729 / 7) % N);
        if x > 400 || y > 400 {
            im.rect(x, y, 1 + i % 9, 1 + i % 5);
        }
    }
    im
}

fn rubble() -> Image {
    let mut im = Image(vec![254; N * N]);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..30_000 {
        let (x, y) = (rng.random_range(0..N), rng.random_range(0..N));
        im.rect(x, y, rng.random_range(1..=40), rng.random_range(1..=40));
    }
    im
}

fn bars() -> Image {
    let mut im = Image(vec![254; N * N]);
    for (row, y) in (0..N).step_by(48).enumerate() {
        for x in (8 * (row % 3)..N).step_by(24) {
            im.rect(x, y, 2, 40);
        }
    }
    im
}

fn images(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut grp = c.benchmark_group("image");
    grp.sample_size(10);
    grp.measurement_time(Duration::from_secs(8));
    for (name, mut im) in [("office", office()), ("rubble", rubble()), ("bars", bars())] {
        // A free 3 m square at the world's origin (the image's bottom left) for start and goal.
        for y in N - 60..N {
            im.0[y * N..y * N + 60].fill(254);
        }
        let occ: Vec<bool> = im.0.iter().map(|&v| v == 0).collect();
        let boxes = merge_cells(N, N, &occ).len();
        let cells = occ.iter().filter(|&&o| o).count();
        eprintln!("{name}: {cells} occupied cells, {boxes} boxes");
        let mut pgm = format!("P5\n{N} {N}\n255\n").into_bytes();
        pgm.extend_from_slice(&im.0);
        std::fs::write(dir.path().join(format!("{name}.pgm")), pgm).unwrap();
        let yaml = dir.path().join(format!("{name}.yaml"));
        std::fs::write(
            &yaml,
            format!(
                "image: {name}.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
                 occupied_thresh: 0.65\nfree_thresh: 0.196\n"
            ),
        )
        .unwrap();
        std::fs::write(
            dir.path().join(format!("{name}.toml")),
            "[robot]\nstart = [0.5, 0.5, 0.0]\n[goal]\nat = [2.0, 2.0]\n",
        )
        .unwrap();
        if let Err(e) = Map::load(&yaml) {
            eprintln!("{name}: {e}");
        }
        grp.bench_function(format!("{name}/merge"), |b| {
            b.iter(|| black_box(merge_cells(N, N, &occ).len()))
        });
        grp.bench_function(format!("{name}/load"), |b| {
            b.iter(|| black_box(Map::load(&yaml).map(|m| m.boxes.len())))
        });
    }
    grp.finish();
}

criterion_group!(benches, images);
criterion_main!(benches);
