//! gpc's geometry against an independent library: every laser range and every time of impact
//! is checked against parry2d-f64's ray casts (segments, balls, capsules) and distance queries
//! on the same primitives, on the shipped maps, BARN worlds and generated maps.

use gpc::inputs::{LASER_RANGE, SCAN_BEAMS};
use gpc::sim::geom::Geometry;
use gpc::sim::motion::{step, MotionScratch, Pose};
use gpc::sim::{beam_angle, Laser, Map, RobotParams};
use parry2d_f64::math::{Pose as PPose, Vector};
use parry2d_f64::query::{PointQuery, Ray, RayCast};
use parry2d_f64::shape::{Ball, Capsule, Segment};
use rand::{RngExt, SeedableRng};

fn maps() -> Vec<Map> {
    let mut out: Vec<Map> = std::fs::read_dir("maps")
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension().is_some_and(|x| x == "toml")).then(|| Map::load(&p).unwrap())
        })
        .collect();
    for b in ["barn_1.json", "barn_100.json"] {
        out.push(Map::load(format!("tests/data/barn/{b}")).unwrap());
    }
    for seed in 0..4 {
        let kind = if seed % 2 == 0 { "boxes" } else { "circles" };
        out.push(gpc::sim::mapgen::generate(seed, [7.0, 7.0], 20, kind.parse().unwrap()).unwrap());
    }
    out
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0], p[1])
}

/// The nearest hit of a ray with every primitive, by parry.
fn parry_ray(g: &Geometry, o: [f64; 2], d: [f64; 2], max: f64) -> f64 {
    let ray = Ray::new(v(o), v(d));
    let id = PPose::identity();
    let mut best = max;
    for s in g.segments() {
        if let Some(t) = Segment::new(v(s.a), v(s.b)).cast_ray(&id, &ray, best, true) {
            best = best.min(t);
        }
    }
    for c in g.circles() {
        let at = PPose::translation(c.c[0], c.c[1]);
        if let Some(t) = Ball::new(c.r).cast_ray(&at, &ray, best, true) {
            best = best.min(t);
        }
    }
    best
}

/// Random poses whose body is clear of every obstacle.
fn free_poses(m: &Map, g: &Geometry, n: usize, seed: u64) -> Vec<Pose> {
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let [x0, y0, x1, y1] = m.bounds;
    while out.len() < n {
        let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
        if g.distance(p) > m.robot.body_radius + 0.01 && !g.inside_solid(p) {
            out.push(Pose {
                x: p[0],
                y: p[1],
                theta: rng.random_range(-3.2..3.2),
            });
        }
    }
    out
}

#[test]
fn laser_ranges_equal_parry_ray_casts() {
    let mut laser = Laser::new();
    let mut scan = vec![0.0; SCAN_BEAMS];
    let mut worst: f64 = 0.0;
    for (k, m) in maps().iter().enumerate() {
        let g = m.geometry();
        for pose in free_poses(m, &g, 12, k as u64) {
            laser.scan(&g, pose.pos(), pose.theta, None, &mut scan);
            for (i, &r) in scan.iter().enumerate() {
                let a = pose.theta + beam_angle(i);
                let expect = parry_ray(&g, pose.pos(), [a.cos(), a.sin()], LASER_RANGE);
                let err = (r - expect).abs();
                worst = worst.max(err);
                assert!(
                    err <= 1e-9,
                    "{}: pose {pose:?} beam {i}: gpc {r}, parry {expect}",
                    m.name
                );
            }
        }
    }
    eprintln!("largest laser difference from parry: {worst:e} m");
}

/// The time a body of radius `r` moving in a straight line from `o` along unit `d` first
/// touches an obstacle: a ray cast of its centre against the obstacles grown by `r` (capsules
/// and balls), by parry.
fn parry_sweep(g: &Geometry, o: [f64; 2], d: [f64; 2], r: f64, max: f64) -> f64 {
    let ray = Ray::new(v(o), v(d));
    let id = PPose::identity();
    let mut best = max;
    for s in g.segments() {
        if let Some(t) = Capsule::new(v(s.a), v(s.b), r).cast_ray(&id, &ray, best, true) {
            best = best.min(t);
        }
    }
    for c in g.circles() {
        let at = PPose::translation(c.c[0], c.c[1]);
        if let Some(t) = Ball::new(c.r + r).cast_ray(&at, &ray, best, true) {
            best = best.min(t);
        }
    }
    best
}

#[test]
fn straight_time_of_impact_equals_parry_shape_cast() {
    let params = RobotParams::default();
    let mut scratch = MotionScratch::default();
    let speed = params.max_wheel_speed;
    let (vel, _) = params.body_velocity([speed, speed]);
    // Long enough periods that most moves hit something.
    let dt = 20.0;
    let mut hits = 0;
    for (k, m) in maps().iter().enumerate() {
        let g = m.geometry();
        for pose in free_poses(m, &g, 20, 100 + k as u64) {
            let res = step(&g, &params, pose, [speed, speed], dt, &mut scratch);
            let d = [pose.theta.cos(), pose.theta.sin()];
            let reach = vel * dt;
            let toi = parry_sweep(&g, pose.pos(), d, params.body_radius, reach);
            let travelled = (res.pose.x - pose.x).hypot(res.pose.y - pose.y);
            if toi < reach {
                hits += 1;
                assert!(res.hit, "{}: parry hits at {toi} m, gpc drove on", m.name);
                // gpc stops a nanometre short of contact.
                assert!(
                    (travelled - toi).abs() <= 1e-8,
                    "{}: gpc stopped after {travelled} m, parry touches at {toi} m",
                    m.name
                );
            } else {
                assert!(
                    !res.hit,
                    "{}: gpc hit at {travelled} m, parry sees none",
                    m.name
                );
            }
        }
    }
    assert!(hits > 20, "the test should exercise impacts ({hits})");
}

/// The smallest gap between a body of radius `r` at `p` and the obstacles (negative when it
/// overlaps one), from parry's point projections.
fn parry_gap(g: &Geometry, p: [f64; 2], r: f64) -> f64 {
    let id = PPose::identity();
    let mut best = f64::INFINITY;
    for s in g.segments() {
        let seg = Segment::new(v(s.a), v(s.b));
        best = best.min(seg.distance_to_point(&id, v(p), true) - r);
    }
    for c in g.circles() {
        let at = PPose::translation(c.c[0], c.c[1]);
        // Not solid: inside a disc the distance to its boundary counts as negative.
        let d = Ball::new(c.r).distance_to_point(&at, v(p), false);
        let inside = (p[0] - c.c[0]).hypot(p[1] - c.c[1]) < c.r;
        best = best.min(if inside { -d } else { d } - r);
    }
    best
}

#[test]
fn arcs_stop_at_contact_and_never_pass_through() {
    let params = RobotParams::default();
    let mut scratch = MotionScratch::default();
    let mut hits = 0;
    for (k, m) in maps().iter().enumerate() {
        let g = m.geometry();
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(200 + k as u64);
        for pose in free_poses(m, &g, 20, 300 + k as u64) {
            let s = params.max_wheel_speed;
            let wheels = [rng.random_range(-s..s), rng.random_range(-s..s)];
            let dt = 5.0;
            let res = step(&g, &params, pose, wheels, dt, &mut scratch);
            // Along the arc up to where gpc stopped, parry sees no penetration ...
            let (vel, w) = params.body_velocity(wheels);
            let samples = 2000;
            for j in 0..=samples {
                let t = res.moved * j as f64 / samples as f64;
                let p = gpc::sim::motion::integrate(pose, vel, w, t);
                let gap = parry_gap(&g, p.pos(), params.body_radius);
                assert!(gap > -1e-9, "{}: penetrates by {} at t = {t}", m.name, -gap);
            }
            // ... and where gpc reports a hit, the body is in contact.
            if res.hit {
                hits += 1;
                let gap = parry_gap(&g, res.pose.pos(), params.body_radius);
                assert!(
                    (0.0..=1e-8).contains(&gap),
                    "{}: stopped with a gap of {gap} m",
                    m.name
                );
            }
        }
    }
    assert!(hits > 20, "the test should exercise impacts ({hits})");
}
