//! `MapError`: how loading, validating or writing a map fails, placed at its file, line and
//! column where the problem has a place.

use crate::syntax::{Diagnostic, SourceError, Span};
use std::path::Path;

/// Errors from loading, validating or writing maps; the display names file, line and column.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A syntax or type error, or a semantic error in a specific place of a text file.
    #[error("{diag}")]
    At {
        /// The field concerned (dotted path like `box[2].size`), empty if unknown.
        field: String,
        /// The message with its place.
        diag: Box<Diagnostic>,
    },
    /// A map file that could not be read as text.
    #[error(transparent)]
    Source(#[from] SourceError),
    /// A semantic error without a position (e.g. a programmatically built map).
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The file, or `<map NAME>`.
        path: String,
        /// The field concerned.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A file with an unsupported extension.
    #[error("{path}: unknown map format (expected .toml, .yaml/.yml or .json)")]
    UnknownFormat {
        /// The file.
        path: String,
    },
    /// Map generation found no solvable map.
    #[error("map generation failed: {0}")]
    Generation(String),
}

impl MapError {
    /// Line and column (1-based) of a positioned error.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            MapError::At { diag, .. } => Some((diag.line, diag.col)),
            MapError::Source(SourceError::Encoding(d)) => Some((d.line, d.col)),
            _ => None,
        }
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> MapError {
        MapError::Io {
            path: path.display().to_string(),
            source,
        }
    }

    /// A positioned error at byte offset `at` of `src`.
    pub(crate) fn at(path: &str, src: &str, at: usize, field: &str, message: String) -> MapError {
        let message = if field.is_empty() {
            message
        } else {
            format!("{field}: {message}")
        };
        MapError::At {
            field: field.to_string(),
            diag: Box::new(Diagnostic::new(src, Path::new(path), Span::at(at), message)),
        }
    }
}
