//! gpc's errors as one Python exception, `gpc.GpcError`, carrying the located message gpc
//! prints (`--> path:line:col`, the line and a caret) and each place as data.

use gpc::bench::BenchError;
use gpc::evolve::{ConfigError, EvolveError, ExperimentError};
use gpc::files::tree_file::{LoadError, TreeError};
use gpc::grammar::GrammarError;
use gpc::sim::MapError;
use gpc::syntax::{Diagnostic, Diagnostics, SourceError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

pyo3::create_exception!(
    _gpc,
    GpcError,
    pyo3::exceptions::PyException,
    "An error gpc reports: a bad grammar, tree, map, experiment or suite, or a file that cannot \
     be read. str() is gpc's message (with `--> path:line:col`, the line and a caret where it \
     has a place); `locations` lists each place as (path, line, col, message), and `path`, \
     `line` and `col` are the first one's (None without a place)."
);

/// The located errors inside `e`, first to last, found through gpc's error types.
fn diagnostics(e: &(dyn std::error::Error + 'static)) -> Vec<Diagnostic> {
    let many = |d: &Diagnostics| d.errors.clone();
    if let Some(d) = e.downcast_ref::<Diagnostic>() {
        return vec![d.clone()];
    }
    if let Some(d) = e.downcast_ref::<Diagnostics>() {
        return many(d);
    }
    if let Some(x) = e.downcast_ref::<SourceError>() {
        return match x {
            SourceError::Encoding(d) => vec![(**d).clone()],
            _ => Vec::new(),
        };
    }
    if let Some(x) = e.downcast_ref::<GrammarError>() {
        return match x {
            GrammarError::Invalid(d) => many(d),
            GrammarError::Source(s) => diagnostics(s),
            GrammarError::Selection(_) => Vec::new(),
        };
    }
    if let Some(x) = e.downcast_ref::<TreeError>() {
        return match x {
            TreeError::Invalid(d) => many(d),
            TreeError::Source(s) => diagnostics(s),
        };
    }
    if let Some(x) = e.downcast_ref::<LoadError>() {
        return match x {
            LoadError::Tree(t) => diagnostics(t),
            LoadError::Grammar(g) => diagnostics(g),
        };
    }
    if let Some(x) = e.downcast_ref::<MapError>() {
        return match x {
            MapError::At { diag, .. } => vec![(**diag).clone()],
            MapError::Source(s) => diagnostics(s),
            _ => Vec::new(),
        };
    }
    if let Some(x) = e.downcast_ref::<ConfigError>() {
        return x.at.iter().map(|d| (**d).clone()).collect();
    }
    if let Some(x) = e.downcast_ref::<ExperimentError>() {
        return match x {
            ExperimentError::Source(s) => diagnostics(s),
            ExperimentError::Config(c) => diagnostics(c),
        };
    }
    if let Some(x) = e.downcast_ref::<BenchError>() {
        return match x {
            BenchError::Map(m) => diagnostics(m),
            BenchError::Source(s) => diagnostics(s),
            BenchError::Tree(t) => diagnostics(t),
            _ => Vec::new(),
        };
    }
    if let Some(x) = e.downcast_ref::<EvolveError>() {
        return match x {
            EvolveError::Config(c) => diagnostics(c),
            EvolveError::Experiment(c) => diagnostics(c),
            EvolveError::Source(s) => diagnostics(s),
            EvolveError::Grammar(g) => diagnostics(g),
            EvolveError::Map(m) => diagnostics(m),
            EvolveError::Tree(t) => diagnostics(t),
            _ => Vec::new(),
        };
    }
    e.source().map(diagnostics).unwrap_or_default()
}

/// A `GpcError` with `message` and the places of `diags`.
fn error_with(message: String, diags: &[Diagnostic]) -> PyErr {
    let err = GpcError::new_err(message);
    Python::attach(|py| {
        let value = err.value(py);
        let set = || -> PyResult<()> {
            let places = diags
                .iter()
                .map(|d| {
                    PyTuple::new(
                        py,
                        [
                            d.path.clone().into_pyobject(py)?.into_any(),
                            d.line.into_pyobject(py)?.into_any(),
                            d.col.into_pyobject(py)?.into_any(),
                            d.message.clone().into_pyobject(py)?.into_any(),
                        ],
                    )
                })
                .collect::<PyResult<Vec<_>>>()?;
            value.setattr("locations", places)?;
            let first = diags.first();
            value.setattr("path", first.map(|d| d.path.clone()))?;
            value.setattr("line", first.map(|d| d.line))?;
            value.setattr("col", first.map(|d| d.col))?;
            Ok(())
        };
        // Attributes of a fresh exception object can always be set; were it not so, the
        // message alone still says everything.
        let _ = set();
    });
    err
}

/// `e` as a `GpcError`: gpc's message, and its places when it has any.
pub fn to_py<E: std::error::Error + 'static>(e: E) -> PyErr {
    error_with(e.to_string(), &diagnostics(&e))
}

/// A `GpcError` without a place (a bad argument).
pub fn plain(message: impl Into<String>) -> PyErr {
    error_with(message.into(), &[])
}
