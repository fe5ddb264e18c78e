//! The functions of `gpc._gpc`: grammars, trees and maps loaded and checked, `simulate`,
//! `bench` (the same JSON as `gpc bench --json`), and the suites' maps. `evolve` is in
//! `run.rs`. Results go to Python as gpc's own JSON text where gpc has one, so the Python
//! dicts are `gpc bench --json`'s and `gpc sim --json`'s by construction.

use crate::errors::{self, to_py};
use crate::policy::{FirstError, Policy};
use gpc::bench::{report, run_suite, BenchConfig, Contender, Suite};
use gpc::engine::Engine;
use gpc::evolve::{Experiment, SimEvaluator};
use gpc::expr::{self, Expr};
use gpc::files::tree_file::{self, TreeFile};
use gpc::sim::{Map, Noise, Sim, TraceRow};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A grammar (`.cfg`).
#[pyclass(frozen, module = "gpc._gpc")]
pub struct Grammar {
    inner: Arc<gpc::grammar::Grammar>,
    #[pyo3(get)]
    path: PathBuf,
}

#[pymethods]
impl Grammar {
    /// The grammar's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// `gpc check`'s report: productions per subset, inputs, minDS/maxDS.
    fn summary(&self) -> String {
        gpc::grammar::summary(&self.inner)
    }

    fn __repr__(&self) -> String {
        format!("Grammar({:?})", self.inner.name)
    }
}

/// Loads and checks a grammar; a bad one raises `GpcError` with every error located.
#[pyfunction]
pub fn load_grammar(path: PathBuf) -> PyResult<Grammar> {
    let g = gpc::grammar::Grammar::load(&path).map_err(to_py)?;
    Ok(Grammar {
        inner: Arc::new(g),
        path,
    })
}

/// A controller tree (`.tree`) with its grammar.
#[pyclass(frozen, module = "gpc._gpc")]
pub struct Tree {
    grammar: Arc<gpc::grammar::Grammar>,
    file: TreeFile,
    #[pyo3(get)]
    path: PathBuf,
}

#[pymethods]
impl Tree {
    /// The expression, on one line.
    #[getter]
    fn expression(&self) -> String {
        expr::flat(&self.expr(), false)
    }

    /// Nodes of the expression.
    #[getter]
    fn size(&self) -> usize {
        self.expr().size()
    }

    /// The grammar's name.
    #[getter]
    fn grammar(&self) -> String {
        self.grammar.name.clone()
    }

    /// The fitness the header records, if any.
    #[getter]
    fn fitness(&self) -> Option<f64> {
        self.file.meta.fitness
    }

    /// The generation the header records, if any.
    #[getter]
    fn generation(&self) -> Option<u64> {
        self.file.meta.generation
    }

    fn __str__(&self) -> String {
        self.expression()
    }

    fn __repr__(&self) -> String {
        format!("Tree({:?})", self.path.display().to_string())
    }
}

impl Tree {
    fn expr(&self) -> Expr {
        Expr::from_tree(&self.grammar, &self.file.tree)
    }
}

/// Loads a tree with its grammar (the one its header names, or `grammar`).
#[pyfunction]
#[pyo3(signature = (path, grammar=None))]
pub fn load_tree(path: PathBuf, grammar: Option<PathBuf>) -> PyResult<Tree> {
    let (g, file) = tree_file::load_with_grammar(&path, grammar.as_deref()).map_err(to_py)?;
    Ok(Tree {
        grammar: g,
        file,
        path,
    })
}

/// A map's description as a dict: name, size, start, goal, goal radius, robot.
fn map_dict<'py>(py: Python<'py>, m: &Map) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &m.name)?;
    d.set_item("size", m.size())?;
    d.set_item("start", [m.start.x, m.start.y, m.start.theta])?;
    d.set_item("goal", m.goal)?;
    d.set_item("goal_radius", m.goal_radius)?;
    let r = &m.robot;
    let robot = PyDict::new(py);
    robot.set_item("wheel_radius", r.wheel_radius)?;
    robot.set_item("axle_length", r.axle_length)?;
    robot.set_item("body_radius", r.body_radius)?;
    robot.set_item("max_wheel_speed", r.max_wheel_speed)?;
    robot.set_item("laser_offset", r.laser_offset)?;
    d.set_item("robot", robot)?;
    Ok(d)
}

/// Loads and checks a map (TOML, BARN JSON or map_server YAML): its description as a dict.
#[pyfunction]
pub fn load_map<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let m = gpc::evolve::load_map(&path).map_err(to_py)?;
    map_dict(py, &m)
}

/// The maps of a suite (`barn-test`, `gen:kind=maze,n=5`, a folder, …), described as dicts.
#[pyfunction]
pub fn suite_maps<'py>(py: Python<'py>, spec: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let s = Suite::parse(spec).map_err(to_py)?;
    s.maps.iter().map(|m| map_dict(py, m)).collect()
}

/// The 680 ranges (m) of the map's laser at pose `(x, y, theta)`, leftmost beam first.
#[pyfunction]
pub fn scan<'py>(
    py: Python<'py>,
    map: PathBuf,
    pose: [f64; 3],
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = gpc::evolve::load_map(&map).map_err(to_py)?;
    let mut buf = gpc::inputs::new_buffer();
    let pose = gpc::sim::Pose::from_array(pose);
    Sim::new(&m, &m.robot).sense(pose, [0.0; 2], None, &mut buf);
    Ok(PyArray1::from_slice(py, &buf[gpc::inputs::SCAN..]))
}

/// A noise preset (`none`, `mild`, `real`) or a noise model's TOML file.
pub fn noise_model(spec: &str) -> PyResult<Noise> {
    if let Some(n) = Noise::preset(spec) {
        return Ok(n);
    }
    let path = Path::new(spec);
    if !path.exists() {
        return Err(errors::plain(format!(
            "noise {spec:?}: neither a preset ({}) nor a file",
            gpc::sim::noise::PRESETS.join(", ")
        )));
    }
    gpc::sim::noise::load(path).map_err(to_py)
}

/// The contender a Python object names: a `Policy`, a `Tree`, a path or name (`reactive`,
/// `dwa`, a `.tree`, a run directory, a compiled controller), or any other callable (a
/// policy answering `[v, ω]`).
fn contender(obj: &Bound<'_, PyAny>, engine: Engine, errs: &FirstError) -> PyResult<Contender> {
    if let Ok(p) = obj.cast::<Policy>() {
        return Ok(p.get().contender(errs));
    }
    if let Ok(t) = obj.cast::<Tree>() {
        let t = t.get();
        let e = t.expr();
        return Ok(Contender::Tree {
            name: t.path.display().to_string(),
            program: expr::lower(&e),
            expr: Box::new(e),
            engine,
        });
    }
    if let Ok(path) = obj.extract::<PathBuf>() {
        return Contender::parse(&path.to_string_lossy(), engine).map_err(to_py);
    }
    if obj.is_callable() {
        let p = Bound::new(obj.py(), Policy::new(obj.clone(), None, "twist")?)?;
        return Ok(p.get().contender(errs));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "a controller is a path or name (a .tree, a run directory, \"reactive\", \"dwa\", a \
         compiled controller), a gpc.Tree, a gpc.Policy or a callable, got {}",
        obj.get_type().name()?
    )))
}

fn parse_engine(name: &str) -> PyResult<Engine> {
    name.parse::<Engine>()
        .map_err(|e| errors::plain(format!("engine: {e}")))
}

/// Raises the first exception a policy raised, if one did.
fn raise_first(errs: &FirstError) -> PyResult<()> {
    match errs.lock().unwrap_or_else(|p| p.into_inner()).take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Every controller on every suite, as `gpc bench --json` prints it (the JSON text).
#[pyfunction]
#[pyo3(signature = (controllers, suites, time=None, engine="jit", noise=None, noise_seeds=5))]
pub fn bench(
    py: Python<'_>,
    controllers: Vec<Bound<'_, PyAny>>,
    suites: Vec<String>,
    time: Option<f64>,
    engine: &str,
    noise: Option<&str>,
    noise_seeds: u32,
) -> PyResult<String> {
    let engine = parse_engine(engine)?;
    if let Some(t) = time.filter(|&t| !(t > 0.0 && t.is_finite() && t / 0.1 <= 1e7)) {
        return Err(errors::plain(format!(
            "time must be a positive number of seconds, at most 10^6, got {t}"
        )));
    }
    let noise_model = noise.map(self::noise_model).transpose()?;
    let noise_model = noise_model.filter(|n| !n.is_none());
    if noise_model.is_some() && !(1..=1000).contains(&noise_seeds) {
        return Err(errors::plain(format!(
            "noise_seeds must be between 1 and 1000, got {noise_seeds}"
        )));
    }
    let errs = FirstError::default();
    let contenders = controllers
        .iter()
        .map(|c| contender(c, engine, &errs))
        .collect::<PyResult<Vec<_>>>()?;
    let mut results = Vec::new();
    for spec in &suites {
        let mut suite = Suite::parse(spec).map_err(to_py)?;
        if let (Some(_), Some(label)) = (noise_model, noise) {
            // Named as `gpc bench --noise LABEL` names them.
            suite = suite.under_noise(label, noise_seeds);
        }
        let cfg = BenchConfig {
            time_limit: time.unwrap_or(suite.episode_time),
            noise: noise_model,
            ..BenchConfig::default()
        };
        // Policies take the GIL back for each step; the rest runs on all cores.
        let r = py
            .detach(|| run_suite(&contenders, &suite, &cfg))
            .map_err(to_py)?;
        raise_first(&errs)?;
        results.push(r);
    }
    Ok(serde_json::to_string(&report::to_json(&results)).unwrap_or_default())
}

/// A trace's columns as NumPy arrays.
fn trace_dict<'py>(py: Python<'py>, rows: &[TraceRow]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: fn(&TraceRow) -> f64| PyArray1::from_iter(py, rows.iter().map(f));
    d.set_item("t", col(|r| r.t))?;
    d.set_item("x", col(|r| r.x))?;
    d.set_item("y", col(|r| r.y))?;
    d.set_item("theta", col(|r| r.theta))?;
    d.set_item("wheel_l", col(|r| r.wheel_l))?;
    d.set_item("wheel_r", col(|r| r.wheel_r))?;
    d.set_item("laser_min", col(|r| r.laser_min))?;
    d.set_item("goal_dist", col(|r| r.goal_dist))?;
    d.set_item(
        "contact",
        PyArray1::from_iter(py, rows.iter().map(|r| r.contact)),
    )?;
    Ok(d)
}

type Simulated<'py> = (String, Vec<Option<Bound<'py, PyDict>>>);

/// One episode of `controller` per map, as `gpc sim --json` prints them (the JSON text), and
/// each episode's trace when asked for.
#[pyfunction]
#[pyo3(signature = (controller, maps, time=30.0, trace=false, engine="jit"))]
pub fn simulate<'py>(
    py: Python<'py>,
    controller: Bound<'py, PyAny>,
    maps: Vec<PathBuf>,
    time: f64,
    trace: bool,
    engine: &str,
) -> PyResult<Simulated<'py>> {
    let errs = FirstError::default();
    let c = contender(&controller, parse_engine(engine)?, &errs)?;
    let exp = Experiment {
        maps: maps.clone(),
        t_sim: time,
        ..Experiment::default()
    };
    exp.validate().map_err(to_py)?;
    let cfg = gpc::sim::EpisodeConfig {
        trace,
        ..SimEvaluator::episode_config(&exp)
    };
    let maps = maps
        .iter()
        .map(|p| gpc::evolve::load_map(p).map_err(to_py))
        .collect::<PyResult<Vec<Map>>>()?;
    let mut rows = Vec::with_capacity(maps.len());
    let mut traces = Vec::with_capacity(maps.len());
    for m in &maps {
        let mut ctl = c.controller(&m.robot, cfg.steps()).map_err(to_py)?;
        // With the GIL held: a policy calls back into Python at every step anyway.
        let mut e = Sim::new(m, &m.robot).run(ctl.as_mut(), &cfg);
        raise_first(&errs)?;
        traces.push(e.trace.take().map(|t| trace_dict(py, &t)).transpose()?);
        rows.push(serde_json::json!({ "map": m.name, "episode": e }));
    }
    Ok((serde_json::to_string(&rows).unwrap_or_default(), traces))
}
