//! `evolve`: a run of `gpc evolve` from Python, one generation at a time, with a callback
//! after each (which may stop the run, to be resumed exactly like a run stopped by Ctrl-C).

use crate::errors::{self, to_py};
use gpc::evolve::{Existing, Experiment, Run};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// The experiment: a file, settings (an experiment file's keys, as JSON text, paths relative
/// to the working directory) or the embedded recipe; with the folder its paths start from.
fn experiment(
    config: Option<PathBuf>,
    settings: Option<String>,
) -> PyResult<(Experiment, PathBuf)> {
    match (config, settings) {
        (Some(_), Some(_)) => Err(errors::plain(
            "give an experiment file or settings, not both",
        )),
        (Some(p), None) => {
            let exp = Experiment::load(&p).map_err(to_py)?;
            Ok((exp, p.parent().map(Path::to_path_buf).unwrap_or_default()))
        }
        (None, Some(json)) => {
            let value: serde_json::Value =
                serde_json::from_str(&json).map_err(|e| errors::plain(format!("settings: {e}")))?;
            let table: toml::Table = serde_json::from_value(value).map_err(|e| {
                errors::plain(format!(
                    "settings: {e} (an experiment's keys and values, without None)"
                ))
            })?;
            let text =
                toml::to_string(&table).map_err(|e| errors::plain(format!("settings: {e}")))?;
            let exp = Experiment::parse(&text, Path::new("<settings>")).map_err(to_py)?;
            Ok((exp, PathBuf::new()))
        }
        (None, None) => Experiment::recipe().map_err(to_py),
    }
}

/// Runs (or, with `resume`, continues) an evolution into `out` (by default
/// `runs/NAME-STAMP`, as `gpc evolve` names it); calls `callback` with each
/// generation's statistics as JSON text (a `False` answer stops the run after that
/// generation, resumable). Returns the run directory.
#[pyfunction]
#[pyo3(signature = (out, stamp, config=None, settings=None, resume=None, seed=None, population=None,
                    generations=None, force=false, callback=None))]
#[allow(clippy::too_many_arguments)]
pub fn evolve(
    py: Python<'_>,
    out: Option<PathBuf>,
    stamp: &str,
    config: Option<PathBuf>,
    settings: Option<String>,
    resume: Option<PathBuf>,
    seed: Option<u64>,
    population: Option<usize>,
    generations: Option<u64>,
    force: bool,
    callback: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    let mut run = match resume {
        Some(dir) => Run::resume(&dir, generations).map_err(to_py)?,
        None => {
            let (mut exp, base) = experiment(config, settings)?;
            exp.seed = seed.unwrap_or(exp.seed);
            exp.population = population.unwrap_or(exp.population);
            exp.generations = generations.unwrap_or(exp.generations);
            exp.validate().map_err(|e| to_py(exp.locate(e)))?;
            let dir =
                out.unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-{stamp}", exp.name)));
            let existing = if force {
                Existing::Overwrite
            } else {
                Existing::Refuse
            };
            Run::start(exp, &base, dir, existing).map_err(to_py)?
        }
    };
    while !run.done() {
        let stats = run.step().map_err(to_py)?;
        let text = serde_json::to_string(stats).unwrap_or_default();
        if let Some(cb) = &callback {
            let answer = cb.call1((text,))?;
            if answer.is_instance_of::<pyo3::types::PyBool>() && !answer.is_truthy()? {
                return Ok(run.dir().root().display().to_string());
            }
        }
        // Ctrl-C raises KeyboardInterrupt here; the run directory holds the last generation
        // and its checkpoint, so it resumes exactly.
        py.check_signals()?;
    }
    run.finish(&|m: &str| gpc::note!("{m}")).map_err(to_py)?;
    run.pictures().map_err(to_py)?;
    Ok(run.dir().root().display().to_string())
}
