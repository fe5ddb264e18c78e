//! The deterministic 2D simulator: the robot (`robot.rs`), geometry, laser, motion, maps,
//! episodes and map generation; this file only re-exports their main types.
//!
//! See `docs/semantics.md` for the exact semantics (robot defaults, laser geometry, collision rule,
//! episode metrics).

mod cells;
pub mod episode;
pub mod geom;
pub mod index;
pub mod laser;
mod load;
pub mod map;
pub mod mapgen;
mod matching;
pub mod motion;
pub mod noise;
pub mod robot;
pub mod ros;

pub use episode::{
    run_episode, trace_csv, write_trace_csv, ConstantController, Controller, Episode,
    EpisodeConfig, Sim, StepReport, Stepper, TraceRow,
};
pub use geom::{Geometry, Indexing};
pub use laser::{beam_angle, Laser};
pub use map::{Map, MapError};
pub use motion::{Pose, StepResult};
pub use noise::{Noise, NoiseDraw};
pub use robot::{wheels_from_output, RobotParams};
pub use ros::{load_ros_map, RosStartGoal};
