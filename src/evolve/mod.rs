//! Experiments and runs: the experiment file, the simulator-backed evaluator, the run
//! directory, checkpoints, each generation's best (`history`), the run that ties them
//! together, and its distribution over processes (`distrib`).

pub mod checkpoint;
pub mod distrib;
pub mod error;
pub mod evaluator;
pub mod experiment;
pub mod history;
pub mod quality;
pub mod run;
pub mod run_dir;

pub use checkpoint::{Checkpoint, CheckpointError};
pub use error::EvolveError;
pub use evaluator::{load_map, SimEvaluator};
pub use experiment::{ConfigError, Experiment, ExperimentError, Proximity};
pub use history::{History, HistoryEntry};
pub use run::{episode_title, write_pictures, Existing, Run};
pub use run_dir::RunDir;
