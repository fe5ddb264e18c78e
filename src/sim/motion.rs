//! Exact differential-drive kinematics over one control period and the swept-circle collision
//! rule (time of impact along the arc; the body never penetrates, moving away is free).

use super::geom::{
    cross, dot, norm, norm_lower_bound, point_segment_distance, segment_offset, sub, Circle,
    Geometry, Prim, Segment, P2,
};
use super::robot::RobotParams;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Clearance (m) at or below which the body counts as touching an obstacle.
pub const CONTACT_EPS: f64 = 1e-6;
/// Distance (m) the robot is backed off along its path from the exact time of impact.
pub const BACKOFF: f64 = 1e-9;
/// Below this |ω·dt| the arc is treated as a straight line, with the collision radius inflated
/// by the arc's largest deviation from the chord.
const STRAIGHT_EPS: f64 = 1e-6;

/// The robot's pose: position (m) and heading (rad, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad), not wrapped.
    pub theta: f64,
}

impl Pose {
    /// A pose from `[x, y, theta]`.
    pub fn from_array(a: [f64; 3]) -> Pose {
        Pose {
            x: a[0],
            y: a[1],
            theta: a[2],
        }
    }
    /// The position.
    pub fn pos(&self) -> P2 {
        [self.x, self.y]
    }
}

/// `sin(x)/x`, accurate near 0.
#[inline]
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// Exact pose after driving with forward speed `v` (m/s) and yaw rate `w` (rad/s) for `t` s:
/// an arc of chord `v·t·sinc(w·t/2)` in direction `θ + w·t/2`; the straight line and the spin
/// in place are the limits of the same formula (no division by `w`).
#[inline]
pub fn integrate(p: Pose, v: f64, w: f64, t: f64) -> Pose {
    let half = 0.5 * w * t;
    let chord = v * t * sinc(half);
    let (s, c) = (p.theta + half).sin_cos();
    Pose {
        x: p.x + chord * c,
        y: p.y + chord * s,
        theta: p.theta + w * t,
    }
}

/// Outcome of one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// Pose at the end of the period.
    pub pose: Pose,
    /// The motion was stopped by an obstacle this period.
    pub hit: bool,
    /// Seconds actually driven (the whole period unless `hit`).
    pub moved: f64,
    /// Path length of the body's centre this period (m).
    pub path: f64,
}

/// The centre's path over the period: a line or an arc about the instantaneous centre.
#[derive(Clone, Copy)]
enum Path {
    Line { p0: P2, vel: P2 },
    Arc { c: P2, rho: f64, w: f64, th0: f64 },
}

impl Path {
    /// Position and velocity at time `t`.
    #[inline]
    fn at(&self, t: f64) -> (P2, P2) {
        match *self {
            Path::Line { p0, vel } => ([p0[0] + vel[0] * t, p0[1] + vel[1] * t], vel),
            Path::Arc { c, rho, w, th0 } => {
                let (s, co) = (th0 + w * t).sin_cos();
                let v = rho * w;
                ([c[0] + rho * s, c[1] - rho * co], [v * co, v * s])
            }
        }
    }

    /// Time at which the arc reaches heading angle `phi`, going forward from `th0`.
    #[inline]
    fn arc_time(w: f64, th0: f64, phi: f64) -> f64 {
        let mut d = if w > 0.0 { phi - th0 } else { th0 - phi };
        d = d.rem_euclid(2.0 * PI);
        if d > 2.0 * PI - 1e-9 {
            d -= 2.0 * PI; // a root just before 0 (rounding)
        }
        d / w.abs()
    }

    /// Earliest time in `[0, tmax]` at which the path enters the disc `(q, r)` moving inward.
    fn disc_entry(&self, q: P2, r: f64, tmax: f64) -> Option<f64> {
        let mut best: Option<f64> = None;
        let consider = |t: f64, best: &mut Option<f64>| {
            let t = t.max(0.0);
            if t > tmax {
                return;
            }
            let (x, v) = self.at(t);
            if dot(sub(x, q), v) < 0.0 && best.is_none_or(|b| t < b) {
                *best = Some(t);
            }
        };
        match *self {
            Path::Line { p0, vel } => {
                let w = sub(p0, q);
                let a = dot(vel, vel);
                let b = dot(w, vel);
                let c = dot(w, w) - r * r;
                if a == 0.0 || b >= 0.0 {
                    return None;
                }
                let disc = b * b - a * c;
                if disc < 0.0 {
                    return None;
                }
                // Smaller root, stable: c / (-b + sqrt(disc)).
                let t = c / (-b + disc.sqrt());
                consider(t, &mut best);
            }
            Path::Arc { c, rho, w, th0 } => {
                let d = sub(c, q);
                let m = norm(d);
                if m == 0.0 {
                    return None;
                }
                let k = (r * r - dot(d, d) - rho * rho) / (2.0 * rho);
                let x = k / m;
                if !(-1.0..=1.0).contains(&x) {
                    return None;
                }
                let beta = d[1].atan2(d[0]);
                let a = x.asin();
                for phi in [beta + a, beta + PI - a] {
                    consider(Self::arc_time(w, th0, phi), &mut best);
                }
            }
        }
        best
    }

    /// Earliest time in `[0, tmax]` at which the path crosses segment `a→b` against its
    /// outward normal `n`.
    fn side_entry(&self, a: P2, b: P2, n: P2, tmax: f64) -> Option<f64> {
        let e = sub(b, a);
        let mut best: Option<f64> = None;
        let consider = |t: f64, best: &mut Option<f64>| {
            let t = t.max(0.0);
            if t > tmax {
                return;
            }
            let (_, v) = self.at(t);
            if dot(v, n) < 0.0 && best.is_none_or(|bb| t < bb) {
                *best = Some(t);
            }
        };
        match *self {
            Path::Line { p0, vel } => {
                let den = cross(vel, e);
                if den == 0.0 {
                    return None;
                }
                let w = sub(a, p0);
                let t = cross(w, e) / den;
                let s = cross(w, vel) / den;
                if (0.0..=1.0).contains(&s) && t >= -1e-12 {
                    consider(t, &mut best);
                }
            }
            Path::Arc { c, rho, w, th0 } => {
                let f = sub(a, c);
                let qa = dot(e, e);
                let qb = dot(e, f);
                let qc = dot(f, f) - rho * rho;
                let disc = qb * qb - qa * qc;
                if qa == 0.0 || disc < 0.0 {
                    return None;
                }
                let sq = disc.sqrt();
                for s in [(-qb - sq) / qa, (-qb + sq) / qa] {
                    if !(0.0..=1.0).contains(&s) {
                        continue;
                    }
                    let x = [f[0] + s * e[0], f[1] + s * e[1]];
                    let phi = (x[0] / rho).atan2(-x[1] / rho);
                    consider(Self::arc_time(w, th0, phi), &mut best);
                }
            }
        }
        best
    }
}

/// Indices of the primitives that may be met this period, with their effective radius.
#[derive(Debug, Clone, Default)]
pub struct MotionScratch {
    near_seg: Vec<(u32, f64)>,
    near_circ: Vec<(u32, f64)>,
    /// The index's candidates (item numbers), before the exact tests.
    candidates: Vec<u32>,
}

/// Distance from the body's centre `p` to the nearest obstacle surface, over segments and discs
/// (the centre is never inside a solid). `f64::INFINITY` in an empty world. Through the
/// geometry's index where it has one: the same minimum over fewer primitives.
#[inline]
pub fn centre_distance(geom: &Geometry, p: P2) -> f64 {
    let Some(ix) = geom.index() else {
        let d = geom
            .segments()
            .iter()
            .fold(f64::INFINITY, |d, s| segment_min(p, s, d));
        return geom.circles().iter().fold(d, |d, c| circle_min(p, c, d));
    };
    ix.grid()
        .nearest(p, f64::INFINITY, |k, d| match ix.prim(k) {
            Prim::Segment(i) => segment_min(p, &geom.segments()[i], d),
            Prim::Circle(i) => circle_min(p, &geom.circles()[i], d),
        })
}

/// `min(d, distance from p to s)`. `hypot` is slow; a segment whose cheap lower bound is
/// already no nearer than `d` cannot lower the minimum, so only the others get the exact one.
#[inline(always)]
fn segment_min(p: P2, s: &Segment, d: f64) -> f64 {
    let v = segment_offset(p, s);
    if norm_lower_bound(v) < d {
        d.min(norm(v))
    } else {
        d
    }
}

/// `min(d, distance from p to c's surface)`, as [`segment_min`].
#[inline(always)]
fn circle_min(p: P2, c: &Circle, d: f64) -> f64 {
    let v = sub(p, c.c);
    if norm_lower_bound(v) - c.r < d {
        d.min(norm(v) - c.r)
    } else {
        d
    }
}

/// Drives the robot from `pose` with wheel speeds `wheels` (rad/s) for `dt` seconds, stopping
/// `BACKOFF` metres before the first contact along the exact arc. Returns the new pose.
pub fn step(
    geom: &Geometry,
    params: &RobotParams,
    pose: Pose,
    wheels: [f64; 2],
    dt: f64,
    scratch: &mut MotionScratch,
) -> StepResult {
    let (v, w) = params.body_velocity(wheels);
    let big_r = params.body_radius;
    if v == 0.0 || dt <= 0.0 {
        let moved = dt.max(0.0);
        let pose = integrate(pose, 0.0, w, moved);
        return StepResult {
            pose,
            hit: false,
            moved,
            path: 0.0,
        };
    }
    let p0 = pose.pos();
    let straight = (w * dt).abs() < STRAIGHT_EPS;
    let dev = if straight {
        (v * dt).abs() * (w * dt).abs() * 0.5 + 1e-15
    } else {
        0.0
    };
    let path = centre_path(pose, v, w, straight);
    let reach = big_r + dev + v.abs() * dt + CONTACT_EPS + 1e-9;
    gather_near(geom, p0, big_r + dev, reach, scratch);
    let t_hit = first_contact(geom, &path, dt, scratch);
    let hit = t_hit <= dt;
    let mut t_stop = if hit {
        (t_hit - BACKOFF / v.abs()).max(0.0)
    } else {
        dt
    };
    // Safety net: never end a period closer than the effective radius (rounding, tangencies).
    let safe = |t: f64| -> bool {
        let (x, _) = path.at(t);
        let x = if straight {
            integrate(pose, v, w, t).pos()
        } else {
            x
        };
        scratch
            .near_seg
            .iter()
            .all(|&(k, r)| point_segment_distance(x, &geom.segments()[k as usize]) >= r - dev)
            && scratch.near_circ.iter().all(|&(k, r)| {
                let c = &geom.circles()[k as usize];
                norm(sub(x, c.c)) >= r - dev
            })
    };
    let mut forced = false;
    if !safe(t_stop) {
        forced = true;
        t_stop = last_safe_time(t_stop, safe);
    }
    StepResult {
        pose: integrate(pose, v, w, t_stop),
        hit: hit || forced,
        moved: t_stop,
        path: v.abs() * t_stop,
    }
}

/// The centre's path at body velocity (`v`, `w`) from `pose`: a line when the turn over the
/// period is below `STRAIGHT_EPS` (its deviation from the arc is then allowed for), else an arc.
fn centre_path(pose: Pose, v: f64, w: f64, straight: bool) -> Path {
    let p0 = pose.pos();
    let (s, c) = pose.theta.sin_cos();
    if straight {
        Path::Line {
            p0,
            vel: [v * c, v * s],
        }
    } else {
        let rho = v / w;
        Path::Arc {
            c: [p0[0] - rho * s, p0[1] + rho * c],
            rho,
            w,
            th0: pose.theta,
        }
    }
}

/// Fills `scratch` with the obstacles within `reach` of `p0`, each with the radius the centre
/// must keep from it (`radius`, or less where the robot already stands closer), in index
/// order. Through the geometry's index where it has one: the candidates its cells leave,
/// sorted, get the same tests.
fn gather_near(geom: &Geometry, p0: P2, radius: f64, reach: f64, scratch: &mut MotionScratch) {
    scratch.near_seg.clear();
    scratch.near_circ.clear();
    let Some(ix) = geom.index() else {
        for (k, s) in geom.segments().iter().enumerate() {
            near_segment(s, k, p0, radius, reach, scratch);
        }
        for (k, c) in geom.circles().iter().enumerate() {
            near_circle(c, k, p0, radius, reach, scratch);
        }
        return;
    };
    let cand = &mut scratch.candidates;
    cand.clear();
    let (lo, hi) = (
        [p0[0] - reach, p0[1] - reach],
        [p0[0] + reach, p0[1] + reach],
    );
    ix.grid().for_each_in(lo, hi, |k| cand.push(k));
    cand.sort_unstable();
    cand.dedup();
    for i in 0..scratch.candidates.len() {
        match ix.prim(scratch.candidates[i]) {
            Prim::Segment(k) => near_segment(&geom.segments()[k], k, p0, radius, reach, scratch),
            Prim::Circle(k) => near_circle(&geom.circles()[k], k, p0, radius, reach, scratch),
        }
    }
}

/// Gathers segment `seg` (number `k`) if within `reach` of `p0` (the exact distance only
/// where the cheap lower bound is within reach: the same segments).
#[inline(always)]
fn near_segment(seg: &Segment, k: usize, p0: P2, radius: f64, reach: f64, s: &mut MotionScratch) {
    let v = segment_offset(p0, seg);
    if norm_lower_bound(v) > reach {
        return;
    }
    let d = norm(v);
    if d <= reach {
        s.near_seg.push((k as u32, radius.min(d - 1e-10)));
    }
}

/// Gathers disc `c` (number `k`) if its surface is within `reach` of `p0`, as
/// [`near_segment`].
#[inline(always)]
fn near_circle(c: &Circle, k: usize, p0: P2, radius: f64, reach: f64, s: &mut MotionScratch) {
    let v = sub(p0, c.c);
    if norm_lower_bound(v) - c.r > reach {
        return;
    }
    let d = norm(v) - c.r;
    if d <= reach {
        s.near_circ.push((k as u32, c.r + radius.min(d - 1e-10)));
    }
}

/// The earliest time along `path` at which the centre enters the keep-out region of a gathered
/// obstacle (a segment's end discs and offset sides, a disc), or infinity.
fn first_contact(geom: &Geometry, path: &Path, dt: f64, scratch: &MotionScratch) -> f64 {
    let mut t_hit = f64::INFINITY;
    for &(k, r) in &scratch.near_seg {
        let s = &geom.segments()[k as usize];
        for q in [s.a, s.b] {
            if let Some(t) = path.disc_entry(q, r, dt) {
                t_hit = t_hit.min(t);
            }
        }
        let e = sub(s.b, s.a);
        let len = norm(e);
        if len > 0.0 {
            let n = [-e[1] / len, e[0] / len];
            for sg in [1.0, -1.0] {
                let off = [sg * r * n[0], sg * r * n[1]];
                let a = [s.a[0] + off[0], s.a[1] + off[1]];
                let b = [s.b[0] + off[0], s.b[1] + off[1]];
                if let Some(t) = path.side_entry(a, b, [sg * n[0], sg * n[1]], dt) {
                    t_hit = t_hit.min(t);
                }
            }
        }
    }
    for &(k, r) in &scratch.near_circ {
        let c = &geom.circles()[k as usize];
        if let Some(t) = path.disc_entry(c.c, r, dt) {
            t_hit = t_hit.min(t);
        }
    }
    t_hit
}

/// The latest time in [0, `t_unsafe`) found safe by bisection (60 halvings: below f64's
/// resolution of any period).
fn last_safe_time(t_unsafe: f64, safe: impl Fn(f64) -> bool) -> f64 {
    let mut lo = 0.0;
    let mut hi = t_unsafe;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if safe(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::super::geom::{Circle, Segment};
    use super::*;

    fn p() -> RobotParams {
        RobotParams::default()
    }

    /// The culled minimum is bit for bit the plain one (every obstacle's exact distance), at
    /// random points of a BARN world and a boxes map, and near and inside obstacles.
    #[test]
    fn centre_distance_equals_the_plain_minimum() {
        use rand::{RngExt, SeedableRng};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
        for f in ["maps/barn/barn_250.json", "maps/fig5-rooms.toml"] {
            let g = crate::sim::Map::load(root.join(f)).unwrap().geometry();
            let plain = |p: P2| {
                let s = g.segments().iter().map(|s| point_segment_distance(p, s));
                let c = g.circles().iter().map(|c| norm(sub(p, c.c)) - c.r);
                s.chain(c).fold(f64::INFINITY, f64::min)
            };
            let mut pts: Vec<P2> = g.circles().iter().map(|c| [c.c[0] + c.r, c.c[1]]).collect();
            pts.extend(g.segments().iter().map(|s| s.a));
            for _ in 0..3000 {
                pts.push([rng.random_range(-1.0..8.0), rng.random_range(-1.0..8.0)]);
            }
            for p in pts {
                assert_eq!(
                    centre_distance(&g, p).to_bits(),
                    plain(p).to_bits(),
                    "{f} {p:?}"
                );
            }
        }
        for k in -400..400 {
            let x = 1.7f64.powi(k);
            for a in [[x, 0.3 * x], [-x, x], [x, 0.0], [0.0, -x]] {
                assert!(norm_lower_bound(a) <= norm(a), "{a:?}");
            }
        }
    }

    #[test]
    fn straight_line() {
        let q = integrate(Pose::default(), 0.3, 0.0, 0.1);
        assert!((q.x - 0.03).abs() < 1e-15 && q.y == 0.0 && q.theta == 0.0);
    }

    #[test]
    fn spin_in_place() {
        let q = integrate(Pose::from_array([1.0, 2.0, 0.5]), 0.0, 2.0, 0.1);
        assert_eq!((q.x, q.y), (1.0, 2.0));
        assert!((q.theta - 0.7).abs() < 1e-15);
    }

    #[test]
    fn arc_radius() {
        // wl, wr -> radius R = L/2 (wr + wl)/(wr - wl); a quarter turn lands at (R, R).
        let prm = p();
        let (wl, wr) = (2.0, 4.0);
        let (v, w) = prm.body_velocity([wl, wr]);
        let radius = prm.axle_length / 2.0 * (wr + wl) / (wr - wl);
        assert!((v / w - radius).abs() < 1e-12);
        let t = (PI / 2.0) / w;
        let q = integrate(Pose::default(), v, w, t);
        assert!((q.x - radius).abs() < 1e-12, "{q:?}");
        assert!((q.y - radius).abs() < 1e-12);
        // Tiny yaw rates agree with the straight line.
        let q = integrate(Pose::default(), 1.0, 1e-12, 1.0);
        assert!((q.x - 1.0).abs() < 1e-15 && (q.y - 0.5e-12).abs() < 1e-20);
    }

    #[test]
    fn stops_before_wall_and_leaves() {
        let mut g = Geometry::default();
        g.add_polyline(&[[0.5, -1.0], [0.5, 1.0]]);
        let prm = p();
        let mut sc = MotionScratch::default();
        let mut pose = Pose::default();
        let m = prm.max_wheel_speed;
        let mut hits = 0;
        for _ in 0..100 {
            let r = step(&g, &prm, pose, [m, m], 0.1, &mut sc);
            hits += r.hit as usize;
            pose = r.pose;
            assert!(pose.x <= 0.4, "{pose:?}");
        }
        assert!(hits > 0);
        assert!((pose.x - 0.4).abs() < 1e-8);
        let r = step(&g, &prm, pose, [-m, -m], 0.1, &mut sc);
        assert!(!r.hit);
        assert!(r.pose.x < pose.x - 0.02);
        // Turning in place at contact is free.
        let r = step(&g, &prm, pose, [-m, m], 0.1, &mut sc);
        assert!(!r.hit && r.pose.theta > 0.3);
    }

    #[test]
    fn arc_into_circle() {
        let mut g = Geometry::default();
        g.circles_mut().push(Circle {
            c: [0.3, 0.3],
            r: 0.05,
        });
        g.segments_mut().push(Segment {
            a: [5.0, 5.0],
            b: [5.0, 6.0],
        });
        let prm = p();
        let mut sc = MotionScratch::default();
        let mut pose = Pose::default();
        for _ in 0..200 {
            let r = step(&g, &prm, pose, [3.0, 5.0], 0.1, &mut sc);
            pose = r.pose;
            let d = norm(sub(pose.pos(), [0.3, 0.3])) - 0.05;
            assert!(d >= prm.body_radius - 1e-9, "{d}");
        }
    }
}
