//! `gpc bench`: how good a controller is on maps it was not trained on. Suites of maps
//! (`suite`), contenders (evolved trees, the classical baselines, compiled executables:
//! `contender`), running them (`run`), the statistics (`stats`: rates with Wilson intervals,
//! the BARN score), the optimal time behind that score (`planner`), the fixed BARN split
//! (`barn`), and the tables, JSON and contact sheets (`report`).

pub mod barn;
pub mod contender;
pub mod pipe;
pub mod planner;
pub mod report;
pub mod runner;
pub mod stats;
pub mod suite;

pub use contender::Contender;
pub use runner::{run_suite, BenchConfig, ContenderResult, MapResult, SuiteResult};
pub use suite::Suite;

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{0}")]
    Suite(String),
    #[error("{0}")]
    Contender(String),
    #[error(transparent)]
    Map(#[from] crate::sim::MapError),
    #[error(transparent)]
    Source(#[from] crate::syntax::SourceError),
    #[error(transparent)]
    Tree(#[from] crate::files::tree_file::LoadError),
    #[error(transparent)]
    Picture(#[from] crate::render::WriteError),
}
