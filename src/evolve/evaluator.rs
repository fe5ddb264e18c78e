//! The simulator-backed evaluator: a tree's episodes on an experiment's maps, with the
//! experiment's robot, control period, episode length, engine and proximity reading. It is
//! built one way only, from an [`Experiment`], so `gpc evolve`, `sim`, `report` and `show
//! --map` simulate exactly the same set-up.

use super::error::EvolveError;
use super::experiment::{relative_to, Experiment, Proximity, EMBEDDED_MAPS};
use crate::bench::suite::Suite;
use crate::engine::{self, Engine};
use crate::expr::{self, Expr};
use crate::fitness::EpisodeSummary;
use crate::gp::ga::Evaluator;
use crate::grammar::Grammar;
use crate::ir::Program;
use crate::sim::noise::{episode_seed, level_of};
use crate::sim::{Controller, Episode, EpisodeConfig, Map, MapError, Noise, NoiseDraw, Sim};
use crate::tree::Tree;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Loads a map, falling back to the embedded copy of a shipped default map.
pub fn load_map(path: &Path) -> Result<Map, MapError> {
    if !path.exists() {
        if let Some((_, text)) = EMBEDDED_MAPS.iter().find(|(p, _)| Path::new(p) == path) {
            return Map::from_toml_str(text, &path.display().to_string());
        }
    }
    Map::load(path)
}

/// Training maps drawn anew every generation from the experiment's `train_suites`.
struct MapPool {
    maps: Vec<Map>,
    per_generation: usize,
    seed: u64,
}

impl MapPool {
    /// The indices of generation `g`'s maps: a partial Fisher–Yates shuffle seeded by the
    /// experiment's seed and `g` alone, so a resumed run and any thread count draw the same.
    fn draw(&self, generation: u64) -> Vec<usize> {
        use rand::{RngExt, SeedableRng};
        let mut rng = crate::gp::Rng::seed_from_u64(
            self.seed
                ^ generation
                    .wrapping_add(1)
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        let mut idx: Vec<usize> = (0..self.maps.len()).collect();
        let k = self.per_generation.min(idx.len());
        for i in 0..k {
            let j = rng.random_range(i..idx.len());
            idx.swap(i, j);
        }
        idx.truncate(k);
        idx
    }
}

/// The generation number of the noise of the episodes people see (`gpc sim`, `gpc view`, a
/// run's pictures): not one of training, so they are not a training episode replayed.
const SHOWN: u64 = u64::MAX;

/// Runs trees on an experiment's maps.
pub struct SimEvaluator {
    grammar: Arc<Grammar>,
    maps: Vec<Map>,
    pool: Option<MapPool>,
    episode: EpisodeConfig,
    /// The noise of training episodes, drawn per generation and map from `seed`.
    noise: Option<Noise>,
    /// The range of the training episodes' noise levels (`noise_level`; none: the model's).
    noise_level: Option<[f64; 2]>,
    seed: u64,
    engine: Engine,
    proximity: Proximity,
    /// The fitness reads the steps near obstacles, so scoring needs the laser minimum.
    fitness_reads_proximity: bool,
    warned: AtomicBool,
}

impl SimEvaluator {
    /// The evaluator of `exp`, its map paths taken relative to `base` (a shipped default map
    /// missing there is read from the binary), every map's robot overridden by `[robot]`.
    pub fn new(grammar: Arc<Grammar>, exp: &Experiment, base: &Path) -> Result<Self, EvolveError> {
        exp.validate().map_err(|e| exp.locate(e))?;
        let mut maps = Vec::with_capacity(exp.maps.len());
        for m in &exp.maps {
            let mut map = load_experiment_map(exp, m, base)?;
            if let Some(table) = &exp.robot {
                override_robot(&mut map, table).map_err(|msg| exp.locate(msg))?;
            }
            maps.push(map);
        }
        let pool = if exp.train_suites.is_empty() {
            None
        } else {
            let mut pool = Vec::new();
            for spec in &exp.train_suites {
                let suite = load_suite(spec, base)
                    .map_err(|m| exp.locate_value("train_suites", spec, m))?;
                for mut map in suite.maps {
                    if let Some(table) = &exp.robot {
                        override_robot(&mut map, table).map_err(|msg| exp.locate(msg))?;
                    }
                    pool.push(map);
                }
            }
            Some(MapPool {
                maps: pool,
                per_generation: exp.maps_per_generation,
                seed: exp.seed,
            })
        };
        Ok(SimEvaluator {
            grammar,
            maps,
            pool,
            episode: Self::episode_config(exp),
            // Levels of at most 0 leave training in the exact world (episodes cached as there).
            noise: exp
                .noise_model()
                .filter(|_| exp.noise_level.is_none_or(|[_, hi]| hi > 0.0)),
            noise_level: exp.noise_level,
            seed: exp.seed,
            engine: exp.engine,
            proximity: exp.proximity,
            fitness_reads_proximity: exp.fitness.reads_proximity(),
            warned: AtomicBool::new(false),
        })
    }

    /// The episode settings of `exp` (length, control period, the laser metrics, the end at
    /// a contact): those of every episode an evaluator of `exp` runs, and of any other
    /// controller simulated under `exp` (`gpc.simulate` of a Python policy).
    pub fn episode_config(exp: &Experiment) -> EpisodeConfig {
        EpisodeConfig {
            time_limit: exp.t_sim,
            dt: exp.dt,
            // Only the beams the controller reads are cast; laser-read proximity needs the
            // minimum over every beam, computed exactly without casting the rest.
            scan_all: false,
            min_all: exp.proximity == Proximity::Laser,
            end_on_contact: exp.end_on_contact,
            ..EpisodeConfig::default()
        }
    }

    /// The maps, robot overrides applied.
    pub fn maps(&self) -> &[Map] {
        &self.maps
    }

    /// The episode settings (length, control period).
    pub fn episode(&self) -> &EpisodeConfig {
        &self.episode
    }

    /// One episode per map, optionally with traces.
    pub fn episodes(&self, tree: &Tree, trace: bool) -> Vec<Episode> {
        let maps: Vec<&Map> = self.maps.iter().collect();
        let cfg = EpisodeConfig {
            trace,
            ..self.episode
        };
        self.episodes_on(tree, &maps, &cfg, SHOWN)
    }

    /// How many episodes one tree is scored on in a generation: the maps drawn from the
    /// pool (at most the pool's size), or the experiment's maps.
    pub fn maps_per_tree(&self) -> usize {
        match &self.pool {
            Some(p) => p.per_generation.min(p.maps.len()),
            None => self.maps.len(),
        }
    }

    /// The training maps of `generation`: drawn from the pool, or the experiment's maps.
    pub fn training_maps(&self, generation: u64) -> Vec<&Map> {
        match &self.pool {
            Some(p) => p.draw(generation).into_iter().map(|i| &p.maps[i]).collect(),
            None => self.maps.iter().collect(),
        }
    }

    /// The program a tree runs as.
    pub fn program(&self, tree: &Tree) -> Program {
        expr::lower(&Expr::from_tree(&self.grammar, tree))
    }

    /// A controller running `program` on the experiment's engine for `episodes` episodes
    /// (`auto` decides on the steps of them all).
    fn controller(&self, program: &Program, episodes: usize) -> Box<dyn Controller> {
        let warn = |m: &str| {
            if !self.warned.swap(true, Ordering::Relaxed) {
                crate::note!("warning: {m}");
            }
        };
        let steps = self.episode.steps() * episodes;
        engine::controller(program, self.engine, steps, &warn)
    }

    /// The episode settings of scoring: a fitness that reads no proximity scores the same
    /// without the laser minimum, so scoring then casts only the controller's beams
    /// ([`SimEvaluator::episodes`], which people read, keeps it).
    fn scoring_episode(&self) -> EpisodeConfig {
        EpisodeConfig {
            min_all: self.episode.min_all && self.fitness_reads_proximity,
            ..self.episode
        }
    }

    /// The fitness inputs of `program`'s episode on training map `k` of `generation` alone:
    /// bit for bit the `k`-th summary of [`Evaluator::evaluate`] (every episode starts from a
    /// reset controller, and the engine is chosen for the whole evaluation), which is what
    /// lets a distributed run deal out single episodes. `k` must be below the number of
    /// training maps.
    pub fn summary_on(&self, program: &Program, generation: u64, k: usize) -> EpisodeSummary {
        let maps = self.training_maps(generation);
        let m = maps[k];
        let mut ctl = self.controller(program, maps.len());
        let cfg = self.training_episode(generation, k);
        let e = Sim::new(m, &m.robot).run(ctl.as_mut(), &cfg);
        self.summarize(&e, m)
    }

    /// The scoring settings of training map `k` of `generation`, with its noise (a pure
    /// function of the seed, the generation and `k`: the same for every thread and rank).
    fn training_episode(&self, generation: u64, k: usize) -> EpisodeConfig {
        self.noisy(&self.scoring_episode(), generation, k)
    }

    /// `cfg` with the noise of episode `k` of `generation` (none without noise): for a
    /// training generation at a level drawn from `noise_level`, for the episodes shown at the
    /// model's own; a level that leaves nothing is the exact episode.
    fn noisy(&self, cfg: &EpisodeConfig, generation: u64, k: usize) -> EpisodeConfig {
        let draw = self.noise.and_then(|model| {
            let seed = episode_seed(self.seed, generation, k as u64);
            let model = match (generation, self.noise_level) {
                (SHOWN, _) | (_, None) => model,
                (_, Some([lo, hi])) => model.scaled(level_of(seed, lo, hi)),
            };
            (!model.is_none()).then_some(NoiseDraw { model, seed })
        });
        EpisodeConfig {
            noise: draw,
            ..*cfg
        }
    }

    /// A hash of everything that decides an episode's outcome (maps, pool, robots, episode
    /// settings, engine, proximity, grammar), so that processes can check that they simulate
    /// the same set-up. Map file names are left out: a run directory may be reached by
    /// different paths.
    pub fn digest(&self) -> u64 {
        let strip = |ms: &[Map]| -> Vec<Map> {
            ms.iter()
                .map(|m| Map {
                    source: None,
                    ..m.clone()
                })
                .collect()
        };
        let pool = self
            .pool
            .as_ref()
            .map(|p| (strip(&p.maps), p.per_generation, p.seed));
        let text = format!(
            "{:?}|{pool:?}|{:?}|{:?}|{:?}|{:016x}",
            strip(&self.maps),
            (
                self.scoring_episode(),
                self.noise,
                self.noise_level,
                self.seed
            ),
            self.engine,
            self.proximity,
            self.grammar.hash
        );
        crate::syntax::source::fnv1a(text.as_bytes())
    }

    /// One episode per map of `maps`, map `k` under the noise of episode `k` of `generation`.
    fn episodes_on(
        &self,
        tree: &Tree,
        maps: &[&Map],
        cfg: &EpisodeConfig,
        generation: u64,
    ) -> Vec<Episode> {
        let mut ctl = self.controller(&self.program(tree), maps.len());
        maps.iter()
            .enumerate()
            .map(|(k, m)| {
                let cfg = self.noisy(cfg, generation, k);
                Sim::new(m, &m.robot).run(ctl.as_mut(), &cfg)
            })
            .collect()
    }

    /// One traced episode per map driven by `ctl` (made by the caller from the tree's program,
    /// e.g. a recording interpreter) instead of the experiment's engine, casting every beam so
    /// a viewer can draw the whole scan. The trajectories are the engine's: the engines agree
    /// bit for bit, and a controller reads only its own beams. The laser metrics are over the
    /// whole scan, which is what the fitness reads anyway unless proximity is the clearance.
    pub fn replay(&self, ctl: &mut dyn Controller) -> Vec<Episode> {
        let cfg = EpisodeConfig {
            trace: true,
            scan_all: true,
            ..self.episode
        };
        self.maps
            .iter()
            .enumerate()
            .map(|(k, m)| Sim::new(m, &m.robot).run(ctl, &self.noisy(&cfg, SHOWN, k)))
            .collect()
    }

    /// The grammar trees are read against.
    pub fn grammar(&self) -> &Arc<Grammar> {
        &self.grammar
    }

    /// The fitness inputs of an episode.
    pub fn summarize(&self, e: &Episode, map: &Map) -> EpisodeSummary {
        let (n2, n3, n45) = match self.proximity {
            Proximity::Laser => (e.laser_under_020, e.laser_under_030, e.laser_under_045),
            Proximity::Clearance => (
                e.clearance_under_020,
                e.clearance_under_030,
                e.clearance_under_045,
            ),
        };
        EpisodeSummary {
            reached: e.reached,
            time: e.time_to_goal.unwrap_or(self.episode.time_limit),
            time_limit: self.episode.time_limit,
            final_distance: e.final_distance,
            d_max: e.d_max,
            start_distance: (map.goal[0] - map.start.x).hypot(map.goal[1] - map.start.y),
            steps: e.steps,
            near_020: n2,
            near_030: n3,
            near_045: n45,
            collisions: e.collisions,
            contact_steps: e.contact_steps,
            path_length: e.path_length,
            min_clearance: e.min_clearance,
        }
    }
}

impl Evaluator for SimEvaluator {
    fn evaluate(&self, tree: &Tree, generation: u64) -> Vec<EpisodeSummary> {
        let maps = self.training_maps(generation);
        self.episodes_on(tree, &maps, &self.scoring_episode(), generation)
            .iter()
            .zip(maps)
            .map(|(e, m)| self.summarize(e, m))
            .collect()
    }

    fn varies_by_generation(&self) -> bool {
        self.pool.is_some() || self.noise.is_some()
    }
}

/// A `gpc bench` suite named in an experiment: folders and map lists relative to `base`.
pub(super) fn load_suite(spec: &str, base: &Path) -> Result<Suite, String> {
    Suite::parse(&suite_spec(spec, base)).map_err(|e| e.to_string())
}

/// A suite name with a folder or list made absolute from `base` (named suites unchanged).
pub(super) fn suite_spec(spec: &str, base: &Path) -> String {
    let named = spec.starts_with("gen:")
        || matches!(spec, "barn" | "barn-train" | "barn-val" | "barn-test");
    if named || Path::new(spec).is_absolute() {
        return spec.to_string();
    }
    let p = base.join(spec);
    std::path::absolute(&p).unwrap_or(p).display().to_string()
}

/// A map of `exp` (relative to `base`); a file that cannot be read is reported at the
/// experiment's line naming it, a bad map at its own place.
pub(super) fn load_experiment_map(
    exp: &Experiment,
    m: &Path,
    base: &Path,
) -> Result<Map, EvolveError> {
    let p = relative_to(base, m);
    let p = if p.exists() { p } else { m.to_path_buf() };
    load_map(&p).map_err(|e| match e {
        MapError::Source(crate::syntax::SourceError::Encoding(_)) => EvolveError::Map(e),
        MapError::Source(_) | MapError::UnknownFormat { .. } => {
            EvolveError::Config(exp.locate_value("maps", &m.display().to_string(), e.to_string()))
        }
        e => EvolveError::Map(e),
    })
}

/// Applies an experiment's `[robot]` overrides to a map's robot; an error names the key
/// (`robot.wheel_radius`), so that it can be placed at its line.
pub(super) fn override_robot(
    map: &mut Map,
    table: &toml::Table,
) -> Result<(), super::experiment::ConfigError> {
    use super::experiment::ConfigError;
    let mut base = toml::Table::try_from(map.robot).expect("robot parameters are TOML data");
    for (k, v) in table {
        base.insert(k.clone(), v.clone());
    }
    map.robot = toml::Value::Table(base)
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::new("robot", e.message().trim()))?;
    map.robot.check().map_err(|(field, m)| {
        let key = format!("robot.{field}");
        ConfigError::new(
            if table.contains_key(field) {
                &key
            } else {
                "robot"
            },
            m,
        )
    })
}
