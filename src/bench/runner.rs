//! Running a benchmark: every contender on every map of a suite, in parallel over maps and in
//! a fixed order, so the numbers are the same for any thread count. Episodes end at the first
//! contact (a collision is a failure, as in BARN) and cast only the beams a controller reads.

use super::contender::Contender;
use super::planner::{optimal_time, shortest_path, PlannerParams};
use super::stats::{Outcome, Summary};
use super::suite::Suite;
use super::BenchError;
use crate::sim::noise::episode_seed;
use crate::sim::{EpisodeConfig, Indexing, Map, Noise, NoiseDraw, Sim, TraceRow};
use crate::syntax::source::fnv1a;
use rayon::prelude::*;

/// How episodes are run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchConfig {
    /// Episode length (s); BARN's is 100 s.
    pub time_limit: f64,
    /// Control period (s).
    pub dt: f64,
    /// Keep every episode's trace (for pictures).
    pub traces: bool,
    /// The noise every episode runs under (`None`: the exact simulator), each map's drawn
    /// from a seed of the map's name ([`BenchConfig::episode_on`]).
    pub noise: Option<Noise>,
    /// When maps are queried through a spatial index (the same results either way).
    pub indexing: Indexing,
}

impl BenchConfig {
    /// The episode settings every bench episode runs with (and the viewer replays): end at the
    /// first contact, cast only the beams the controller reads.
    pub fn episode(&self) -> EpisodeConfig {
        EpisodeConfig {
            time_limit: self.time_limit,
            dt: self.dt,
            trace: self.traces,
            scan_all: false,
            end_on_contact: true,
            // A bench reads no laser metric.
            min_all: false,
            noise: None,
            indexing: self.indexing,
        }
    }

    /// The settings of the episode on `map`: [`BenchConfig::episode`] with the noise drawn
    /// from a seed of the map's name, so the same map has the same noise in any suite, and
    /// the copies of [`Suite::under_noise`] (named apart) have different noise.
    pub fn episode_on(&self, map: &Map) -> EpisodeConfig {
        EpisodeConfig {
            noise: self.noise.map(|model| NoiseDraw {
                model,
                seed: episode_seed(fnv1a(map.name.as_bytes()), 0, 0),
            }),
            ..self.episode()
        }
    }
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            time_limit: 100.0,
            dt: 0.1,
            traces: false,
            noise: None,
            indexing: Indexing::Auto,
        }
    }
}

/// One episode's results.
#[derive(Clone, Debug)]
pub struct MapResult {
    pub map: String,
    pub outcome: Outcome,
    /// Length of the centre's path (m).
    pub path_length: f64,
    /// Smallest true clearance over the episode (m).
    pub min_clearance: f64,
    /// Distance from the goal at the end (m).
    pub final_distance: f64,
    pub trace: Option<Vec<TraceRow>>,
    /// Why the controller failed during the episode, if it did (an external controller that
    /// stopped answering, answered garbage or exited): the episode counts as a failure.
    pub controller_error: Option<String>,
}

/// One contender on one suite.
#[derive(Clone, Debug)]
pub struct ContenderResult {
    pub name: String,
    /// In the suite's map order.
    pub maps: Vec<MapResult>,
    pub summary: Summary,
}

impl ContenderResult {
    /// Mean path length over the successes.
    pub fn mean_success_path(&self) -> Option<f64> {
        let v: Vec<f64> = self
            .maps
            .iter()
            .filter(|m| m.outcome.success())
            .map(|m| m.path_length)
            .collect();
        super::stats::mean(&v)
    }

    /// Mean of the episodes' smallest clearances (collisions count as 0).
    pub fn mean_min_clearance(&self) -> Option<f64> {
        let v: Vec<f64> = self.maps.iter().map(|m| m.min_clearance.max(0.0)).collect();
        super::stats::mean(&v)
    }
}

/// Every contender on one suite.
#[derive(Clone, Debug)]
pub struct SuiteResult {
    pub suite: String,
    pub config: BenchConfig,
    /// Each map's optimal time for the BARN score (`None`: no collision-free path).
    pub optimal_times: Vec<Option<f64>>,
    pub contenders: Vec<ContenderResult>,
}

/// The BARN challenge's optimal time of every map of the suite (shortest path for the robot
/// over its top speed), computed in parallel.
pub fn optimal_times(suite: &Suite) -> Vec<Option<f64>> {
    suite
        .maps
        .par_iter()
        .map(|m| {
            shortest_path(m, &PlannerParams::default()).map(|p| optimal_time(p.length, &m.robot))
        })
        .collect()
}

/// Runs every contender on every map of `suite`.
pub fn run_suite(
    contenders: &[Contender],
    suite: &Suite,
    cfg: &BenchConfig,
) -> Result<SuiteResult, BenchError> {
    let ots = optimal_times(suite);
    let episode = cfg.episode();
    let mut results = Vec::with_capacity(contenders.len());
    for c in contenders {
        let maps = suite
            .maps
            .par_iter()
            .zip(&ots)
            .map(|(m, ot)| {
                let mut ctl = c.controller(&m.robot, episode.steps())?;
                let episode = cfg.episode_on(m);
                let ep = Sim::new(m, &m.robot).run(ctl.as_mut(), &episode);
                let mut outcome = Outcome::from_episode(&ep, &episode).with_optimal_time(*ot);
                // A controller that failed (stopped answering, answered garbage) had the
                // robot stand still for the rest of the episode: never a success.
                let controller_error = ctl.failure();
                outcome.reached &= controller_error.is_none();
                Ok(MapResult {
                    map: m.name.clone(),
                    outcome,
                    path_length: ep.path_length,
                    min_clearance: ep.min_clearance,
                    final_distance: ep.final_distance,
                    trace: ep.trace,
                    controller_error,
                })
            })
            .collect::<Result<Vec<_>, BenchError>>()?;
        let outcomes: Vec<Outcome> = maps.iter().map(|m| m.outcome).collect();
        results.push(ContenderResult {
            name: c.name().to_string(),
            summary: Summary::of(&outcomes),
            maps,
        });
    }
    Ok(SuiteResult {
        suite: suite.name.clone(),
        config: *cfg,
        optimal_times: ots,
        contenders: results,
    })
}
