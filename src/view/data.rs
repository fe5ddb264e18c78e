//! The data a viewer page embeds, as JSON (the format is described in `docs/viewer.md`):
//! maps, controllers (expression trees with their conditionals), episodes (per-step pose,
//! wheel commands, laser minimum, goal distance, contact, the scan as base64 millimetres, the
//! branches), and the run or bench sections.

use super::record::{ControllerView, Recording};
use crate::expr::{Expr, ExprKind};
use crate::interp::Branch;
use crate::ir::Operation;
use crate::sim::{Episode, Map};
use crate::syntax::fmt_num;
use serde_json::{json, Value};

/// `x` rounded to `digits` decimals, as a JSON number (`null` if not finite): per-step data
/// needs no more than a tenth of a millimetre, and shorter numbers keep the page small.
pub fn num(x: f64, digits: i32) -> Value {
    if !x.is_finite() {
        return Value::Null;
    }
    let p = 10f64.powi(digits);
    let r = (x * p).round() / p;
    json!(if r == 0.0 { 0.0 } else { r })
}

/// Standard base64 (RFC 4648, with padding), as the page's `atob` decodes it.
pub fn base64(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// A map's geometry: bounds, walls, obstacles, start, goal, the robot's body and laser.
pub fn map_json(m: &Map) -> Value {
    let pts = |v: &[[f64; 2]]| v.iter().flat_map(|p| [p[0], p[1]]).collect::<Vec<f64>>();
    json!({
        "name": m.name,
        "bounds": m.bounds,
        "walls": m.walls,
        "boxes": m.boxes.iter()
            .map(|b| [b.center[0], b.center[1], b.size[0], b.size[1], b.angle])
            .collect::<Vec<_>>(),
        "circles": m.circles.iter()
            .map(|c| [c.center[0], c.center[1], c.radius])
            .collect::<Vec<_>>(),
        "polygons": m.polygons.iter().map(|p| pts(p)).collect::<Vec<_>>(),
        "lines": m.wall_lines.iter().map(|p| pts(p)).collect::<Vec<_>>(),
        "start": [m.start.x, m.start.y, m.start.theta],
        "goal": m.goal,
        "goal_radius": m.goal_radius,
        "body_radius": m.robot.body_radius,
        "laser_offset": m.robot.laser_offset,
    })
}

/// The beams a controller reads as `[first, end)` ranges.
fn beam_ranges(beams: &[bool]) -> Vec<[usize; 2]> {
    let mut out: Vec<[usize; 2]> = Vec::new();
    for (i, &b) in beams.iter().enumerate() {
        match out.last_mut() {
            Some(r) if b && r[1] == i => r[1] = i + 1,
            _ if b => out.push([i, i + 1]),
            _ => {}
        }
    }
    out
}

/// A controller: name, the beams it reads, and its expression as nested nodes
/// `{"t": text, "k": "call" | "input" | "const", "f": frozen, "a": [args], "c": conditional}`
/// where `c` indexes the episode's per-conditional branch records.
pub fn controller_json(v: &ControllerView) -> Value {
    let expr = v.expr.as_ref().map(|e| {
        let mut next = 0;
        node_json(e, v, &mut next)
    });
    json!({
        "name": v.name,
        "beams": beam_ranges(&v.beams),
        "expr": expr,
        "conditionals": v.conditionals.len(),
    })
}

fn node_json(e: &Expr, v: &ControllerView, next: &mut usize) -> Value {
    let id = *next;
    *next += 1;
    let (text, kind, args) = match &e.kind {
        ExprKind::Input { name, .. } => (name.clone(), "input", Vec::new()),
        ExprKind::Const(c) if c.len() == 1 => (fmt_num(c[0]), "const", Vec::new()),
        ExprKind::Const(c) => {
            let parts: Vec<String> = c.iter().map(|x| fmt_num(*x)).collect();
            (format!("[{}]", parts.join(", ")), "const", Vec::new())
        }
        ExprKind::Call { op, args } => (
            op.name().to_string(),
            "call",
            args.iter().map(|a| node_json(a, v, next)).collect(),
        ),
    };
    let mut n = json!({ "t": text, "k": kind, "f": e.frozen });
    if !args.is_empty() {
        n["a"] = Value::Array(args);
    }
    let conditional = matches!(
        e.kind,
        ExprKind::Call {
            op: Operation::IfGreater | Operation::IfGrDelay,
            ..
        }
    );
    if conditional {
        let slot = v.slots.get(id).copied();
        if let Some(c) = v.conditionals.iter().position(|s| Some(*s) == slot) {
            n["c"] = json!(c);
        }
    }
    n
}

/// Whether an episode's laser is embedded (at the recording's stride) or left out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Laser {
    Embedded,
    LeftOut,
}

/// One episode to embed.
pub struct EpisodeData<'a> {
    pub title: String,
    /// Index into the page's maps.
    pub map: usize,
    /// Index into the page's controllers.
    pub controller: usize,
    /// Control period (s).
    pub dt: f64,
    /// The episode, with its trace.
    pub episode: &'a Episode,
    /// What the controller saw and did (a scan per trace row, branches per step).
    pub recording: Option<&'a Recording>,
    /// Whether the recording's scans are embedded.
    pub laser: Laser,
    /// Conditionals of the controller (the stride of `recording.branches`).
    pub conditionals: usize,
}

/// An episode: outcome, per-step series (one entry per trace row: the state at the start of
/// each control step, then the final state), the scan and the branches.
pub fn episode_json(d: &EpisodeData) -> Value {
    let ep = d.episode;
    let rows = ep.trace.as_deref().unwrap_or(&[]);
    let col = |f: &dyn Fn(&crate::sim::TraceRow) -> f64, digits| -> Vec<Value> {
        rows.iter().map(|r| num(f(r), digits)).collect()
    };
    let contact: String = rows
        .iter()
        .map(|r| if r.contact { '1' } else { '0' })
        .collect();
    let stride = d.recording.map_or(1, |r| r.scan_stride.max(1));
    let scan = d
        .recording
        .filter(|r| d.laser == Laser::Embedded && r.scans_cover(rows.len()))
        .map(|r| {
            let bytes: Vec<u8> = r.scans.iter().flat_map(|v| v.to_le_bytes()).collect();
            base64(&bytes)
        });
    let branches = d
        .recording
        .filter(|_| d.conditionals > 0)
        .map(|r| branches_json(&r.branches, d.conditionals));
    json!({
        "title": d.title,
        "map": d.map,
        "controller": d.controller,
        "dt": d.dt,
        "outcome": {
            "reached": ep.reached,
            "time_to_goal": ep.time_to_goal,
            "collisions": ep.collisions,
            "final_distance": num(ep.final_distance, 4),
            "steps": ep.steps,
            "path_length": num(ep.path_length, 4),
            "min_clearance": num(ep.min_clearance, 4),
            "collision_points": ep.collision_points.iter()
                .map(|p| [num(p[0], 4), num(p[1], 4)]).collect::<Vec<_>>(),
            "final_pose": [ep.final_pose.x, ep.final_pose.y, ep.final_pose.theta],
        },
        "x": col(&|r| r.x, 4),
        "y": col(&|r| r.y, 4),
        "theta": col(&|r| r.theta, 4),
        "wheel_l": col(&|r| r.wheel_l, 3),
        "wheel_r": col(&|r| r.wheel_r, 3),
        "laser_min": col(&|r| r.laser_min, 3),
        "goal_dist": col(&|r| r.goal_dist, 3),
        "contact": contact,
        "scan": scan,
        "scan_stride": stride,
        "branches": branches,
    })
}

/// Per conditional: `then` as a string of 0/1 per step; for an ifGrDelay also `start` (0/1:
/// a manoeuvre began that step) and `hold` (the steps of the manoeuvre still to come after
/// the step; -1: it never ends).
fn branches_json(all: &[Branch], n: usize) -> Value {
    let steps = all.len() / n;
    if steps == 0 {
        return Value::Null;
    }
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let at = |s: usize| all[s * n + k];
        let bit = |b: bool| if b { '1' } else { '0' };
        let then: String = (0..steps)
            .map(|s| match at(s) {
                Branch::IfGreater { then } | Branch::IfGrDelay { then, .. } => bit(then),
            })
            .collect();
        let v = match at(0) {
            Branch::IfGreater { .. } => json!({ "kind": "ifGreater", "then": then }),
            Branch::IfGrDelay { .. } => {
                let mut start = String::with_capacity(steps);
                let mut hold = Vec::with_capacity(steps);
                for s in 0..steps {
                    if let Branch::IfGrDelay {
                        started, hold: h, ..
                    } = at(s)
                    {
                        start.push(bit(started));
                        // A whole number of steps (the timer counts them), or -1 for a
                        // manoeuvre that never ends.
                        hold.push(if h.is_finite() {
                            json!(h as u64)
                        } else {
                            json!(-1)
                        });
                    }
                }
                json!({ "kind": "ifGrDelay", "then": then, "start": start, "hold": hold })
            }
        };
        out.push(v);
    }
    Value::Array(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(raw.as_bytes()), enc);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
    }

    #[test]
    fn ranges_and_numbers() {
        let mut b = vec![false; 10];
        b[2..5].fill(true);
        b[9] = true;
        assert_eq!(beam_ranges(&b), vec![[2, 5], [9, 10]]);
        assert_eq!(num(1.23456, 3), json!(1.235));
        assert_eq!(num(-0.00001, 3), json!(0.0));
        assert_eq!(num(f64::NAN, 3), Value::Null);
    }
}
