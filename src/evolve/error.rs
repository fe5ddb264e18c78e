//! The errors of experiments and runs, each naming the file or key it concerns.

use super::checkpoint::CheckpointError;
use super::distrib;
use super::experiment::{ConfigError, ExperimentError};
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
    #[error("{error}; {}", resume_hint(dir, *saved))]
    Farm {
        error: distrib::FarmError,
        /// The run directory.
        dir: String,
        /// The generation its files and checkpoint hold, if it has a checkpoint.
        saved: Option<u64>,
    },
    #[error("{path}: {message}")]
    OutDir { path: String, message: String },
    #[error(
        "{grammar}: its templates include different trees ({files}); a run directory carries \
         one included tree, so include the same file in every template (or pass --include)"
    )]
    Includes { grammar: String, files: String },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// What is left of a distributed run that stopped, and how to continue it.
fn resume_hint(dir: &str, saved: Option<u64>) -> String {
    let how = format!("`gpc evolve --resume {dir}` (with or without MPI, any number of ranks)");
    match saved {
        Some(g) => format!(
            "the run stops here; {dir} holds generation {g} and its checkpoint: continue exactly \
             with {how}"
        ),
        None => format!(
            "the run stops here, before its first checkpoint; {how} starts it again from its seed"
        ),
    }
}

/// The error of an I/O operation on `path`, naming the path.
pub(super) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> EvolveError + '_ {
    move |source| EvolveError::Io {
        path: path.display().to_string(),
        source,
    }
}
