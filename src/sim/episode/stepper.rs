//! An episode driven from outside, one control step at a time: the loop of [`Sim::run`]
//! turned inside out, for callers that choose each step's command themselves (a learning
//! agent, a Python environment) instead of handing the simulator a [`Controller`].
//!
//! It is the bench's episode: every beam is cast, and the episode ends at the goal or at the
//! first contact. A controller stepped through a `Stepper` moves exactly as in a bench
//! episode (the test below checks it bit for bit).
//!
//! [`Controller`]: super::Controller

use super::{touches, EpisodeConfig, EpisodeNoise, Sim};
use crate::inputs;
use crate::sim::map::Map;
use crate::sim::motion::{centre_distance, Pose, CONTACT_EPS};
use crate::sim::noise::NoiseDraw;
use crate::sim::robot::RobotParams;

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Decrease of the distance from the robot's centre to the goal over the step (m;
    /// negative when it moved away).
    pub progress: f64,
    /// The step's move ended in contact with an obstacle.
    pub contact: bool,
    /// That contact began in this step (the robot was free before it): a collision, as the
    /// bench counts them.
    pub collision: bool,
    /// The robot's centre came within the goal radius.
    pub reached: bool,
    /// Path length of the centre over the step (m).
    pub path: f64,
}

/// One robot on one map, stepped by its caller.
pub struct Stepper {
    sim: Sim,
    cfg: EpisodeConfig,
    /// The robot as it really is in this episode (noise may change its geometry).
    params: RobotParams,
    noise: Option<EpisodeNoise>,
    pose: Pose,
    wheels: [f64; 2],
    /// The inputs (Table 3 buffer) sensed at `pose`: what the next command is chosen from.
    buf: Vec<f64>,
    /// Distance from the centre to the goal, in the world frame as [`Sim::run`] measures it
    /// (the robot-frame `in4` may differ in the last bit).
    distance: f64,
    steps: u32,
    in_contact: bool,
    collided: bool,
    reached: bool,
}

impl Stepper {
    /// A stepper on `map` with the map's robot and control period `dt` (s), reset to the
    /// map's start.
    pub fn new(map: &Map, dt: f64) -> Stepper {
        let mut s = Stepper {
            sim: Sim::new(map, &map.robot),
            cfg: EpisodeConfig {
                dt,
                scan_all: true,
                end_on_contact: true,
                ..EpisodeConfig::default()
            },
            params: map.robot,
            noise: None,
            pose: map.start,
            wheels: [0.0; 2],
            buf: inputs::new_buffer(),
            distance: 0.0,
            steps: 0,
            in_contact: false,
            collided: false,
            reached: false,
        };
        s.reset(None);
        s
    }

    /// Starts a new episode at the map's start, under `noise` if given (its draw: the start
    /// jitter, the robot's geometry error, and every later scan and wheel perturbation).
    pub fn reset(&mut self, noise: Option<NoiseDraw>) {
        self.params = self.sim.params;
        self.pose = self.sim.start;
        self.noise =
            noise.map(|d| EpisodeNoise::new(&d, &mut self.params, &mut self.pose, &self.sim.geom));
        self.wheels = [0.0; 2];
        self.steps = 0;
        self.collided = false;
        let clearance =
            centre_distance(&self.sim.geom, self.pose.pos()) - self.sim.params.body_radius;
        self.in_contact = clearance <= CONTACT_EPS;
        self.sense();
        self.reached = self.goal_distance() <= self.sim.goal_radius;
    }

    /// The inputs and the goal distance at the current pose.
    fn sense(&mut self) {
        let (pose, wheels, cfg) = (self.pose, self.wheels, self.cfg);
        self.sim
            .sense_scan(pose, wheels, &cfg, &mut self.buf, self.noise.as_mut());
        let g = self.sim.goal;
        self.distance = (g[0] - pose.x).hypot(g[1] - pose.y);
    }

    /// One control step with a controller's raw `output` (the output rule makes it wheel
    /// speeds: `[left, right]` rad/s, clamped), then the inputs at the new pose.
    pub fn step(&mut self, output: &[f64]) -> StepReport {
        let before = self.goal_distance();
        let params = self.params;
        let (_, w, r, clearance) =
            self.sim
                .drive(output, &params, self.pose, self.cfg.dt, self.noise.as_mut());
        self.pose = r.pose;
        self.wheels = w;
        self.steps += 1;
        let contact = touches(&r, clearance);
        let collision = contact && !self.in_contact;
        self.in_contact = contact;
        self.collided |= collision;
        self.sense();
        let reached = self.goal_distance() <= self.sim.goal_radius;
        self.reached |= reached;
        StepReport {
            progress: before - self.goal_distance(),
            contact,
            collision,
            reached,
            path: r.path,
        }
    }

    /// The inputs at the current pose (the Table 3 buffer: wheels, goal, scan; under noise,
    /// the noisy scan).
    pub fn inputs(&self) -> &[f64] {
        &self.buf
    }

    /// Where the robot is.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The wheel speeds executed in the last step (zero at the start).
    pub fn wheels(&self) -> [f64; 2] {
        self.wheels
    }

    /// Distance from the robot's centre to the goal (m).
    pub fn goal_distance(&self) -> f64 {
        self.distance
    }

    /// Steps since the episode's start.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Whether the goal was reached.
    pub fn reached(&self) -> bool {
        self.reached
    }

    /// Whether the episode had a collision (contact that began after a free step).
    pub fn collided(&self) -> bool {
        self.collided
    }

    /// The map's nominal robot.
    pub fn robot(&self) -> &RobotParams {
        &self.sim.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::{GOAL_XYZ, SCAN};
    use crate::sim::{Controller, Noise};

    /// Steers at the goal, slower the nearer the nearest return ahead, and counts its steps
    /// (state that a reset must clear).
    struct Homing {
        out: [f64; 2],
        steps: u32,
    }

    impl Controller for Homing {
        fn reset(&mut self) {
            self.steps = 0;
        }
        fn step(&mut self, inputs: &[f64], _dt: f64) -> &[f64] {
            self.steps += 1;
            let ahead = inputs[SCAN + 300..SCAN + 380]
                .iter()
                .fold(5.6f64, |a, &b| a.min(b));
            let turn = 3.0 * inputs[GOAL_XYZ + 1].atan2(inputs[GOAL_XYZ]);
            let v = 4.0 * ahead.min(1.5) + (self.steps % 7) as f64 * 0.01;
            self.out = [v - turn, v + turn];
            &self.out
        }
    }

    /// A controller stepped through a `Stepper` until the episode would end has the bench
    /// episode's pose, steps, reach and collision, bit for bit, with and without noise.
    fn agrees_with_run(map: &Map, noise: Option<NoiseDraw>) {
        let cfg = EpisodeConfig {
            time_limit: 60.0,
            scan_all: true,
            end_on_contact: true,
            noise,
            ..EpisodeConfig::default()
        };
        let mut ctl = Homing {
            out: [0.0; 2],
            steps: 0,
        };
        let ep = Sim::new(map, &map.robot).run(&mut ctl, &cfg);
        assert!(ep.steps > 20, "{} steps", ep.steps);
        let mut s = Stepper::new(map, cfg.dt);
        s.reset(noise);
        ctl.reset();
        let mut ended = s.reached();
        while !ended && (s.steps() as usize) < cfg.steps() {
            let inputs = s.inputs().to_vec();
            let r = s.step(ctl.step(&inputs, cfg.dt));
            ended = r.reached || r.contact;
        }
        let p = s.pose();
        assert_eq!(
            [p.x, p.y, p.theta].map(f64::to_bits),
            [ep.final_pose.x, ep.final_pose.y, ep.final_pose.theta].map(f64::to_bits)
        );
        assert_eq!(s.steps(), ep.steps);
        assert_eq!(s.reached(), ep.reached);
        assert_eq!(s.collided(), ep.collisions > 0);
        assert_eq!(s.goal_distance().to_bits(), ep.final_distance.to_bits());
    }

    #[test]
    fn stepping_a_controller_is_its_episode() {
        let maps = ["maps/fig5-random.toml", "maps/barn/barn_10.json"];
        for path in maps {
            let map = Map::load(std::path::Path::new(path)).unwrap();
            agrees_with_run(&map, None);
            let real = Noise::preset("real").unwrap();
            agrees_with_run(
                &map,
                Some(NoiseDraw {
                    model: real,
                    seed: 7,
                }),
            );
        }
    }

    #[test]
    fn a_wall_ahead_ends_in_a_collision_and_reset_starts_again() {
        let src = "name = \"wall\"\n[world]\nsize = [4.0, 4.0]\nwalls = true\n\
                   [robot]\nstart = [1.0, 1.0, 0.0]\n[goal]\nat = [3.0, 3.0]\n";
        let map = Map::from_toml_str(src, "wall.toml").unwrap();
        let mut s = Stepper::new(&map, 0.1);
        let start = s.inputs().to_vec();
        // Straight ahead (+x) at full speed: the east wall, 3 m away, at 0.3 m/s.
        let reports: Vec<StepReport> = (0..200).map(|_| s.step(&[7.0, 7.0])).collect();
        let first = reports
            .iter()
            .position(|r| r.contact)
            .expect("the wall is hit");
        assert!((90..110).contains(&first), "hit at step {first}");
        assert!(reports[first].collision && s.collided() && !s.reached());
        assert!(reports[first + 1..]
            .iter()
            .all(|r| r.contact && !r.collision));
        assert!(reports[0].progress > 0.0 && reports[0].path > 0.0);
        s.reset(None);
        assert_eq!((s.steps(), s.collided(), s.pose()), (0, false, map.start));
        assert_eq!(s.inputs(), &start[..]);
    }
}
