//! How the simulator's cost grows with the world: a full 680-beam scan and a whole control
//! step (the scan and the inputs, the clearance, the swept-circle motion) at random free poses,
//! in fields of discs (`gpc map gen --kind circles`) of about one obstacle per m² from
//! 10 × 10 m (100) to 316 × 316 m (100,000), with the spatial index (`auto`) and without it
//! (`never`, up to 10,000); and against density in a fixed 20 × 20 m world. Times are the
//! thread's CPU time, so a busy machine changes them less. The figures are in
//! docs/performance.md.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput};
use gpc::inputs::{new_buffer, SCAN_BEAMS};
use gpc::sim::mapgen::{generate, MapKind};
use gpc::sim::motion::{centre_distance, step, MotionScratch, Pose};
use gpc::sim::{Indexing, Laser, Map, Sim};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::time::Duration;

/// The thread's CPU time: on a machine that other work shares, a benchmark's wall time counts
/// the time it waited for a core, its CPU time only the time it ran.
struct CpuTime;

fn thread_cpu_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec to write to; the clock exists on every Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns() - i
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &Nanoseconds
    }
}

/// CPU time in ns, µs or ms, as criterion writes wall time.
struct Nanoseconds;

impl ValueFormatter for Nanoseconds {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (div, unit) = match typical {
            t if t < 1e3 => (1.0, "ns"),
            t if t < 1e6 => (1e3, "µs"),
            _ => (1e6, "ms"),
        };
        values.iter_mut().for_each(|v| *v /= div);
        unit
    }
    fn scale_throughputs(&self, _: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match t {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => *n,
        };
        values.iter_mut().for_each(|v| *v = n as f64 * 1e9 / *v);
        "elem/s"
    }
    fn scale_for_machines(&self, _: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// 256 poses at least 0.25 m from every obstacle.
fn poses(m: &Map) -> Vec<Pose> {
    let g = m.geometry();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let [x0, y0, x1, y1] = m.bounds;
    let mut v = Vec::new();
    while v.len() < 256 {
        let (x, y) = (rng.random_range(x0..x1), rng.random_range(y0..y1));
        if centre_distance(&g, [x, y]) > 0.25 && !g.inside_solid([x, y]) {
            let theta = rng.random_range(-3.1..3.1);
            v.push(Pose { x, y, theta });
        }
    }
    v
}

/// The scan and the control step of `m` with `indexing`, as benchmarks `NAME/scan` and
/// `NAME/step`.
fn world(c: &mut Criterion<CpuTime>, group: &str, name: &str, m: &Map, indexing: Indexing) {
    let ps = poses(m);
    let mut sim = Sim::new(m, &m.robot);
    sim.geom.set_indexing(indexing);
    let mut laser = Laser::new();
    let mut out = vec![0.0; SCAN_BEAMS];
    let mut grp: BenchmarkGroup<CpuTime> = c.benchmark_group(group);
    grp.throughput(Throughput::Elements(1));
    grp.sample_size(20);
    grp.measurement_time(Duration::from_secs(2));
    grp.warm_up_time(Duration::from_millis(500));
    let mut k = 0;
    grp.bench_function(format!("{name}/scan"), |b| {
        b.iter(|| {
            let p = ps[k & 255];
            k += 1;
            black_box(laser.scan(&sim.geom, p.pos(), p.theta, None, &mut out))
        })
    });
    let (mut buf, mut scratch) = (new_buffer(), MotionScratch::default());
    let params = m.robot;
    grp.bench_function(format!("{name}/step"), |b| {
        b.iter(|| {
            let p = ps[k & 255];
            k += 1;
            let lmin = sim.sense(p, [2.0, 2.3], None, &mut buf);
            let clearance = centre_distance(&sim.geom, p.pos());
            let r = step(&sim.geom, &params, p, [2.0, 2.3], 0.1, &mut scratch);
            black_box((lmin, clearance, r.pose.x))
        })
    });
    grp.finish();
}

fn by_size(c: &mut Criterion<CpuTime>) {
    for n in [100usize, 1_000, 10_000, 100_000] {
        let side = (n as f64).sqrt().round();
        let m = generate(7, [side, side], n, MapKind::Circles).unwrap();
        world(c, "size", &format!("{n}/auto"), &m, Indexing::Auto);
        world(c, "size", &format!("{n}/always"), &m, Indexing::Always);
        if n <= 10_000 {
            world(c, "size", &format!("{n}/never"), &m, Indexing::Never);
        }
    }
}

fn by_density(c: &mut Criterion<CpuTime>) {
    for n in [50usize, 200, 400, 800] {
        let m = generate(7, [20.0, 20.0], n, MapKind::Circles).unwrap();
        world(c, "density", &format!("{n}/auto"), &m, Indexing::Auto);
        world(c, "density", &format!("{n}/never"), &m, Indexing::Never);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = by_size, by_density
}
criterion_main!(benches);
