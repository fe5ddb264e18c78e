//! The data a viewer page embeds, as typed records serialized to JSON (the format is
//! described in `docs/viewer.md`): maps, controllers (expression trees with their
//! conditionals), episodes (per-step pose, wheel commands, laser minimum, goal distance,
//! contact, the scan as base64 millimetres, the branches); the run and bench sections'
//! records are in `sections.rs`. Each record declares its fields in the sorted order of
//! their JSON keys, the order pages were written in when they were built as
//! `serde_json::Value`s, so the pages stay the same byte for byte.

use super::record::{ControllerView, Recording};
use crate::expr::{Expr, ExprKind};
use crate::interp::Branch;
use crate::ir::Operation;
use crate::sim::geom::P2;
use crate::sim::{Episode, Map};
use crate::syntax::fmt_num;
use serde::Serialize;

/// `x` rounded to `digits` decimals, as a JSON number (`None`, written `null`, if not
/// finite): per-step data needs no more than a tenth of a millimetre, and shorter numbers
/// keep the page small.
pub fn num(x: f64, digits: i32) -> Option<f64> {
    if !x.is_finite() {
        return None;
    }
    let p = 10f64.powi(digits);
    let r = (x * p).round() / p;
    Some(if r == 0.0 { 0.0 } else { r })
}

/// Standard base64 (RFC 4648, with padding), as the page's `atob` decodes it.
pub fn base64(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// A map's geometry (`maps[i]`).
#[derive(Clone, Debug, Serialize)]
pub struct MapRecord {
    /// The robot's body radius (m).
    pub body_radius: f64,
    /// `[x_min, y_min, x_max, y_max]`.
    pub bounds: [f64; 4],
    /// Rotated rectangles, `[cx, cy, w, h, angle]`.
    pub boxes: Vec<[f64; 5]>,
    /// Discs, `[cx, cy, r]`.
    pub circles: Vec<[f64; 3]>,
    pub goal: P2,
    pub goal_radius: f64,
    /// Where the laser sits on the robot, `[forward, left]` (m).
    pub laser_offset: [f64; 2],
    /// Open wall polylines, flat `[x0, y0, x1, y1, ...]`.
    pub lines: Vec<Vec<f64>>,
    pub name: String,
    /// Closed polygons, flat `[x0, y0, x1, y1, ...]`.
    pub polygons: Vec<Vec<f64>>,
    /// The start pose, `[x, y, theta]`.
    pub start: [f64; 3],
    /// Whether the bounds are walls.
    pub walls: bool,
}

impl MapRecord {
    pub fn of(m: &Map) -> MapRecord {
        let flat = |v: &[P2]| v.iter().flat_map(|p| [p[0], p[1]]).collect::<Vec<f64>>();
        MapRecord {
            body_radius: m.robot.body_radius,
            bounds: m.bounds,
            boxes: m
                .boxes
                .iter()
                .map(|b| [b.center[0], b.center[1], b.size[0], b.size[1], b.angle])
                .collect(),
            circles: m
                .circles
                .iter()
                .map(|c| [c.center[0], c.center[1], c.radius])
                .collect(),
            goal: m.goal,
            goal_radius: m.goal_radius,
            laser_offset: m.robot.laser_offset,
            lines: m.wall_lines.iter().map(|p| flat(p)).collect(),
            name: m.name.clone(),
            polygons: m.polygons.iter().map(|p| flat(p)).collect(),
            start: [m.start.x, m.start.y, m.start.theta],
            walls: m.walls,
        }
    }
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

/// A controller (`controllers[i]`): its name, the beams it reads, its expression.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerRecord {
    /// The scan beams it reads, as `[first, end)` ranges.
    pub beams: Vec<[usize; 2]>,
    /// How many conditionals its expression has (the length of an episode's `branches`).
    pub conditionals: usize,
    /// The expression (`null` for a controller that is not a tree).
    pub expr: Option<Node>,
    pub name: String,
}

/// A node of a controller's expression.
#[derive(Clone, Debug, Serialize)]
pub struct Node {
    /// The arguments of a call (the key is left out when there are none).
    #[serde(rename = "a", skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<Node>,
    /// For a conditional, its index in an episode's `branches` (left out otherwise).
    #[serde(rename = "c", skip_serializing_if = "Option::is_none")]
    pub conditional: Option<usize>,
    /// Whether the node is a frozen template part.
    #[serde(rename = "f")]
    pub frozen: bool,
    #[serde(rename = "k")]
    pub kind: NodeKind,
    /// The operation's name, the input's name, or the constant as written in a tree file.
    #[serde(rename = "t")]
    pub text: String,
}

/// What a [`Node`] is: `"call"`, `"input"` or `"const"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum NodeKind {
    Call,
    Input,
    Const,
}

impl ControllerRecord {
    pub fn of(v: &ControllerView) -> ControllerRecord {
        let expr = v.expr.as_ref().map(|e| {
            let mut next = 0;
            Node::of(e, v, &mut next)
        });
        ControllerRecord {
            beams: beam_ranges(&v.beams),
            conditionals: v.conditionals.len(),
            expr,
            name: v.name.clone(),
        }
    }
}

impl Node {
    /// The node of `e`, the `*next`-th in pre-order (its slot in `v`).
    fn of(e: &Expr, v: &ControllerView, next: &mut usize) -> Node {
        let id = *next;
        *next += 1;
        let (text, kind, args) = match &e.kind {
            ExprKind::Input { name, .. } => (name.clone(), NodeKind::Input, Vec::new()),
            ExprKind::Const(c) if c.len() == 1 => (fmt_num(c[0]), NodeKind::Const, Vec::new()),
            ExprKind::Const(c) => {
                let parts: Vec<String> = c.iter().map(|x| fmt_num(*x)).collect();
                (
                    format!("[{}]", parts.join(", ")),
                    NodeKind::Const,
                    Vec::new(),
                )
            }
            ExprKind::Call { op, args } => (
                op.name().to_string(),
                NodeKind::Call,
                args.iter().map(|a| Node::of(a, v, next)).collect(),
            ),
        };
        let is_conditional = matches!(
            e.kind,
            ExprKind::Call {
                op: Operation::IfGreater | Operation::IfGrDelay,
                ..
            }
        );
        let conditional = if is_conditional {
            let slot = v.slots.get(id).copied();
            v.conditionals.iter().position(|s| Some(*s) == slot)
        } else {
            None
        };
        Node {
            args,
            conditional,
            frozen: e.frozen,
            kind,
            text,
        }
    }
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

/// An episode (`episodes[i]`): outcome, per-step series (one entry per trace row: the state
/// at the start of each control step, then the final state; `null` where not finite), the
/// scan and the branches.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeRecord {
    /// Per conditional of the controller (`null` for none, or no steps).
    pub branches: Option<Vec<BranchRecord>>,
    /// Per row, `1` where the robot touches an obstacle, else `0`.
    pub contact: String,
    /// Index into the page's controllers.
    pub controller: usize,
    /// Control period (s).
    pub dt: f64,
    /// Distance to the goal (m, 3 decimals).
    pub goal_dist: Vec<Option<f64>>,
    /// The shortest beam (m, 3 decimals).
    pub laser_min: Vec<Option<f64>>,
    /// Index into the page's maps.
    pub map: usize,
    pub outcome: OutcomeRecord,
    /// Base64 of little-endian `u16` millimetres, every beam, for every `scan_stride`-th row
    /// (`null` when left out).
    pub scan: Option<String>,
    pub scan_stride: usize,
    /// Heading (rad, 4 decimals).
    pub theta: Vec<Option<f64>>,
    pub title: String,
    /// Wheel speeds executed (rad/s, 3 decimals).
    pub wheel_l: Vec<Option<f64>>,
    pub wheel_r: Vec<Option<f64>>,
    /// Under noise, the wheel speeds commanded (rad/s, 3 decimals), which latency and wheel
    /// noise made into `wheel_l` and `wheel_r`; left out in the exact simulator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cmd_l: Option<Vec<Option<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cmd_r: Option<Vec<Option<f64>>>,
    /// Position (m, 4 decimals).
    pub x: Vec<Option<f64>>,
    pub y: Vec<Option<f64>>,
}

/// How an episode ended.
#[derive(Clone, Debug, Serialize)]
pub struct OutcomeRecord {
    /// Where the body touched an obstacle, `[x, y]` (4 decimals).
    pub collision_points: Vec<[Option<f64>; 2]>,
    /// Collision events.
    pub collisions: u32,
    /// Distance to the goal at the end (m).
    pub final_distance: Option<f64>,
    /// `[x, y, theta]` at the end.
    pub final_pose: [f64; 3],
    /// The smallest distance between the body and an obstacle (m).
    pub min_clearance: Option<f64>,
    pub path_length: Option<f64>,
    pub reached: bool,
    /// Control steps run.
    pub steps: u32,
    /// Seconds to the goal (`null` if not reached).
    pub time_to_goal: Option<f64>,
}

/// The branch one conditional took at each step, a character per step.
#[derive(Clone, Debug, Serialize)]
pub struct BranchRecord {
    /// ifGrDelay only: the steps of the manoeuvre still to come after the step (-1: it never
    /// ends).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<Vec<i64>>,
    pub kind: BranchKind,
    /// ifGrDelay only: `1` where a manoeuvre began that step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// `1` where the then-branch was taken.
    pub then: String,
}

/// Which conditional a [`BranchRecord`] is of: `"ifGreater"` or `"ifGrDelay"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum BranchKind {
    IfGreater,
    IfGrDelay,
}

impl EpisodeRecord {
    pub fn of(d: &EpisodeData) -> EpisodeRecord {
        let ep = d.episode;
        let rows = ep.trace.as_deref().unwrap_or(&[]);
        let noisy = rows.iter().any(|r| r.commanded.is_some());
        let col = |f: &dyn Fn(&crate::sim::TraceRow) -> f64, digits| -> Vec<Option<f64>> {
            rows.iter().map(|r| num(f(r), digits)).collect()
        };
        let scan = d
            .recording
            .filter(|r| d.laser == Laser::Embedded && r.scans_cover(rows.len()))
            .map(|r| {
                let bytes: Vec<u8> = r.scans.iter().flat_map(|v| v.to_le_bytes()).collect();
                base64(&bytes)
            });
        EpisodeRecord {
            branches: d
                .recording
                .filter(|_| d.conditionals > 0)
                .and_then(|r| branch_records(&r.branches, d.conditionals)),
            contact: rows
                .iter()
                .map(|r| if r.contact { '1' } else { '0' })
                .collect(),
            controller: d.controller,
            dt: d.dt,
            goal_dist: col(&|r| r.goal_dist, 3),
            laser_min: col(&|r| r.laser_min, 3),
            map: d.map,
            outcome: OutcomeRecord::of(ep),
            scan,
            scan_stride: d.recording.map_or(1, |r| r.scan_stride.max(1)),
            theta: col(&|r| r.theta, 4),
            title: d.title.clone(),
            wheel_l: col(&|r| r.wheel_l, 3),
            wheel_r: col(&|r| r.wheel_r, 3),
            cmd_l: noisy.then(|| col(&|r| r.commanded.map_or(f64::NAN, |c| c[0]), 3)),
            cmd_r: noisy.then(|| col(&|r| r.commanded.map_or(f64::NAN, |c| c[1]), 3)),
            x: col(&|r| r.x, 4),
            y: col(&|r| r.y, 4),
        }
    }
}

impl OutcomeRecord {
    fn of(ep: &Episode) -> OutcomeRecord {
        OutcomeRecord {
            collision_points: ep
                .collision_points
                .iter()
                .map(|p| [num(p[0], 4), num(p[1], 4)])
                .collect(),
            collisions: ep.collisions,
            final_distance: num(ep.final_distance, 4),
            final_pose: [ep.final_pose.x, ep.final_pose.y, ep.final_pose.theta],
            min_clearance: num(ep.min_clearance, 4),
            path_length: num(ep.path_length, 4),
            reached: ep.reached,
            steps: ep.steps,
            time_to_goal: ep.time_to_goal,
        }
    }
}

/// Per conditional (`n` of them, interleaved in `all` step by step): `then`, and for an
/// ifGrDelay also `start` and `hold`; `None` for no steps.
fn branch_records(all: &[Branch], n: usize) -> Option<Vec<BranchRecord>> {
    let steps = all.len() / n;
    if steps == 0 {
        return None;
    }
    let bit = |b: bool| if b { '1' } else { '0' };
    let record = |k: usize| {
        let at = |s: usize| all[s * n + k];
        let then: String = (0..steps)
            .map(|s| match at(s) {
                Branch::IfGreater { then } | Branch::IfGrDelay { then, .. } => bit(then),
            })
            .collect();
        if let Branch::IfGreater { .. } = at(0) {
            return BranchRecord {
                hold: None,
                kind: BranchKind::IfGreater,
                start: None,
                then,
            };
        }
        let mut start = String::with_capacity(steps);
        let mut hold = Vec::with_capacity(steps);
        for s in 0..steps {
            if let Branch::IfGrDelay {
                started, hold: h, ..
            } = at(s)
            {
                start.push(bit(started));
                // A whole number of steps (the timer counts them), or -1 for a manoeuvre
                // that never ends.
                hold.push(if h.is_finite() { h.max(0.0) as i64 } else { -1 });
            }
        }
        BranchRecord {
            hold: Some(hold),
            kind: BranchKind::IfGrDelay,
            start: Some(start),
            then,
        }
    };
    Some((0..n).map(record).collect())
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
        assert_eq!(num(1.23456, 3), Some(1.235));
        assert_eq!(num(-0.00001, 3).map(f64::to_bits), Some(0.0f64.to_bits()));
        assert_eq!(num(f64::NAN, 3), None);
    }
}
