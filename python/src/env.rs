//! The native half of `gpc.NavEnv` and `gpc.VecNavEnv`: N robots, each on a map of one
//! suite, stepped in one call (in parallel over the robots, without the GIL), their
//! observations, rewards and episode ends computed here. The Python classes draw every
//! random choice (which map, the noise seed) from their seeded generators and pass it in,
//! so an environment is as deterministic as its seed.

use crate::errors;
use crate::obs::{observe, Action, OBS_LEN};
use gpc::bench::Suite;
use gpc::sim::{Map, Noise, NoiseDraw, RobotParams, StepReport, Stepper};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use rayon::prelude::*;
use std::sync::Arc;

/// The reward of a step: `progress` per metre of goal distance gained, `goal` when the goal
/// is reached, `collision` at the contact that ends an episode, `step` every step.
#[derive(Clone, Copy, Debug)]
struct Reward {
    progress: f64,
    goal: f64,
    collision: f64,
    step: f64,
}

impl Reward {
    fn of(&self, r: &StepReport) -> f64 {
        let mut x = self.progress * r.progress + self.step;
        if r.reached {
            x += self.goal;
        }
        if r.contact {
            x += self.collision;
        }
        x
    }
}

/// How a step is answered: the action's meaning, the reward, the robot, the episode length.
#[derive(Clone, Copy, Debug)]
struct Rules {
    action: Action,
    reward: Reward,
    robot: RobotParams,
    max_steps: u32,
}

impl Rules {
    /// One step of robot `slot` with action `a`; `obs` gets its new observation.
    fn step(&self, slot: &mut Slot, a: [f64; 2], obs: &mut [f32]) -> Ends {
        let wheels = self.action.wheels(&self.robot, a);
        let r = slot.stepper.step(&wheels);
        self.observe(slot, obs);
        let terminated = r.reached || r.contact;
        Ends {
            reward: self.reward.of(&r),
            terminated,
            truncated: !terminated && slot.stepper.steps() >= self.max_steps,
            reached: r.reached,
            collided: slot.stepper.collided(),
        }
    }

    /// The observation of robot `slot` where it is.
    fn observe(&self, slot: &Slot, obs: &mut [f32]) {
        observe(slot.stepper.inputs(), &self.robot, self.action, obs);
    }
}

/// One robot: its stepper and the map it is on.
struct Slot {
    stepper: Stepper,
    map: usize,
}

/// What one robot's step returns, before it is put in arrays.
#[derive(Clone, Copy, Default)]
struct Ends {
    reward: f64,
    terminated: bool,
    truncated: bool,
    reached: bool,
    collided: bool,
}

/// N robots on the maps of a suite.
#[pyclass(module = "gpc._gpc")]
pub struct NavCore {
    maps: Arc<Vec<Map>>,
    slots: Vec<Slot>,
    rules: Rules,
    dt: f64,
    noise: Option<Noise>,
    #[pyo3(get)]
    suite: String,
    #[pyo3(get)]
    time_limit: f64,
}

impl NavCore {
    /// Puts robot `i` at the start of map `map` under the noise of `seed`.
    fn reset_slot(&mut self, i: usize, map: usize, seed: u64) -> PyResult<()> {
        let n = self.maps.len();
        let m = self
            .maps
            .get(map)
            .ok_or_else(|| errors::plain(format!("map index {map} is not below {n}")))?;
        let slot = &mut self.slots[i];
        if slot.map != map {
            *slot = Slot {
                stepper: Stepper::new(m, self.dt),
                map,
            };
        }
        let draw = self.noise.map(|model| NoiseDraw { model, seed });
        slot.stepper.reset(draw);
        Ok(())
    }

    fn check_env(&self, i: usize) -> PyResult<()> {
        if i < self.slots.len() {
            Ok(())
        } else {
            Err(errors::plain(format!(
                "environment {i} is not below {}",
                self.slots.len()
            )))
        }
    }
}

/// The suites named by `specs`, one after the other, as one suite named `A+B`.
fn joined(specs: &[String]) -> PyResult<Suite> {
    let mut all = Suite {
        name: specs.join("+"),
        maps: Vec::new(),
        episode_time: 0.0,
    };
    for spec in specs {
        let s = Suite::parse(spec).map_err(errors::to_py)?;
        all.maps.extend(s.maps);
        all.episode_time = all.episode_time.max(s.episode_time);
    }
    Ok(all)
}

/// One robot's step: observation, reward, terminated, truncated, reached, collided.
type StepOne<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, bool, bool, bool);

/// Every robot's step, as arrays of [`StepOne`]'s parts.
type StepArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

#[pymethods]
impl NavCore {
    /// `n` robots on the maps of `suites` (together, in order), episodes of `time` seconds
    /// (by default the longest of the suites' lengths) at the maps' control period of 0.1 s.
    #[new]
    #[pyo3(signature = (suites, n, time, action, reward, noise))]
    fn new(
        suites: Vec<String>,
        n: usize,
        time: Option<f64>,
        action: &str,
        reward: [f64; 4],
        noise: Option<&str>,
    ) -> PyResult<NavCore> {
        let action = Action::parse(action)?;
        let s = joined(&suites)?;
        let suite = &s.name;
        let Some(first) = s.maps.first() else {
            return Err(errors::plain(format!("suite {suite} has no maps")));
        };
        let robot = first.robot;
        if let Some(m) = s.maps.iter().find(|m| m.robot != robot) {
            return Err(errors::plain(format!(
                "suite {suite}: map {} has another robot than {}; one environment has one \
                 action space, so its maps must share the robot",
                m.name, first.name
            )));
        }
        let time = time.unwrap_or(s.episode_time);
        if !(time > 0.0 && time <= 1e6) {
            return Err(errors::plain(format!(
                "time must be a positive number of seconds, at most 10^6, got {time}"
            )));
        }
        if !(1..=100_000).contains(&n) {
            return Err(errors::plain(format!(
                "the number of environments must be between 1 and 100000, got {n}"
            )));
        }
        let noise = noise.map(crate::api::noise_model).transpose()?;
        let dt = 0.1;
        let cfg = gpc::sim::EpisodeConfig {
            time_limit: time,
            dt,
            ..Default::default()
        };
        let slots = (0..n)
            .map(|_| Slot {
                stepper: Stepper::new(first, dt),
                map: 0,
            })
            .collect();
        Ok(NavCore {
            slots,
            rules: Rules {
                action,
                reward: Reward {
                    progress: reward[0],
                    goal: reward[1],
                    collision: reward[2],
                    step: reward[3],
                },
                robot,
                max_steps: cfg.steps() as u32,
            },
            dt,
            noise: noise.filter(|n| !n.is_none()),
            suite: s.name.clone(),
            time_limit: time,
            maps: Arc::new(s.maps),
        })
    }

    /// How many robots.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// The suite's map names, in order.
    #[getter]
    fn map_names(&self) -> Vec<String> {
        self.maps.iter().map(|m| m.name.clone()).collect()
    }

    /// The upper bounds of the action (the lower ones are their negatives).
    #[getter]
    fn action_high(&self) -> [f64; 2] {
        self.rules.action.high(&self.rules.robot)
    }

    /// Control steps in a full episode.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.rules.max_steps
    }

    /// Robot `env` at the start of map `map`, under the noise of `seed` (if the environment
    /// has noise); returns its observation.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        env: usize,
        map: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.check_env(env)?;
        self.reset_slot(env, map, seed)?;
        let mut obs = vec![0.0f32; OBS_LEN];
        self.rules.observe(&self.slots[env], &mut obs);
        Ok(PyArray1::from_vec(py, obs))
    }

    /// One step of robot `env` with action `[a0, a1]`: its observation, reward, terminated,
    /// truncated, whether it reached the goal and whether it collided.
    fn step_one<'py>(
        &mut self,
        py: Python<'py>,
        env: usize,
        a0: f64,
        a1: f64,
    ) -> PyResult<StepOne<'py>> {
        self.check_env(env)?;
        let mut obs = vec![0.0f32; OBS_LEN];
        let e = self.rules.step(&mut self.slots[env], [a0, a1], &mut obs);
        Ok((
            PyArray1::from_vec(py, obs),
            e.reward,
            e.terminated,
            e.truncated,
            e.reached,
            e.collided,
        ))
    }

    /// Every robot at once: robot `i` takes `actions[i]`, except where `resets[i] >= 0`: it
    /// starts map `resets[i]` instead (under the noise of `seeds[i]`), with reward 0 and no
    /// end. Returns observations `(N, 685)`, rewards, terminated, truncated, reached and
    /// collided.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        resets: PyReadonlyArray1<'py, i64>,
        seeds: PyReadonlyArray1<'py, u64>,
    ) -> PyResult<StepArrays<'py>> {
        let n = self.slots.len();
        let (a, resets, seeds) = (actions.as_array(), resets.as_slice()?, seeds.as_slice()?);
        if a.shape() != [n, 2] || resets.len() != n || seeds.len() != n {
            return Err(errors::plain(format!(
                "{n} environments take actions of shape ({n}, 2) and {n} resets and seeds, got \
                 {:?}, {} and {}",
                a.shape(),
                resets.len(),
                seeds.len()
            )));
        }
        let acts: Vec<[f64; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        for (i, (&m, &seed)) in resets.iter().zip(seeds).enumerate() {
            if m >= 0 {
                self.reset_slot(i, m as usize, seed)?;
            }
        }
        let mut obs = vec![0.0f32; n * OBS_LEN];
        let mut ends = vec![Ends::default(); n];
        let (rules, slots) = (self.rules, &mut self.slots);
        py.detach(|| {
            slots
                .par_iter_mut()
                .zip(obs.par_chunks_mut(OBS_LEN))
                .zip(ends.par_iter_mut())
                .enumerate()
                .for_each(|(i, ((slot, o), e))| {
                    if resets[i] >= 0 {
                        rules.observe(slot, o);
                    } else {
                        *e = rules.step(slot, acts[i], o);
                    }
                });
        });
        let col = |f: fn(&Ends) -> bool| PyArray1::from_iter(py, ends.iter().map(f));
        Ok((
            PyArray1::from_vec(py, obs).reshape([n, OBS_LEN])?,
            PyArray1::from_iter(py, ends.iter().map(|e| e.reward)),
            col(|e| e.terminated),
            col(|e| e.truncated),
            col(|e| e.reached),
            col(|e| e.collided),
        ))
    }
}
