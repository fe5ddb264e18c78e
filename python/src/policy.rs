//! Python callables as gpc controllers: `gpc.Policy(fn)` maps an observation (the
//! environment's, `obs.rs`) to an action, and runs wherever gpc runs a controller — benches
//! and `simulate` — so a learned policy is benched on gpc's suites beside evolved ones.

use crate::obs::{observe, Action, OBS_LEN};
use gpc::bench::contender::ControllerMaker;
use gpc::bench::Contender;
use gpc::sim::{Controller, RobotParams};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};

/// A Python callable `observation -> action` to bench or simulate.
#[pyclass(frozen, module = "gpc._gpc")]
pub struct Policy {
    func: Arc<Py<PyAny>>,
    #[pyo3(get)]
    name: String,
    action: Action,
}

#[pymethods]
impl Policy {
    #[new]
    #[pyo3(signature = (func, name=None, action="twist"))]
    pub fn new(func: Bound<'_, PyAny>, name: Option<String>, action: &str) -> PyResult<Policy> {
        if !func.is_callable() {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "a policy is a callable: observation -> action",
            ));
        }
        let name = match name {
            Some(n) => n,
            None => match func.getattr("__name__") {
                Ok(n) => n.extract::<String>()?,
                Err(_) => func.get_type().name()?.to_string(),
            },
        };
        Ok(Policy {
            func: Arc::new(func.unbind()),
            name,
            action: Action::parse(action)?,
        })
    }

    /// `"twist"` or `"wheels"`.
    #[getter]
    fn action(&self) -> &'static str {
        self.action.name()
    }

    fn __repr__(&self) -> String {
        format!("Policy({:?}, action={:?})", self.name, self.action.name())
    }
}

/// The first Python exception a policy raised during a bench or simulation, raised again
/// once it is over (the episode it happened in counts as a failure meanwhile).
pub type FirstError = Arc<Mutex<Option<PyErr>>>;

impl Policy {
    /// The policy as a bench contender; its exceptions land in `errors`.
    pub fn contender(&self, errors: &FirstError) -> Contender {
        let (func, action, errors) = (self.func.clone(), self.action, errors.clone());
        Contender::Custom {
            name: self.name.clone(),
            make: ControllerMaker(Arc::new(move |robot: &RobotParams, _steps| {
                Ok(Box::new(PyController {
                    func: func.clone(),
                    action,
                    robot: *robot,
                    obs: vec![0.0; OBS_LEN],
                    out: [0.0; 2],
                    failed: None,
                    errors: errors.clone(),
                }) as Box<dyn Controller>)
            })),
        }
    }
}

/// A policy driving one episode.
struct PyController {
    func: Arc<Py<PyAny>>,
    action: Action,
    robot: RobotParams,
    obs: Vec<f32>,
    out: [f64; 2],
    failed: Option<String>,
    errors: FirstError,
}

/// The two numbers of an action: a NumPy array or any sequence of two numbers.
fn action_pair(a: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let v: Vec<f64> = if let Ok(x) = a.extract::<PyReadonlyArray1<'_, f32>>() {
        x.as_array().iter().map(|&f| f as f64).collect()
    } else if let Ok(x) = a.extract::<PyReadonlyArray1<'_, f64>>() {
        x.as_array().to_vec()
    } else {
        a.extract()?
    };
    match v[..] {
        [x, y] => Ok([x, y]),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "a policy answers an action of two numbers, got {}",
            v.len()
        ))),
    }
}

impl PyController {
    /// Calls `reset()` on the callable when it has one (a policy with memory).
    fn call_reset(&self, py: Python<'_>) -> PyResult<()> {
        let f = self.func.bind(py);
        if f.hasattr("reset")? {
            f.call_method0("reset")?;
        }
        Ok(())
    }

    /// Notes the first exception of the whole bench, and this episode's failure.
    fn fail(&mut self, e: PyErr) {
        self.failed = Some(format!("the policy raised {e}"));
        let mut first = self.errors.lock().unwrap_or_else(|p| p.into_inner());
        first.get_or_insert(e);
    }
}

impl Controller for PyController {
    fn reset(&mut self) {
        self.failed = None;
        if let Err(e) = Python::attach(|py| self.call_reset(py)) {
            self.fail(e);
        }
    }

    fn step(&mut self, inputs: &[f64], _dt: f64) -> &[f64] {
        if self.failed.is_some() {
            // The robot stands still for the rest of a failed episode.
            self.out = [0.0; 2];
            return &self.out;
        }
        observe(inputs, &self.robot, self.action, &mut self.obs);
        let answer = Python::attach(|py| {
            let obs = PyArray1::from_slice(py, &self.obs);
            let a = self.func.bind(py).call1((obs,))?;
            action_pair(&a)
        });
        match answer {
            Ok(a) => self.out = self.action.wheels(&self.robot, a),
            Err(e) => {
                self.fail(e);
                self.out = [0.0; 2];
            }
        }
        &self.out
    }

    fn failure(&self) -> Option<String> {
        self.failed.clone()
    }
}
