//! Experiments and runs: the experiment file, the simulator-backed evaluator, the run
//! directory, checkpoints, each generation's best (`history`), and the run that ties them
//! together.

pub mod checkpoint;
pub mod evaluator;
pub mod experiment;
pub mod history;
pub mod run;
pub mod run_dir;

pub use checkpoint::{Checkpoint, CheckpointError};
pub use evaluator::{load_map, Proximity, SimEvaluator};
pub use experiment::{ConfigError, Experiment, ExperimentError};
pub use history::{History, HistoryEntry};
pub use run::{episode_title, write_pictures, Existing, Run};
pub use run_dir::RunDir;

use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum EvolveError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    Source(#[from] crate::syntax::SourceError),
    #[error(transparent)]
    Grammar(#[from] crate::grammar::GrammarError),
    #[error(transparent)]
    Map(#[from] crate::sim::MapError),
    #[error(transparent)]
    Gp(#[from] crate::gp::GpError),
    #[error(transparent)]
    Tree(#[from] crate::files::TreeError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error(transparent)]
    Picture(#[from] crate::render::WriteError),
    #[error("{0}")]
    Bench(String),
    #[error("{path}: {message}")]
    OutDir { path: String, message: String },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> EvolveError + '_ {
    move |source| EvolveError::Io {
        path: path.display().to_string(),
        source,
    }
}
