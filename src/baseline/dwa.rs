//! The Dynamic Window Approach (Fox, Burgard & Thrun 1997) as a laser-only controller, scored
//! in the manner of ROS's DWB local planner.
//!
//! Each control step:
//! 1. **Laser points.** Every `beam_stride`-th return becomes a point in the robot frame, once.
//! 2. **Local goal.** DWB follows a global plan; with no map, the plan is replaced by the scan's
//!    free direction closest to the goal, exactly the reactive controller's rule: a direction is
//!    free when no laser point lies in the body-wide corridor (`body_radius + corridor_margin`
//!    half-width) of length `look` along it; the goal's own direction is used when free, else
//!    the free direction minimising `|angle − goal angle| + hysteresis·|angle − previous choice|`.
//!    The local goal is the point at `min(look, goal distance)` along that direction. This is
//!    what lets a window-limited, short-horizon planner leave a room through a door.
//! 3. **Dynamic window.** The current velocity `(v₀, ω₀)` is the previous command, read from the
//!    `wheels` input (in1 is the command after the output rule; the simulator has no drive
//!    dynamics). The window is `[v₀ − a_v·dt, v₀ + a_v·dt] × [ω₀ − a_ω·dt, ω₀ + a_ω·dt]`, cut to
//!    the speed limits; a `v_samples × w_samples` grid of it is sampled, and a sample whose wheel
//!    speeds would exceed the robot's maximum is dropped.
//! 4. **Prediction.** Each sample is held for `horizon` seconds: an exact circular arc (judged
//!    only up to the goal, but at least over the braking distance).
//! 5. **Clearance.** The smallest distance from the arc swept by the robot's centre to the laser
//!    points, minus the body radius, computed exactly per point (no grid). A sample is
//!    admissible when it stays above `safety_margin` (or, when the robot is already closer than
//!    that, when it does not bring it closer).
//! 6. **Score.** The admissible sample with the largest weighted sum of
//!    heading = 1 − |bearing of the local goal from the arc's end pose| / π,
//!    progress = (decrease of the distance to the local goal) / (v_max · horizon),
//!    clearance = min(clearance / clearance_cap, 1) and speed = v / v_max is commanded. If none
//!    is admissible the robot stops and turns in place toward the local goal (DWB's rotate
//!    recovery), ignoring the acceleration limits once.
//!
//! The controller sees no map: only the controller inputs, like an evolved controller. It is
//! deterministic (no randomness, a fixed evaluation order, ties go to the first sample).

use crate::inputs::{GOAL_XYZ, LASER_RANGE, SCAN, SCAN_BEAMS, WHEELS};
use crate::sim::geom::P2;
use crate::sim::laser::{beam_angle, BEAM_STEP, HALF_FOV};
use crate::sim::motion::{integrate, Pose};
use crate::sim::{Controller, RobotParams};
use std::f64::consts::{PI, TAU};

mod params;

pub use params::DwaParams;

/// Points up to this far (m) behind the robot still block a corridor (as in the reactive
/// controller): an obstacle touching the body's rear edge blocks a turn toward it.
const BEHIND: f64 = 0.02;

/// A laser point in the robot frame with its polar coordinates about the robot's centre and
/// the directions whose local-goal corridor it blocks (see [`DwaController::blocked_band`]).
#[derive(Debug, Clone, Copy)]
struct Point {
    p: P2,
    r: f64,
    angle: f64,
    band: Option<(f64, f64)>,
}

/// The Dynamic Window Approach controller (see the module documentation).
#[derive(Debug, Clone)]
pub struct DwaController {
    robot: RobotParams,
    /// The tuning; may be changed between episodes.
    pub params: DwaParams,
    out: [f64; 2],
    dirs: Vec<P2>,
    pts: Vec<Point>,
    mask: Vec<bool>,
    /// Difference array of blocked candidate directions (one per `beam_stride` beams).
    blocked: Vec<i32>,
    prev_dir: Option<f64>,
}

/// The best sample of one step.
#[derive(Debug, Clone, Copy)]
struct Choice {
    v: f64,
    w: f64,
    score: f64,
}

impl DwaController {
    /// A controller for a robot with `robot` parameters and the default tuning.
    pub fn new(robot: &RobotParams) -> Self {
        Self::with_params(robot, DwaParams::default())
    }

    /// A controller for a robot with `robot` parameters and the tuning `params`.
    pub fn with_params(robot: &RobotParams, params: DwaParams) -> Self {
        let stride = params.beam_stride.max(1);
        DwaController {
            robot: *robot,
            params,
            out: [0.0; 2],
            dirs: (0..SCAN_BEAMS)
                .map(|i| {
                    let (s, c) = beam_angle(i).sin_cos();
                    [c, s]
                })
                .collect(),
            pts: Vec::with_capacity(SCAN_BEAMS),
            mask: (0..SCAN_BEAMS).map(|i| i % stride == 0).collect(),
            blocked: Vec::new(),
            prev_dir: None,
        }
    }

    fn stride(&self) -> usize {
        self.params.beam_stride.max(1)
    }

    /// Largest forward speed (m/s) after `max_speed`.
    fn v_max(&self) -> f64 {
        (self.robot.max_linear_speed() * self.params.max_speed).max(0.0)
    }

    /// Half-width of the local goal corridor.
    fn corridor(&self) -> f64 {
        self.robot.body_radius + self.params.corridor_margin.max(0.0)
    }

    /// Laser points within `reach` of the centre, nearest first, with their blocked bands for
    /// a corridor of half-width `rc` and length `look`.
    fn collect_points(&mut self, scan: &[f64], reach: f64, rc: f64, look: f64) {
        let off = self.robot.laser_offset;
        self.pts.clear();
        for j in (0..SCAN_BEAMS).step_by(self.stride()) {
            let range = scan[j];
            // A beam without a return reads LASER_RANGE; NaN ranges are ignored.
            if range.is_nan() || range >= LASER_RANGE {
                continue;
            }
            let d = self.dirs[j];
            let range = range.max(0.0);
            let p = [off[0] + range * d[0], off[1] + range * d[1]];
            let r = len2(p[0], p[1]).sqrt();
            if r <= reach {
                let angle = if off == [0.0, 0.0] {
                    beam_angle(j)
                } else {
                    p[1].atan2(p[0])
                };
                let band = Self::blocked_band(r, rc, look);
                self.pts.push(Point { p, r, angle, band });
            }
        }
        // Ties broken by position, so the order (and thus the result) never depends on the
        // sort's stability.
        self.pts.sort_unstable_by(|a, b| {
            a.r.total_cmp(&b.r)
                .then(a.p[0].total_cmp(&b.p[0]))
                .then(a.p[1].total_cmp(&b.p[1]))
        });
    }

    /// The intervals of directions (relative angle to the point, `|δ|` in `[lo, hi)`) whose
    /// corridor of half-width `rc` and length `look` the point at distance `r` blocks.
    fn blocked_band(r: f64, rc: f64, look: f64) -> Option<(f64, f64)> {
        if r <= rc {
            // Inside the corridor's width: blocks every direction it is not behind.
            let c = if r > 0.0 {
                (-BEHIND / r).max(-1.0)
            } else {
                -1.0
            };
            Some((0.0, c.acos()))
        } else if r < look {
            Some((0.0, (rc / r).asin()))
        } else if r * r < look * look + rc * rc {
            Some(((look / r).acos(), (rc / r).asin()))
        } else {
            None
        }
    }

    /// Whether the corridor toward `a` (relative to the heading) is free.
    fn direction_free(&self, a: f64) -> bool {
        self.pts.iter().all(|q| match q.band {
            Some((lo, hi)) => {
                let d = wrap(a - q.angle).abs();
                !(d >= lo && d < hi)
            }
            None => true,
        })
    }

    /// The corridor length of the local goal test: `look`, shortened near the goal.
    fn look(&self, inputs: &[f64]) -> f64 {
        let gd = inputs[GOAL_XYZ].hypot(inputs[GOAL_XYZ + 1]);
        let rc = self.corridor();
        self.params.look.min(gd + rc).max(rc + 0.05)
    }

    /// The local goal (robot frame), with the points collected for corridor length `look`;
    /// see the module documentation.
    fn local_goal(&mut self, inputs: &[f64], dt: f64, look: f64) -> P2 {
        let p = self.params;
        let g = [inputs[GOAL_XYZ], inputs[GOAL_XYZ + 1]];
        let gd = g[0].hypot(g[1]);
        let ga = g[1].atan2(g[0]);
        // The previous choice, rotated by the turn commanded since (in1 holds that command).
        let (_, w0) = self
            .robot
            .body_velocity([inputs[WHEELS], inputs[WHEELS + 1]]);
        let prev = self
            .prev_dir
            .map(|d| d - finite_or_zero(w0) * dt)
            .filter(|d| d.is_finite());
        if !(gd.is_finite() && ga.is_finite()) {
            self.prev_dir = None;
            return [0.0, 0.0];
        }
        if self.direction_free(ga) {
            self.prev_dir = Some(ga);
            return g;
        }
        // Candidate directions: every stride-th beam angle. Mark the blocked ones with a
        // difference array over the candidate index, one interval (or two, wrapped) per point.
        let step = BEAM_STEP * self.stride() as f64;
        let n = (SCAN_BEAMS - 1) / self.stride() + 1;
        self.blocked.clear();
        self.blocked.resize(n + 1, 0);
        for q in &self.pts {
            let Some((lo, hi)) = q.band else {
                continue;
            };
            // Directions a with lo ≤ |a − angle| < hi: up to two bands each side, wrapped.
            for (a0, a1) in [(q.angle + lo, q.angle + hi), (q.angle - hi, q.angle - lo)] {
                for k in [-1.0, 0.0, 1.0] {
                    mark(&mut self.blocked, a0 + k * TAU, a1 + k * TAU, step, n);
                }
            }
        }
        let mut best: Option<(f64, f64)> = None;
        let mut depth = 0;
        for i in 0..n {
            depth += self.blocked[i];
            if depth > 0 {
                continue;
            }
            let a = HALF_FOV - i as f64 * step;
            let cost = (a - ga).abs() + prev.map_or(0.0, |d| p.hysteresis * (a - d).abs());
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, a));
            }
        }
        match best {
            Some((_, a)) => {
                self.prev_dir = Some(a);
                let l = look.min(gd);
                [l * a.cos(), l * a.sin()]
            }
            None => {
                // Boxed in: aim at the more open half of the scan, to turn toward it.
                self.prev_dir = None;
                let scan = &inputs[SCAN..SCAN + SCAN_BEAMS];
                let left: f64 = scan[..SCAN_BEAMS / 2]
                    .iter()
                    .map(|x| finite_or_zero(*x))
                    .sum();
                let right: f64 = scan[SCAN_BEAMS / 2..]
                    .iter()
                    .map(|x| finite_or_zero(*x))
                    .sum();
                let a = if left >= right { HALF_FOV } else { -HALF_FOV };
                [look * a.cos(), look * a.sin()]
            }
        }
    }

    /// The smallest distance from the centre's path (`v`, `w` held for `t` s from the origin,
    /// heading +x) to the laser points, or `cap` if every point is at least `cap` away; returns
    /// early with a value below `reject` as soon as one point is closer than that.
    fn arc_distance(&self, v: f64, w: f64, t: f64, end: P2, cap: f64, reject: f64) -> f64 {
        let len = v.abs() * t;
        // A sweep of at most π is a minor arc: it lies in the disc whose diameter is its chord
        // (Thales), a much tighter bound than the disc of radius `len` about the start.
        let (mid, half) = if (w * t).abs() <= PI {
            (
                [0.5 * end[0], 0.5 * end[1]],
                0.5 * len2(end[0], end[1]).sqrt(),
            )
        } else {
            ([0.0, 0.0], len)
        };
        let mut best = cap;
        for q in &self.pts {
            // Sorted by distance: no later point can be closer to the path than r − len.
            if q.r - len >= best {
                break;
            }
            let (dx, dy) = (q.p[0] - mid[0], q.p[1] - mid[1]);
            let reach = best + half + 1e-9;
            if dx * dx + dy * dy >= reach * reach {
                continue;
            }
            let d = point_arc_distance(q.p, v, w, t, end);
            if d < best {
                best = d;
                if best < reject {
                    return best;
                }
            }
        }
        best
    }

    /// The best admissible sample of the dynamic window toward the local goal `target`.
    fn choose(&self, inputs: &[f64], dt: f64, target: P2) -> Option<Choice> {
        let p = &self.params;
        let rb = self.robot.body_radius;
        let (v0, w0) = self
            .robot
            .body_velocity([inputs[WHEELS], inputs[WHEELS + 1]]);
        let (v0, w0) = (finite_or_zero(v0), finite_or_zero(w0));
        let v_max = self.v_max();
        let v_min = p.min_speed.clamp(-v_max, v_max);
        let w_max = p.max_yaw_rate.abs();
        let span = |x0: f64, acc: f64, lo: f64, hi: f64| {
            let a = acc.abs() * dt;
            ((x0 - a).clamp(lo, hi), (x0 + a).clamp(lo, hi))
        };
        let (vlo, vhi) = span(v0, p.acc_lim_v, v_min, v_max);
        let (wlo, whi) = span(w0, p.acc_lim_w, -w_max, w_max);
        let goal = [inputs[GOAL_XYZ], inputs[GOAL_XYZ + 1]];
        let gd = finite_or_zero(goal[0].hypot(goal[1]));
        let td = target[0].hypot(target[1]);
        let horizon = p.horizon.max(dt);
        let cap = rb + p.clearance_cap.max(p.safety_margin).max(0.0);
        // The current clearance: if the robot is already closer than the margin, a sample is
        // still admissible when it does not bring it closer (up to 1 mm).
        let d0 = self.pts.first().map_or(f64::INFINITY, |q| q.r);
        let reject = (rb + p.safety_margin).min(d0 - 1e-3);
        let wheel_limit = self.robot.max_wheel_speed * (1.0 + 1e-12);
        let half_axle = 0.5 * self.robot.axle_length;
        let norm = if v_max > 0.0 {
            1.0 / (v_max * horizon)
        } else {
            0.0
        };
        let mut best: Option<Choice> = None;
        let nv = p.v_samples.max(1);
        let nw = p.w_samples.max(1);
        for i in 0..nv {
            let v = lerp(vlo, vhi, i, nv);
            for k in 0..nw {
                let w = lerp(wlo, whi, k, nw);
                let wl = (v - w * half_axle) / self.robot.wheel_radius;
                let wr = (v + w * half_axle) / self.robot.wheel_radius;
                if wl.abs().max(wr.abs()) > wheel_limit {
                    continue;
                }
                // Judge the arc only up to the goal (the episode ends there), but always at
                // least as far as the robot needs to brake.
                let va = v.abs();
                let t_eval = if va > 0.0 {
                    horizon.min(gd / va)
                } else {
                    horizon
                };
                let t_brake = if p.acc_lim_v.abs() > 0.0 {
                    va / p.acc_lim_v.abs() + dt
                } else {
                    horizon
                };
                let t_clear = horizon.min(t_eval.max(t_brake));
                let end_c = integrate(Pose::default(), v, w, t_clear);
                let d = self.arc_distance(v, w, t_clear, [end_c.x, end_c.y], cap, reject);
                if d < reject {
                    continue;
                }
                let e = integrate(Pose::default(), v, w, t_eval);
                let (tx, ty) = (target[0] - e.x, target[1] - e.y);
                let bearing = wrap(ty.atan2(tx) - e.theta);
                let heading = 1.0 - bearing.abs() / PI;
                let progress = (td - tx.hypot(ty)) * norm;
                let clearance = ((d - rb) / p.clearance_cap.max(1e-9)).clamp(0.0, 1.0);
                let speed = if v_max > 0.0 { v / v_max } else { 0.0 };
                let score = p.heading_weight * heading
                    + p.progress_weight * progress
                    + p.clearance_weight * clearance
                    + p.speed_weight * speed;
                if best.is_none_or(|b| score > b.score) {
                    best = Some(Choice { v, w, score });
                }
            }
        }
        best
    }
}

impl Controller for DwaController {
    fn reset(&mut self) {
        self.out = [0.0; 2];
        self.prev_dir = None;
    }

    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        let p = self.params;
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.1 };
        let rc = self.corridor();
        let look = self.look(inputs);
        let reach = (self.v_max() * p.horizon.max(0.0)
            + self.robot.body_radius
            + p.clearance_cap.max(p.safety_margin).max(0.0))
        .max(look.hypot(rc));
        self.collect_points(&inputs[SCAN..SCAN + SCAN_BEAMS], reach, rc, look);
        let target = self.local_goal(inputs, dt, look);
        let (v, w) = match self.choose(inputs, dt, target) {
            Some(c) => (c.v, c.w),
            None => {
                let s = if target[1] >= 0.0 { 1.0 } else { -1.0 };
                (0.0, s * p.recovery_yaw_rate.abs().min(p.max_yaw_rate.abs()))
            }
        };
        self.out = super::wheels_for(&self.robot, v, w);
        &self.out
    }

    fn beams_needed(&self) -> Option<&[bool]> {
        Some(&self.mask)
    }
}

/// Adds the candidate directions with angle in `[a0, a1)` to the difference array `d` of `n`
/// candidates at angles `HALF_FOV − i·step`.
fn mark(d: &mut [i32], a0: f64, a1: f64, step: f64, n: usize) {
    if a1.is_nan() || a0.is_nan() || a1 <= a0 || a1 < -HALF_FOV - step || a0 > HALF_FOV + step {
        return;
    }
    // a = HALF_FOV − i·step ∈ [a0, a1)  ⇔  i ∈ ((HALF_FOV − a1)/step, (HALF_FOV − a0)/step].
    let lo = ((HALF_FOV - a1) / step).floor() + 1.0;
    let hi = ((HALF_FOV - a0) / step).floor();
    let lo = lo.max(0.0);
    let hi = hi.min((n - 1) as f64);
    if lo > hi {
        return;
    }
    d[lo as usize] += 1;
    d[hi as usize + 1] -= 1;
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// Sample `i` of `n` evenly from `lo` to `hi` (the midpoint when `n = 1`).
fn lerp(lo: f64, hi: f64, i: usize, n: usize) -> f64 {
    if n <= 1 {
        0.5 * (lo + hi)
    } else {
        lo + (hi - lo) * (i as f64 / (n - 1) as f64)
    }
}

/// An angle wrapped to (−π, π].
fn wrap(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// Exact distance from point `q` to the path of a centre starting at the origin with heading +x
/// and driving forward speed `v`, yaw rate `w` for `t` seconds, ending at `end`.
///
/// The path is a circular arc about the instantaneous centre of rotation `(0, v/w)`; the distance
/// is the radial one when `q` lies in the arc's angular sector, else the nearer end point's.
pub(crate) fn point_arc_distance(q: P2, v: f64, w: f64, t: f64, end: P2) -> f64 {
    let d_start = || len2(q[0], q[1]).sqrt();
    if v == 0.0 || t <= 0.0 {
        return d_start();
    }
    let phi = w * t;
    if phi.abs() < 1e-9 {
        // Straight: the segment from the origin to `end`.
        let l2 = end[0] * end[0] + end[1] * end[1];
        let s = ((q[0] * end[0] + q[1] * end[1]) / l2).clamp(0.0, 1.0);
        return len2(q[0] - s * end[0], q[1] - s * end[1]).sqrt();
    }
    let r = v / w;
    // Vectors from the centre of rotation to the start, the end and `q`.
    let u0 = [0.0, -r];
    let u1 = [end[0], end[1] - r];
    let qc = [q[0], q[1] - r];
    let s = w.signum();
    let c0 = s * (u0[0] * qc[1] - u0[1] * qc[0]);
    let c1 = s * (qc[0] * u1[1] - qc[1] * u1[0]);
    let sweep = phi.abs();
    let in_sector = if sweep >= TAU {
        true
    } else if sweep <= PI {
        c0 >= 0.0 && c1 >= 0.0
    } else {
        !(c0 < 0.0 && c1 < 0.0)
    };
    if in_sector {
        // | |qc| − |r| |, without the cancellation of a large radius:
        // |qc|² − r² = x² + y² − 2·y·r.
        let num = q[0] * q[0] + q[1] * q[1] - 2.0 * q[1] * r;
        (num / (len2(qc[0], qc[1]).sqrt() + r.abs())).abs()
    } else {
        len2(q[0], q[1])
            .min(len2(q[0] - end[0], q[1] - end[1]))
            .sqrt()
    }
}

/// `x² + y²`: `hypot` without its overflow guard, which these robot-sized values never need
/// and which costs most of the clearance computation.
#[inline]
fn len2(x: f64, y: f64) -> f64 {
    x * x + y * y
}

#[cfg(test)]
mod tests;
