//! Episodes: the control loop at 10 Hz (sense → controller → output rule → motion), the episode
//! metrics, traces (and their CSV), and a constant controller for tests (the reactive and DWA
//! baselines live in `baseline`).

use super::geom::{Geometry, Indexing, P2};
use super::laser::{sensor_position, Laser};
use super::map::{write_atomic, Map, MapError};
use super::motion::{centre_distance, step, MotionScratch, Pose, StepResult, CONTACT_EPS};
use super::noise::{EpisodeNoise, NoiseDraw};
use super::robot::{wheels_from_output, RobotParams};
use crate::inputs::{self, INPUT_LEN, LASER_RANGE, SCAN, SCAN_BEAMS, WHEELS};
use crate::syntax::fmt_num;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

mod stepper;
pub use stepper::{StepReport, Stepper};

/// A robot controller: called once per control period with the Table 3 input buffer.
pub trait Controller {
    /// Resets internal state (delays, memories) before an episode.
    fn reset(&mut self);
    /// One control step: raw output vector (any length; the output rule maps it to wheels).
    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64];
    /// Beams the controller can ever read; default all.
    fn beams_needed(&self) -> Option<&[bool]> {
        None
    }
    /// Whether the output is a function of this step's inputs alone (no state carried from
    /// step to step, such as ifGrDelay timers): then a step whose inputs repeat the previous
    /// step's repeats its output, and an episode that reaches such a fixed point is finished
    /// without calling the controller again. Default false.
    fn stateless(&self) -> bool {
        false
    }
    /// Why the controller could not do its job (an external process that died), if it
    /// failed; an episode it failed in says nothing about it.
    fn failure(&self) -> Option<String> {
        None
    }
}

/// Episode settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeConfig {
    /// Simulated duration (s); the episode ends earlier at the goal.
    pub time_limit: f64,
    /// Control period (s).
    pub dt: f64,
    /// Record a per-step trace.
    pub trace: bool,
    /// Cast all 680 beams every step (so the laser metrics see the whole scan) even when the
    /// controller needs fewer; when false only the needed beams are cast and the laser metrics
    /// are over those beams.
    pub scan_all: bool,
    /// End the episode at the first contact (its outcome is then fixed: a collision), as the
    /// BARN challenge and collision-ending fitness functions do.
    pub end_on_contact: bool,
    /// With `scan_all` false, keep the laser metrics over all 680 beams anyway: the minimum is
    /// computed exactly (`Laser::scan_masked_min`) while only the controller's beams are cast,
    /// so the episode is bit for bit the one `scan_all` gives.
    pub min_all: bool,
    /// Sensor and motion noise, latency and start jitter, with this episode's seed; `None`
    /// is the exact simulator.
    #[serde(skip)]
    pub noise: Option<NoiseDraw>,
    /// When the map's geometry is queried through a spatial index: the same episode either
    /// way, bit for bit, so this only changes the time (see [`Indexing`]).
    #[serde(skip)]
    pub indexing: Indexing,
}

impl EpisodeConfig {
    /// Control steps in a full episode: `ceil(time_limit / dt)`, with float noise below
    /// 10^-9 steps ignored (30 s at 0.1 s is 300 steps, not 301).
    pub fn steps(&self) -> usize {
        if self.dt > 0.0 && self.time_limit > 0.0 {
            (self.time_limit / self.dt - 1e-9).ceil() as usize
        } else {
            0
        }
    }
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        EpisodeConfig {
            time_limit: 30.0,
            dt: 0.1,
            trace: false,
            scan_all: true,
            end_on_contact: false,
            min_all: false,
            noise: None,
            indexing: Indexing::Auto,
        }
    }
}

/// One row of a trace: the state at the start of a control step (the last row is the final
/// state), with the wheel speeds commanded in that step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceRow {
    /// Time (s).
    pub t: f64,
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Left wheel speed executed in this step (rad/s): the command, or under noise what the
    /// wheels did instead.
    pub wheel_l: f64,
    /// Right wheel speed executed in this step (rad/s).
    pub wheel_r: f64,
    /// Under noise, the wheel speeds the controller commanded in this step (left, right), which
    /// latency and wheel noise turned into `wheel_l` and `wheel_r`; `None` in the exact
    /// simulator, where the two are the same.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded: Option<[f64; 2]>,
    /// Laser minimum at this pose (m).
    pub laser_min: f64,
    /// Distance from the robot's centre to the goal (m).
    pub goal_dist: f64,
    /// Whether this step's motion ended in contact.
    pub contact: bool,
}

impl TraceRow {
    /// The row at time `t` of a robot at `pose` with wheel speeds `wheels` executed (and
    /// `commanded`, under noise).
    fn of(
        t: f64,
        pose: Pose,
        (wheels, commanded): ([f64; 2], Option<[f64; 2]>),
        laser_min: f64,
        goal_dist: f64,
        contact: bool,
    ) -> Self {
        TraceRow {
            t,
            x: pose.x,
            y: pose.y,
            theta: pose.theta,
            wheel_l: wheels[0],
            wheel_r: wheels[1],
            commanded,
            laser_min,
            goal_dist,
            contact,
        }
    }
}

/// The result of one episode; see `docs/semantics.md` for each metric's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// The robot's centre came within the goal radius.
    pub reached: bool,
    /// Time at which it did (end of that control period), if it did.
    pub time_to_goal: Option<f64>,
    /// Distance from the centre to the goal at the end.
    pub final_distance: f64,
    /// Distance from the goal to the farthest corner of the map's bounds.
    pub d_max: f64,
    /// Transitions from not in contact to in contact.
    pub collisions: u32,
    /// Control steps whose motion ended in contact.
    pub contact_steps: u32,
    /// Control steps whose laser minimum was < 0.2 m.
    pub laser_under_020: u32,
    /// … < 0.3 m.
    pub laser_under_030: u32,
    /// … < 0.45 m.
    pub laser_under_045: u32,
    /// Smallest per-step laser minimum.
    pub laser_min_min: f64,
    /// Mean per-step laser minimum.
    pub laser_min_mean: f64,
    /// Length of the centre's path (m).
    pub path_length: f64,
    /// Smallest true clearance (centre distance to the nearest obstacle minus body radius), over
    /// the start pose and every step's end pose.
    pub min_clearance: f64,
    /// Control steps whose sensing pose had true clearance < 0.2 m.
    pub clearance_under_020: u32,
    /// … < 0.3 m.
    pub clearance_under_030: u32,
    /// … < 0.45 m.
    pub clearance_under_045: u32,
    /// Control steps run.
    pub steps: u32,
    /// Σ dS: sum over steps of (goal distance after − before) = final − initial distance.
    pub sum_ds: f64,
    /// Sum of the per-step decreases of the goal distance (progress, ≥ 0).
    pub progress: f64,
    /// Sum of the per-step increases of the goal distance (≥ 0).
    pub regress: f64,
    /// Final pose.
    pub final_pose: Pose,
    /// Robot centre at each collision event.
    pub collision_points: Vec<P2>,
    /// Per-step trace, if asked for.
    pub trace: Option<Vec<TraceRow>>,
}

/// A simulator for one map and robot, with all buffers preallocated; reuse it for many episodes.
#[derive(Debug, Clone)]
pub struct Sim {
    /// The map's obstacle primitives.
    pub geom: Geometry,
    /// Robot parameters.
    pub params: RobotParams,
    start: Pose,
    goal: P2,
    goal_radius: f64,
    d_max: f64,
    laser: Laser,
    buf: Vec<f64>,
    motion: MotionScratch,
    mask: Vec<bool>,
    /// Whether this episode casts only the beams in `mask`.
    masked: bool,
}

impl Sim {
    /// Prepares a simulator for `map` with robot `params`.
    pub fn new(map: &Map, params: &RobotParams) -> Sim {
        Sim {
            geom: map.geometry(),
            params: *params,
            start: map.start,
            goal: map.goal,
            goal_radius: map.goal_radius,
            d_max: map.d_max(),
            laser: Laser::new(),
            buf: inputs::new_buffer(),
            motion: MotionScratch::default(),
            mask: vec![true; SCAN_BEAMS],
            masked: false,
        }
    }

    /// Fills the Table 3 input buffer `buf` for a robot at `pose` with current wheel speeds
    /// `wheels`; casts the beams in `mask` (all if `None`). Returns the laser minimum.
    pub fn sense(
        &mut self,
        pose: Pose,
        wheels: [f64; 2],
        mask: Option<&[bool]>,
        buf: &mut [f64],
    ) -> f64 {
        fill_inputs(
            &self.geom,
            &mut self.laser,
            &self.params,
            self.goal,
            pose,
            wheels,
            mask,
            buf,
        )
    }

    /// Sets the beam mask to the beams `controller` reads; whether the scan should use it
    /// (not when the episode scans everything, nor when every beam is read: the unmasked scan
    /// casts the same beams, faster).
    fn set_mask(&mut self, controller: &dyn Controller, cfg: &EpisodeConfig) -> bool {
        if cfg.scan_all {
            return false;
        }
        let Some(need) = controller.beams_needed() else {
            return false;
        };
        for (i, m) in self.mask.iter_mut().enumerate() {
            *m = need.get(i).copied().unwrap_or(false);
        }
        !self.mask.iter().all(|&m| m)
    }

    /// Fills `buf` with the inputs at `pose` (the goal, `wheels`, the scan of the masked
    /// beams under noise, if any); returns the exact laser minimum the metrics read.
    fn sense_scan(
        &mut self,
        pose: Pose,
        wheels: [f64; 2],
        cfg: &EpisodeConfig,
        buf: &mut [f64],
        noise: Option<&mut EpisodeNoise>,
    ) -> f64 {
        let mask = self.masked.then_some(&self.mask[..]);
        let o = sensor_position(pose.x, pose.y, pose.theta, self.params.laser_offset);
        fill_goal_inputs(buf, self.goal, pose, wheels);
        let scan = &mut buf[SCAN..SCAN + SCAN_BEAMS];
        let lmin = match mask {
            Some(m) if cfg.min_all => self
                .laser
                .scan_masked_min(&self.geom, o, pose.theta, m, scan),
            _ => self.laser.scan(&self.geom, o, pose.theta, mask, scan),
        };
        if let Some(n) = noise {
            n.perturb_scan(scan, mask);
        }
        lmin
    }

    /// Runs one episode from the map's start.
    ///
    /// A stateless controller (`Controller::stateless`) whose step left the pose and the wheel
    /// speeds exactly as they were has reached a fixed point: every later step would sense the
    /// same inputs, command the same wheels and end at the same pose. Those steps are then only
    /// counted (the same metric updates, in the same order, so the episode is bit for bit the
    /// one simulated step by step) without sensing, calling the controller or moving.
    pub fn run(&mut self, controller: &mut dyn Controller, cfg: &EpisodeConfig) -> Episode {
        if self.geom.indexing() != cfg.indexing {
            self.geom.set_indexing(cfg.indexing);
        }
        controller.reset();
        self.masked = self.set_mask(controller, cfg);
        let n_steps = cfg.steps();
        let mut trace = cfg.trace.then(|| Vec::with_capacity(n_steps + 1));
        // The robot as it really is (noise may make its geometry differ from the nominal one)
        // and where it really starts.
        let (mut params, mut pose) = (self.params, self.start);
        let mut noise = cfg
            .noise
            .map(|d| EpisodeNoise::new(&d, &mut params, &mut pose, &self.geom));
        // Under noise no two steps sense the same: nothing repeats.
        let may_freeze = !cfg.trace && controller.stateless() && noise.is_none();
        let r_body = self.params.body_radius;
        let goal = self.goal;
        let gdist = |p: Pose| (goal[0] - p.x).hypot(goal[1] - p.y);
        let mut wheels = [0.0; 2];
        // The last command, where noise may make the executed wheels differ from it.
        let mut commanded = noise.is_some().then_some([0.0; 2]);
        let mut d_prev = gdist(pose);
        let mut ep = Episode::start(d_prev, self.d_max, pose);
        let mut clearance = centre_distance(&self.geom, pose.pos()) - r_body;
        ep.min_clearance = clearance;
        let mut in_contact = clearance <= CONTACT_EPS;
        let mut laser_sum = 0.0;
        let mut buf = std::mem::take(&mut self.buf);
        if d_prev <= self.goal_radius {
            ep.reached = true;
            ep.time_to_goal = Some(0.0);
        }
        let mut k = 0;
        // The last step's laser minimum and motion, repeated once frozen at a fixed point.
        let (mut lmin, mut last, mut frozen) = (LASER_RANGE, None, false);
        while !ep.reached && k < n_steps {
            if !frozen {
                lmin = self.sense_scan(pose, wheels, cfg, &mut buf, noise.as_mut());
            }
            laser_sum += lmin;
            ep.count_sensing(lmin, clearance);
            let row_pose = pose;
            let res = match last.filter(|_| frozen) {
                Some(r) => r,
                None => {
                    let out = controller.step(&buf, cfg.dt);
                    let (cmd, w, r, c) = self.drive(out, &params, pose, cfg.dt, noise.as_mut());
                    commanded = commanded.map(|_| cmd);
                    frozen = may_freeze && same_bits(&[pose, r.pose], &[wheels, w]);
                    wheels = w;
                    last = Some(r);
                    clearance = c;
                    r
                }
            };
            pose = res.pose;
            let contact = touches(&res, clearance);
            ep.count_move(&res, clearance, contact, in_contact);
            in_contact = contact;
            let d = gdist(pose);
            ep.count_goal_change(d - d_prev);
            if let Some(t) = trace.as_mut() {
                let at = k as f64 * cfg.dt;
                let w = (wheels, commanded);
                t.push(TraceRow::of(at, row_pose, w, lmin, d_prev, contact));
            }
            d_prev = d;
            k += 1;
            if d <= self.goal_radius {
                ep.reached = true;
                ep.time_to_goal = Some(k as f64 * cfg.dt);
            }
            if contact && cfg.end_on_contact {
                break;
            }
        }
        if let Some(t) = trace.as_mut() {
            // Final state row.
            let lmin = self.sense(pose, wheels, None, &mut buf);
            let at = k as f64 * cfg.dt;
            let w = (wheels, commanded);
            t.push(TraceRow::of(at, pose, w, lmin, d_prev, in_contact));
        }
        self.buf = buf;
        ep.steps = k as u32;
        ep.laser_min_mean = if k > 0 {
            laser_sum / k as f64
        } else {
            LASER_RANGE
        };
        ep.final_distance = d_prev;
        ep.final_pose = pose;
        ep.trace = trace;
        ep
    }
}

impl Sim {
    /// One control step's motion from `pose`: a controller's raw `output` through the output
    /// rule (and the noise's execution of it), the exact move of the robot as it really is
    /// (`params`), and the true clearance after it. Returns the wheel speeds commanded and
    /// executed too (the same without noise).
    fn drive(
        &mut self,
        output: &[f64],
        params: &RobotParams,
        pose: Pose,
        dt: f64,
        noise: Option<&mut EpisodeNoise>,
    ) -> ([f64; 2], [f64; 2], StepResult, f64) {
        let max = self.params.max_wheel_speed;
        let commanded = wheels_from_output(output, max);
        let (w, period) = match noise {
            Some(n) => (n.execute(commanded, max), n.period(dt)),
            None => (commanded, dt),
        };
        let r = step(&self.geom, params, pose, w, period, &mut self.motion);
        let clearance = centre_distance(&self.geom, r.pose.pos()) - self.params.body_radius;
        (commanded, w, r, clearance)
    }
}

/// The contact rule: a move ended in contact when the motion was stopped by an obstacle or
/// left the body within [`CONTACT_EPS`] of one.
fn touches(res: &StepResult, clearance: f64) -> bool {
    res.hit || clearance <= CONTACT_EPS
}

/// Whether a step left the state exactly as it found it: `poses` before and after, and the
/// wheel speeds it sensed (the previous command) and commanded. Bits, not `==`: −0.0 and +0.0
/// are different inputs to a controller.
fn same_bits(poses: &[Pose; 2], wheels: &[[f64; 2]; 2]) -> bool {
    let p = |q: &Pose| [q.x.to_bits(), q.y.to_bits(), q.theta.to_bits()];
    let w = |v: &[f64; 2]| [v[0].to_bits(), v[1].to_bits()];
    p(&poses[0]) == p(&poses[1]) && w(&wheels[0]) == w(&wheels[1])
}

impl Episode {
    /// Counts a step's laser minimum and the clearance it was sensed at.
    fn count_sensing(&mut self, lmin: f64, clearance: f64) {
        self.laser_min_min = self.laser_min_min.min(lmin);
        self.laser_under_020 += (lmin < 0.2) as u32;
        self.laser_under_030 += (lmin < 0.3) as u32;
        self.laser_under_045 += (lmin < 0.45) as u32;
        self.clearance_under_020 += (clearance < 0.2) as u32;
        self.clearance_under_030 += (clearance < 0.3) as u32;
        self.clearance_under_045 += (clearance < 0.45) as u32;
    }

    /// Counts a step's motion: its path, the clearance after it, and a contact (a collision
    /// when the step before was free).
    fn count_move(&mut self, res: &StepResult, clearance: f64, contact: bool, in_contact: bool) {
        self.path_length += res.path;
        self.min_clearance = self.min_clearance.min(clearance);
        if contact {
            self.contact_steps += 1;
            if !in_contact {
                self.collisions += 1;
                self.collision_points.push(res.pose.pos());
            }
        }
    }

    /// Counts a step's change `ds` of the goal distance as progress or regress.
    fn count_goal_change(&mut self, ds: f64) {
        self.sum_ds += ds;
        if ds < 0.0 {
            self.progress -= ds;
        } else {
            self.regress += ds;
        }
    }

    /// The metrics before the first step, `d` from the goal at `pose`.
    fn start(d: f64, d_max: f64, pose: Pose) -> Episode {
        Episode {
            reached: false,
            time_to_goal: None,
            final_distance: d,
            d_max,
            collisions: 0,
            contact_steps: 0,
            laser_under_020: 0,
            laser_under_030: 0,
            laser_under_045: 0,
            laser_min_min: LASER_RANGE,
            laser_min_mean: 0.0,
            path_length: 0.0,
            min_clearance: f64::INFINITY,
            clearance_under_020: 0,
            clearance_under_030: 0,
            clearance_under_045: 0,
            steps: 0,
            sum_ds: 0.0,
            progress: 0.0,
            regress: 0.0,
            final_pose: pose,
            collision_points: Vec::new(),
            trace: None,
        }
    }
}

/// Fills the Table 3 inputs for `pose`: in1 wheels, in2..in4 goal, in9 scan. Returns the laser
/// minimum over the cast beams.
#[allow(clippy::too_many_arguments)]
pub fn fill_inputs(
    geom: &Geometry,
    laser: &mut Laser,
    params: &RobotParams,
    goal: P2,
    pose: Pose,
    wheels: [f64; 2],
    mask: Option<&[bool]>,
    buf: &mut [f64],
) -> f64 {
    fill_goal_inputs(buf, goal, pose, wheels);
    let o = sensor_position(pose.x, pose.y, pose.theta, params.laser_offset);
    laser.scan(geom, o, pose.theta, mask, &mut buf[SCAN..SCAN + SCAN_BEAMS])
}

/// The inputs other than the scan: in1 wheels, in2..in4 goal.
fn fill_goal_inputs(buf: &mut [f64], goal: P2, pose: Pose, wheels: [f64; 2]) {
    assert!(buf.len() >= INPUT_LEN, "input buffer too short");
    buf[WHEELS] = wheels[0];
    buf[WHEELS + 1] = wheels[1];
    let (s, c) = pose.theta.sin_cos();
    let dx = goal[0] - pose.x;
    let dy = goal[1] - pose.y;
    inputs::fill_goal(buf, c * dx + s * dy, -s * dx + c * dy);
}

/// Runs one episode of `controller` on `map` with robot `params`.
pub fn run_episode(
    map: &Map,
    params: &RobotParams,
    controller: &mut dyn Controller,
    cfg: &EpisodeConfig,
) -> Episode {
    Sim::new(map, params).run(controller, cfg)
}

/// Writes a trace as CSV ([`trace_csv`]), atomically.
pub fn write_trace_csv(path: &Path, trace: &[TraceRow]) -> Result<(), MapError> {
    write_atomic(path, trace_csv(trace).as_bytes())
}

/// The `#` lines that open a trace CSV: what each column is, and which move `contact` belongs
/// to (a reader that skips `#` comments, such as pandas' `comment="#"`, reads the table).
pub const TRACE_CSV_COMMENT: &str = "\
# gpc trace: one row per control step, the state where the step began, then a final row with
# the state at the end. Numbers are shortest round-trip: they read back to the exact f64.
# t          time at the start of the step (s); the final row: the end of the episode
# x, y       the robot's centre (m), world frame
# theta      heading (rad, counter-clockwise from +x, not wrapped)
# wheel_l    left and right wheel speeds commanded in this step, after the output rule
# wheel_r    (rad/s); the final row repeats the last command
# laser_min  the smallest laser range sensed at this row's pose (m)
# goal_dist  distance from the centre to the goal at this row's pose (m)
# contact    1 if this step's move (from this row's pose to the next row's) ended in contact
#            with an obstacle, else 0; the final row repeats the last step's
";

/// The column names of a trace CSV, after [`TRACE_CSV_COMMENT`].
pub const TRACE_CSV_HEADER: &str = "t,x,y,theta,wheel_l,wheel_r,laser_min,goal_dist,contact";

/// The `#` lines and the columns a trace of a noisy episode adds, after the others.
const TRACE_CSV_COMMANDED: &str = "\
# under noise, wheel_l and wheel_r are the speeds the wheels executed (latency and wheel
# noise applied to the command), and:
# cmd_l      the left and right wheel speeds the controller commanded in this step (rad/s)
# cmd_r
";

/// A trace as CSV text: [`TRACE_CSV_COMMENT`], [`TRACE_CSV_HEADER`], one line per row; a
/// noisy episode's trace adds the commanded wheels as `cmd_l` and `cmd_r`.
pub fn trace_csv(trace: &[TraceRow]) -> String {
    let mut s = String::with_capacity(160 * (trace.len() + 1));
    let noisy = trace.iter().any(|r| r.commanded.is_some());
    s.push_str(TRACE_CSV_COMMENT);
    if noisy {
        s.push_str(TRACE_CSV_COMMANDED);
    }
    s.push_str(TRACE_CSV_HEADER);
    s.push_str(if noisy { ",cmd_l,cmd_r\n" } else { "\n" });
    for r in trace {
        let nums = [
            r.t,
            r.x,
            r.y,
            r.theta,
            r.wheel_l,
            r.wheel_r,
            r.laser_min,
            r.goal_dist,
        ];
        for x in nums {
            s.push_str(&fmt_num(x));
            s.push(',');
        }
        let _ = write!(s, "{}", r.contact as u8);
        if noisy {
            let [l, r] = r.commanded.unwrap_or([f64::NAN; 2]);
            let _ = write!(s, ",{},{}", fmt_num(l), fmt_num(r));
        }
        s.push('\n');
    }
    s
}

/// Drives constant wheel speeds `[left, right]` (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantController(pub [f64; 2]);

impl Controller for ConstantController {
    fn reset(&mut self) {}
    fn step(&mut self, _inputs: &[f64], _dt: f64) -> &[f64] {
        &self.0
    }
    fn stateless(&self) -> bool {
        true
    }
}
