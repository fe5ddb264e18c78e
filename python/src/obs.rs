//! What a Python policy sees and answers: the observation (the scan, the goal, the previous
//! command) and the action (`[v, ω]` or wheel speeds). The environment and policies benched
//! or simulated by gpc share these, so a policy trained in `gpc.NavEnv` is benched as it
//! was trained. docs/python.md describes the layout.

use crate::errors;
use gpc::inputs::{GOAL_DIST, GOAL_XYZ, SCAN, SCAN_BEAMS, WHEELS};
use gpc::sim::RobotParams;
use pyo3::PyResult;

/// Where the goal starts in an observation: `[x, y, distance]`, metres, in the robot frame
/// (x forward, y to the left).
pub const GOAL: usize = SCAN_BEAMS;
/// Where the previous command starts: the last step's executed command in the action's
/// units.
pub const PREVIOUS: usize = GOAL + 3;
/// The length of an observation.
pub const OBS_LEN: usize = PREVIOUS + 2;

/// What an action means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// `[v, ω]`: forward speed (m/s) and yaw rate (rad/s).
    Twist,
    /// `[left, right]` wheel speeds (rad/s).
    Wheels,
    /// `[v, ω]` as shares of their largest values, in [-1, 1] (what learning libraries
    /// prefer).
    Unit,
}

impl Action {
    /// `"twist"` or `"wheels"`.
    pub fn parse(name: &str) -> PyResult<Action> {
        match name {
            "twist" => Ok(Action::Twist),
            "wheels" => Ok(Action::Wheels),
            "unit" => Ok(Action::Unit),
            other => Err(errors::plain(format!(
                "action must be \"twist\" ([v, omega]), \"unit\" ([v, omega] over their \
                 largest values) or \"wheels\" ([left, right]), got {other:?}"
            ))),
        }
    }

    /// The name [`Action::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Action::Twist => "twist",
            Action::Wheels => "wheels",
            Action::Unit => "unit",
        }
    }

    /// The wheel speeds an action asks for; the simulator's output rule then clamps each to
    /// the robot's maximum (so a twist outside the reachable diamond is cut, wheel by wheel).
    pub fn wheels(self, robot: &RobotParams, a: [f64; 2]) -> [f64; 2] {
        match self {
            Action::Twist => robot.wheels_for_velocity(a[0], a[1]),
            Action::Wheels => a,
            Action::Unit => {
                let (v, w) = robot.velocity_limits();
                robot.wheels_for_velocity(a[0] * v, a[1] * w)
            }
        }
    }

    /// Wheel speeds in the action's units.
    pub fn command(self, robot: &RobotParams, wheels: [f64; 2]) -> [f64; 2] {
        match self {
            Action::Twist => {
                let (v, w) = robot.body_velocity(wheels);
                [v, w]
            }
            Action::Wheels => wheels,
            Action::Unit => {
                let (v, w) = robot.body_velocity(wheels);
                let (vm, wm) = robot.velocity_limits();
                [v / vm, w / wm]
            }
        }
    }

    /// The upper bounds of the action (the lower ones are their negatives): the largest
    /// `|v|` and `|ω|`, or the largest wheel speed.
    pub fn high(self, robot: &RobotParams) -> [f64; 2] {
        match self {
            Action::Twist => {
                let (v, w) = robot.velocity_limits();
                [v, w]
            }
            Action::Wheels => [robot.max_wheel_speed; 2],
            Action::Unit => [1.0; 2],
        }
    }
}

/// Writes the observation of the simulator's `inputs` (the Table 3 buffer) into `out`
/// ([`OBS_LEN`] values): the 680 ranges (m, leftmost beam first), the goal, the previous
/// command.
pub fn observe(inputs: &[f64], robot: &RobotParams, action: Action, out: &mut [f32]) {
    for (o, r) in out[..SCAN_BEAMS]
        .iter_mut()
        .zip(&inputs[SCAN..SCAN + SCAN_BEAMS])
    {
        *o = *r as f32;
    }
    out[GOAL] = inputs[GOAL_XYZ] as f32;
    out[GOAL + 1] = inputs[GOAL_XYZ + 1] as f32;
    out[GOAL + 2] = inputs[GOAL_DIST] as f32;
    let c = action.command(robot, [inputs[WHEELS], inputs[WHEELS + 1]]);
    out[PREVIOUS] = c[0] as f32;
    out[PREVIOUS + 1] = c[1] as f32;
}
