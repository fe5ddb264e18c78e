//! `gpc._gpc`, the native module of the Python package `gpc` (python/gpc/): gpc's loaders,
//! simulator, bench and evolution, and the native half of its Gymnasium environments. Every
//! result is computed by the gpc library itself; this crate only converts.
//!
//! - `errors.rs`: `GpcError`, gpc's located errors as a Python exception.
//! - `obs.rs`: the observation and action of Python policies and environments.
//! - `policy.rs`: Python callables as gpc controllers.
//! - `env.rs`: `NavCore`, N robots stepped in one call.
//! - `api.rs`: loaders, `simulate`, `bench`; `run.rs`: `evolve`.

mod api;
mod env;
mod errors;
mod obs;
mod policy;
mod run;

use pyo3::prelude::*;

#[pymodule]
fn _gpc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("GpcError", m.py().get_type::<errors::GpcError>())?;
    m.add("OBS_LEN", obs::OBS_LEN)?;
    m.add("GOAL", obs::GOAL)?;
    m.add("PREVIOUS", obs::PREVIOUS)?;
    m.add("LASER_RANGE", gpc::inputs::LASER_RANGE)?;
    m.add("VERSION", gpc::files::tree_file::gpc_version())?;
    m.add_class::<api::Grammar>()?;
    m.add_class::<api::Tree>()?;
    m.add_class::<policy::Policy>()?;
    m.add_class::<env::NavCore>()?;
    m.add_function(wrap_pyfunction!(api::load_grammar, m)?)?;
    m.add_function(wrap_pyfunction!(api::load_tree, m)?)?;
    m.add_function(wrap_pyfunction!(api::load_map, m)?)?;
    m.add_function(wrap_pyfunction!(api::suite_maps, m)?)?;
    m.add_function(wrap_pyfunction!(api::scan, m)?)?;
    m.add_function(wrap_pyfunction!(api::bench, m)?)?;
    m.add_function(wrap_pyfunction!(api::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::evolve, m)?)?;
    Ok(())
}
