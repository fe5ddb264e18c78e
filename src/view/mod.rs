//! Self-contained HTML viewers (`gpc view`, `gpc bench --html`): one file with inline CSS, JS
//! and data, no server and no network, that plays episodes (map, trajectory, the laser fan,
//! wheel commands, laser minimum, goal distance, the branch each conditional took) and shows a
//! run's fitness curve and per-generation bests, or a bench's thumbnails. Episodes of trees
//! are re-run with the reference interpreter so that branches can be recorded (`record`);
//! the page's data format is described in `docs/viewer.md`.

pub mod bench;
pub mod budget;
pub mod data;
pub mod page;
pub mod record;
pub mod run;
pub mod sections;

pub use bench::bench_page;
pub use page::Page;
pub use record::{ControllerView, Recorder, Recording};
pub use run::{episodes_page, record_tree, run_page, Recorded};

use std::path::{Path, PathBuf};

/// Why a page could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error(transparent)]
    Evolve(#[from] crate::evolve::EvolveError),
    #[error(transparent)]
    Tree(#[from] crate::files::tree_file::LoadError),
    #[error(transparent)]
    Bench(#[from] crate::bench::BenchError),
    #[error("{path}: {message}")]
    Run { path: String, message: String },
    #[error("{path}:{line}:{col}: {message}")]
    File {
        path: String,
        line: usize,
        col: usize,
        message: String,
    },
    #[error("{0}")]
    Located(Box<crate::syntax::Diagnostic>),
    /// A run's `quality.csv` that does not read (the message names the file, and the line
    /// where one is at fault).
    #[error("{0}")]
    Quality(String),
    /// A page past the viewer's bounds (`budget`).
    #[error("{0}")]
    TooLarge(String),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Writes a page to `path` atomically.
pub fn write(path: &Path, page: &Page) -> Result<(), ViewError> {
    crate::files::write_atomic(path, page.html().as_bytes()).map_err(|source| ViewError::Io {
        path: path.to_path_buf(),
        source,
    })
}
