//! Experiments and runs: the experiment file (TOML), the simulator-backed evaluator, and the
//! run directory (best.tree, stats.csv, fitness plot, effective config, checkpoints, pictures).

use crate::engine::{self, Engine};
use crate::expr::{self, Expr};
use crate::fitness::{EpisodeSummary, FitnessFn};
use crate::gp::ga::{EliteRescore, Evaluator, Ga, GaConfig, GenStats, InitConfig, SelectionMethod};
use crate::gp::{self, GpError, OperatorConfig};
use crate::grammar::{Grammar, GrammarError, Language, PestRule, Selection};
use crate::sim::{Episode, EpisodeConfig, Map, MapError, Sim};
use crate::tree::file::{self as treefile, TreeMeta};
use crate::tree::Tree;
use crate::util::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Which reading decides "near an obstacle" for the fitness.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Proximity {
    /// The laser minimum, as in the thesis: an obstacle behind the robot goes unseen.
    #[default]
    Laser,
    /// The true clearance between the body and the nearest obstacle.
    Clearance,
}

/// An experiment: everything a run needs, as read from a TOML file. Paths are relative to the
/// file's folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Experiment {
    pub name: String,
    /// The grammar file; the command line's GRAMMAR argument when absent.
    pub grammar: Option<PathBuf>,
    /// Production subsets (empty: the grammar's `select`).
    pub subsets: Vec<u32>,
    /// Input terminals allowed (absent: all of the selected subsets).
    pub inputs: Option<Vec<String>>,
    /// A template of the grammar: evolve only its holes.
    pub template: Option<String>,
    /// A `.tree` file read in place of the template's `include(...)`.
    pub include: Option<PathBuf>,
    /// Map files (.toml, ROS .yaml, BARN .json).
    pub maps: Vec<PathBuf>,
    /// T_sim: seconds per episode.
    pub t_sim: f64,
    /// Control period in seconds (the thesis's 10 Hz).
    pub dt: f64,
    /// S: population size.
    pub population: usize,
    /// N_gen: generations after the initial one.
    pub generations: u64,
    pub p_cross: f64,
    pub p_mut: f64,
    pub init: InitConfig,
    pub max_depth: u32,
    pub mutation_depth: u32,
    pub fitness: FitnessFn,
    pub selection: SelectionMethod,
    pub elitism: bool,
    pub rescore_elite: EliteRescore,
    pub proximity: Proximity,
    pub engine: Engine,
    pub seed: u64,
    /// Overrides of the robot parameters of every map (`[robot]`).
    pub robot: Option<toml::Table>,
}

/// Names of the shipped Fig. 5 maps, embedded so the default runs from any folder.
const EMBEDDED_MAPS: [(&str, &str); 2] = [
    (
        "maps/fig5-random.toml",
        include_str!("../maps/fig5-random.toml"),
    ),
    (
        "maps/fig5-rooms.toml",
        include_str!("../maps/fig5-rooms.toml"),
    ),
];

impl Default for Experiment {
    /// The thesis's most successful structure-free set-up (§4.3, eq. 3 on the Fig. 5 maps,
    /// P1 ∪ P2 with in1–in9, GAlib's roulette, P_mut 0.01), with a larger population than the
    /// thesis's 30 (100 × 150 generations), sized to finish in well under a minute on two cores.
    fn default() -> Self {
        Experiment {
            name: "default".into(),
            grammar: None,
            subsets: vec![1, 2],
            inputs: None,
            template: None,
            include: None,
            maps: EMBEDDED_MAPS
                .iter()
                .map(|(p, _)| PathBuf::from(p))
                .collect(),
            t_sim: 30.0,
            dt: 0.1,
            population: 100,
            generations: 150,
            p_cross: 0.9,
            p_mut: 0.01,
            init: InitConfig::default(),
            max_depth: 17,
            mutation_depth: 6,
            fitness: FitnessFn::F3,
            selection: SelectionMethod::default(),
            elitism: true,
            rescore_elite: EliteRescore::Never,
            proximity: Proximity::Laser,
            engine: Engine::Jit,
            seed: 1,
            robot: None,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum EvolveError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Grammar(#[from] GrammarError),
    #[error(transparent)]
    Map(#[from] MapError),
    #[error(transparent)]
    Gp(#[from] GpError),
    #[error(transparent)]
    Tree(#[from] treefile::TreeError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> EvolveError + '_ {
    move |source| EvolveError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// A pest-style report of a TOML error at a byte offset.
fn toml_report(path: &Path, src: &str, offset: usize, message: &str) -> String {
    let pos =
        pest::Position::new(src, offset.min(src.len())).unwrap_or(pest::Position::from_start(src));
    pest::error::Error::<PestRule>::new_from_pos(
        pest::error::ErrorVariant::CustomError {
            message: message.to_string(),
        },
        pos,
    )
    .with_path(&path.display().to_string())
    .to_string()
}

impl Experiment {
    /// Reads an experiment file; errors name the file, line:col and the key.
    pub fn load(path: &Path) -> Result<Experiment, EvolveError> {
        let src = std::fs::read_to_string(path).map_err(io_err(path))?;
        Self::parse(&src, path)
    }

    pub fn parse(src: &str, path: &Path) -> Result<Experiment, EvolveError> {
        let exp: Experiment = toml::from_str(src).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            EvolveError::Config(toml_report(path, src, at, e.message().trim()))
        })?;
        exp.validate().map_err(|(key, msg)| {
            let at = find_key(src, &key).unwrap_or(0);
            EvolveError::Config(toml_report(path, src, at, &format!("`{key}`: {msg}")))
        })?;
        Ok(exp)
    }

    /// Checks value ranges; returns the offending key.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, m: &str| Err((k.to_string(), m.to_string()));
        if self.population < 2 {
            return bad("population", "needs at least 2 individuals");
        }
        if !(0.0..=1.0).contains(&self.p_cross) {
            return bad("p_cross", "is a probability in [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.p_mut) {
            return bad("p_mut", "is a probability in [0, 1]");
        }
        if !(self.t_sim > 0.0 && self.t_sim.is_finite()) {
            return bad("t_sim", "must be a positive number of seconds");
        }
        if !(self.dt > 0.0 && self.dt <= self.t_sim) {
            return bad("dt", "must be positive and at most t_sim");
        }
        if self.maps.is_empty() {
            return bad("maps", "needs at least one map");
        }
        if !matches!(self.init.method.as_str(), "ramped" | "grow" | "full") {
            return bad("init.method", "is one of \"ramped\", \"grow\", \"full\"");
        }
        if self.init.d_min > self.init.d_max {
            return bad("init.d_min", "must not exceed init.d_max");
        }
        if self.max_depth < self.init.d_max {
            return bad("max_depth", "must be at least init.d_max");
        }
        if let SelectionMethod::Tournament { size } = self.selection {
            if size < 1 {
                return bad("selection.size", "must be at least 1");
            }
        }
        if let SelectionMethod::Roulette { multiplier } = self.selection {
            if multiplier.is_nan() || multiplier <= 1.0 {
                return bad("selection.multiplier", "must be above 1");
            }
        }
        Ok(())
    }

    /// The GA's parameters.
    pub fn ga_config(&self) -> GaConfig {
        GaConfig {
            population: self.population,
            p_cross: self.p_cross,
            p_mut: self.p_mut,
            init: self.init.clone(),
            operators: OperatorConfig {
                max_depth: self.max_depth,
                mutation_depth: self.mutation_depth,
                retries: 8,
            },
            selection: self.selection,
            fitness: self.fitness,
            t_max: self.t_sim,
            elitism: self.elitism,
            rescore: self.rescore_elite,
        }
    }
}

/// Byte offset of `key` (the last part of a dotted key) at the start of a line, if present.
fn find_key(src: &str, key: &str) -> Option<usize> {
    let last = key.rsplit('.').next().unwrap_or(key);
    let mut off = 0;
    for line in src.split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with(last) && t[last.len()..].trim_start().starts_with('=') {
            return Some(off + (line.len() - t.len()));
        }
        off += line.len();
    }
    None
}

/// Loads a map, falling back to the embedded copy of a shipped default map.
pub fn load_map(path: &Path) -> Result<Map, MapError> {
    if !path.exists() {
        if let Some((_, text)) = EMBEDDED_MAPS.iter().find(|(p, _)| Path::new(p) == path) {
            return Map::from_toml_str(text, &path.display().to_string());
        }
    }
    Map::load(path)
}

/// Applies an experiment's `[robot]` overrides to a map's robot.
fn override_robot(map: &mut Map, table: &toml::Table) -> Result<(), EvolveError> {
    let mut base =
        toml::Table::try_from(map.robot).map_err(|e| EvolveError::Config(format!("robot: {e}")))?;
    for (k, v) in table {
        base.insert(k.clone(), v.clone());
    }
    map.robot = toml::Value::Table(base)
        .try_into()
        .map_err(|e| EvolveError::Config(format!("[robot]: {e}")))?;
    map.robot
        .validate()
        .map_err(|m| EvolveError::Config(format!("[robot]: {m}")))
}

/// Runs trees on the experiment's maps.
pub struct SimEvaluator {
    pub lang: Arc<Language>,
    pub maps: Vec<Map>,
    pub episode: EpisodeConfig,
    pub engine: Engine,
    pub proximity: Proximity,
    warned: AtomicBool,
}

impl SimEvaluator {
    pub fn new(
        lang: Arc<Language>,
        maps: Vec<Map>,
        t_sim: f64,
        dt: f64,
        engine: Engine,
        proximity: Proximity,
    ) -> Self {
        SimEvaluator {
            lang,
            maps,
            episode: EpisodeConfig {
                time_limit: t_sim,
                dt,
                // Laser-read proximity needs every beam; with true clearance only the beams
                // the controller reads are cast.
                scan_all: proximity == Proximity::Laser,
                ..EpisodeConfig::default()
            },
            engine,
            proximity,
            warned: AtomicBool::new(false),
        }
    }

    /// One episode per map, optionally with traces.
    pub fn episodes(&self, tree: &Tree, trace: bool) -> Vec<Episode> {
        let program = expr::lower(&Expr::from_tree(&self.lang.grammar, tree));
        let warn = |m: &str| {
            if !self.warned.swap(true, Ordering::Relaxed) {
                eprintln!("warning: {m}");
            }
        };
        let steps_per_map = (self.episode.time_limit / self.episode.dt).ceil() as usize;
        let mut ctl = engine::controller(
            &program,
            self.engine,
            steps_per_map * self.maps.len(),
            &warn,
        );
        let cfg = EpisodeConfig {
            trace,
            ..self.episode
        };
        self.maps
            .iter()
            .map(|m| Sim::new(m, &m.robot).run(ctl.as_mut(), &cfg))
            .collect()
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
    fn evaluate(&self, tree: &Tree) -> Vec<EpisodeSummary> {
        self.episodes(tree, false)
            .iter()
            .zip(&self.maps)
            .map(|(e, m)| self.summarize(e, m))
            .collect()
    }
}

/// A run in its directory.
pub struct Run {
    pub dir: PathBuf,
    pub exp: Experiment,
    pub grammar: Arc<Grammar>,
    pub eval: SimEvaluator,
    pub ga: Ga,
    pub stats: Vec<GenStats>,
    started: Instant,
    elapsed_before: f64,
}

/// What a checkpoint holds: the population, the generator's position and the statistics.
#[derive(Serialize, Deserialize)]
struct Checkpoint {
    generation: u64,
    rng_seed: String,
    rng_stream: u64,
    rng_word_pos: String,
    population: Vec<SavedIndividual>,
    best: SavedIndividual,
    stats: Vec<GenStats>,
    evaluations: u64,
    cache_hits: u64,
    elapsed: f64,
}

#[derive(Serialize, Deserialize)]
struct SavedIndividual {
    tree: String,
    /// The score's bits, so NaN and every digit survive.
    fitness_bits: String,
    scored_at: u64,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Option<[u8; 32]> {
    let mut out = [0u8; 32];
    if s.len() != 64 {
        return None;
    }
    for (i, o) in out.iter_mut().enumerate() {
        *o = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(out)
}

impl Run {
    /// Starts a run of `exp` in `dir`; relative paths in `exp` are taken from `base`.
    /// `grammar_arg` is the command line's grammar, used when the experiment names none.
    pub fn start(exp: Experiment, base: &Path, dir: PathBuf) -> Result<Run, EvolveError> {
        exp.validate()
            .map_err(|(k, m)| EvolveError::Config(format!("`{k}`: {m}")))?;
        let rel = |p: &Path| {
            if p.is_absolute() || base.as_os_str().is_empty() {
                p.to_path_buf()
            } else {
                base.join(p)
            }
        };
        let gpath = rel(exp
            .grammar
            .as_deref()
            .ok_or_else(|| EvolveError::Config("no grammar given".into()))?);
        let include = exp.include.as_deref().map(rel);
        let grammar = Grammar::load_with(&gpath, include.as_deref())?;
        if let Some(name) = &exp.template {
            if grammar.template(name).is_none() {
                let known: Vec<&str> = grammar.templates.iter().map(|t| t.name.as_str()).collect();
                return Err(EvolveError::Config(format!(
                    "{}: no template `{name}` (the grammar has {})",
                    gpath.display(),
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                )));
            }
        }
        let mut maps = Vec::new();
        for m in &exp.maps {
            let p = rel(m);
            let p = if p.exists() { p } else { m.clone() };
            maps.push(load_map(&p)?);
        }
        std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        // The run keeps copies of its grammar, included tree and maps, so that it can be
        // shown and resumed from anywhere.
        let gsrc = std::fs::read_to_string(&gpath).map_err(io_err(&gpath))?;
        write_atomic(&dir.join("grammar.cfg"), gsrc.as_bytes()).map_err(io_err(&dir))?;
        let mut effective = exp.clone();
        effective.grammar = Some("grammar.cfg".into());
        // The copied grammar must load from the run directory, so an included tree travels
        // with it, whether or not this run evolves the template.
        if let Some(inc) = grammar.templates.iter().find_map(|t| t.includes.first()) {
            let text = std::fs::read(inc).map_err(io_err(inc))?;
            write_atomic(&dir.join("include.tree"), &text).map_err(io_err(&dir))?;
            effective.include = Some("include.tree".into());
        }
        let map_dir = dir.join("maps");
        std::fs::create_dir_all(&map_dir).map_err(io_err(&map_dir))?;
        effective.maps.clear();
        for (i, m) in maps.iter().enumerate() {
            let name = format!("{i}-{}.toml", sanitize(&m.name));
            m.save_toml(&map_dir.join(&name))?;
            effective.maps.push(PathBuf::from("maps").join(name));
        }
        let text =
            toml::to_string_pretty(&effective).map_err(|e| EvolveError::Config(e.to_string()))?;
        write_atomic(&dir.join("config.toml"), text.as_bytes()).map_err(io_err(&dir))?;
        Self::begin(effective, &dir, None)
    }

    /// Builds the language, evaluator and GA from an effective config in `dir`; a fresh GA
    /// unless a checkpoint is given.
    fn begin(
        exp: Experiment,
        dir: &Path,
        checkpoint: Option<Checkpoint>,
    ) -> Result<Run, EvolveError> {
        let gpath = dir.join(exp.grammar.as_deref().unwrap_or(Path::new("grammar.cfg")));
        let include = exp.include.as_deref().map(|p| dir.join(p));
        let grammar = Arc::new(Grammar::load_with(&gpath, include.as_deref())?);
        let lang = Arc::new(Language::new(
            grammar.clone(),
            &Selection {
                subsets: exp.subsets.clone(),
                inputs: exp.inputs.clone(),
            },
        )?);
        let template = match &exp.template {
            Some(name) => Some(grammar.template(name).cloned().ok_or_else(|| {
                EvolveError::Config(format!("{}: no template `{name}`", gpath.display()))
            })?),
            None => None,
        };
        let mut maps = Vec::new();
        for m in &exp.maps {
            let mut map = load_map(&dir.join(m))?;
            if let Some(r) = &exp.robot {
                override_robot(&mut map, r)?;
            }
            maps.push(map);
        }
        let eval = SimEvaluator::new(
            lang.clone(),
            maps,
            exp.t_sim,
            exp.dt,
            exp.engine,
            exp.proximity,
        );
        let (ga, stats, elapsed_before) = match checkpoint {
            None => {
                let ga = Ga::new(
                    lang,
                    template,
                    exp.ga_config(),
                    gp::rng_from_seed(exp.seed),
                    &eval,
                )?;
                (ga, Vec::new(), 0.0)
            }
            Some(cp) => {
                let parse = |s: &SavedIndividual| -> Result<gp::ga::Individual, EvolveError> {
                    let tf = treefile::parse(&s.tree, &dir.join("checkpoint.json"), &grammar)?;
                    let bits = u64::from_str_radix(&s.fitness_bits, 16)
                        .map_err(|_| EvolveError::Config("checkpoint: bad fitness".into()))?;
                    Ok(gp::ga::Individual {
                        tree: tf.tree,
                        fitness: f64::from_bits(bits),
                        scored_at: s.scored_at,
                    })
                };
                let population = cp
                    .population
                    .iter()
                    .map(parse)
                    .collect::<Result<Vec<_>, _>>()?;
                let best = parse(&cp.best)?;
                let seed = unhex(&cp.rng_seed)
                    .ok_or_else(|| EvolveError::Config("checkpoint: bad rng seed".into()))?;
                let word_pos: u128 = cp
                    .rng_word_pos
                    .parse()
                    .map_err(|_| EvolveError::Config("checkpoint: bad rng position".into()))?;
                use rand::SeedableRng;
                let mut rng = gp::Rng::from_seed(seed);
                rng.set_stream(cp.rng_stream);
                rng.set_word_pos(word_pos);
                let mut ga = Ga {
                    lang,
                    template,
                    cfg: exp.ga_config(),
                    generation: cp.generation,
                    population,
                    best,
                    rng,
                    cache: Default::default(),
                    evaluations: cp.evaluations,
                    cache_hits: cp.cache_hits,
                };
                if exp.rescore_elite != EliteRescore::Never {
                    ga.rescore_all(&eval);
                }
                (ga, cp.stats, cp.elapsed)
            }
        };
        let mut run = Run {
            dir: dir.to_path_buf(),
            exp,
            grammar,
            eval,
            ga,
            stats,
            started: Instant::now(),
            elapsed_before,
        };
        if run.stats.is_empty() {
            let s = run.ga.stats(run.elapsed());
            run.stats.push(s);
            run.save()?;
        }
        Ok(run)
    }

    /// Continues the run in `dir` from its last checkpoint, up to `generations` if given.
    pub fn resume(dir: &Path, generations: Option<u64>) -> Result<Run, EvolveError> {
        let cfg_path = dir.join("config.toml");
        let mut exp = Experiment::load(&cfg_path)?;
        if let Some(n) = generations {
            exp.generations = n;
        }
        let cp_path = dir.join("checkpoint.json");
        let text = std::fs::read_to_string(&cp_path).map_err(io_err(&cp_path))?;
        let cp: Checkpoint = serde_json::from_str(&text).map_err(|e| {
            EvolveError::Config(format!(
                "{}:{}:{}: {e}",
                cp_path.display(),
                e.line(),
                e.column()
            ))
        })?;
        if generations.is_some() {
            let text =
                toml::to_string_pretty(&exp).map_err(|e| EvolveError::Config(e.to_string()))?;
            write_atomic(&cfg_path, text.as_bytes()).map_err(io_err(&cfg_path))?;
        }
        Self::begin(exp, dir, Some(cp))
    }

    fn elapsed(&self) -> f64 {
        self.elapsed_before + self.started.elapsed().as_secs_f64()
    }

    pub fn done(&self) -> bool {
        self.ga.generation >= self.exp.generations
    }

    /// Runs one generation and writes the run's files.
    pub fn step(&mut self) -> Result<&GenStats, EvolveError> {
        self.ga.step(&self.eval);
        let s = self.ga.stats(self.elapsed());
        self.stats.push(s);
        self.save()?;
        Ok(self.stats.last().expect("just pushed"))
    }

    /// The generation in which the best-so-far was first scored.
    pub fn best_generation(&self) -> u64 {
        self.ga.best.scored_at
    }

    /// Writes best.tree, stats.csv, the fitness plot and the checkpoint (each atomically).
    pub fn save(&self) -> Result<(), EvolveError> {
        let g = &self.grammar;
        let mut meta = TreeMeta::new(g);
        meta.fitness = Some(self.ga.best.fitness);
        meta.generation = Some(self.best_generation());
        meta.seed = Some(self.exp.seed);
        meta.template = self.exp.template.clone();
        let best = self.dir.join("best.tree");
        treefile::save(&best, g, &self.ga.best.tree, &meta).map_err(io_err(&best))?;

        let mut csv = String::from(GenStats::CSV_HEADER);
        csv.push('\n');
        for s in &self.stats {
            csv.push_str(&s.csv_row());
            csv.push('\n');
        }
        let p = self.dir.join("stats.csv");
        write_atomic(&p, csv.as_bytes()).map_err(io_err(&p))?;

        let svg = crate::plot::fitness_svg(&self.stats, &self.exp.name, self.exp.fitness);
        let p = self.dir.join("fitness.svg");
        write_atomic(&p, svg.as_bytes()).map_err(io_err(&p))?;
        let png = crate::plot::fitness_png(&self.stats, &self.exp.name, self.exp.fitness);
        let p = self.dir.join("fitness.png");
        write_atomic(&p, &png).map_err(io_err(&p))?;

        let save_ind = |i: &gp::ga::Individual| SavedIndividual {
            tree: treefile::to_string(
                g,
                &i.tree,
                &TreeMeta {
                    template: self.exp.template.clone(),
                    ..TreeMeta::new(g)
                },
            ),
            fitness_bits: format!("{:016x}", i.fitness.to_bits()),
            scored_at: i.scored_at,
        };
        let cp = Checkpoint {
            generation: self.ga.generation,
            rng_seed: hex(&self.ga.rng.get_seed()),
            rng_stream: self.ga.rng.get_stream(),
            rng_word_pos: self.ga.rng.get_word_pos().to_string(),
            population: self.ga.population.iter().map(save_ind).collect(),
            best: save_ind(&self.ga.best),
            stats: self.stats.clone(),
            evaluations: self.ga.evaluations,
            cache_hits: self.ga.cache_hits,
            elapsed: self.elapsed(),
        };
        let text = serde_json::to_string(&cp).map_err(|e| EvolveError::Config(e.to_string()))?;
        let p = self.dir.join("checkpoint.json");
        write_atomic(&p, text.as_bytes()).map_err(io_err(&p))?;
        Ok(())
    }

    /// Trajectory pictures of the best controller on every map: best.svg and best.png.
    pub fn pictures(&self) -> Result<Vec<Episode>, EvolveError> {
        let eps = self.eval.episodes(&self.ga.best.tree, true);
        let titles: Vec<String> = self
            .eval
            .maps
            .iter()
            .zip(&eps)
            .map(|(m, e)| episode_title(m, e))
            .collect();
        let panels: Vec<crate::sim::render::Panel> = self
            .eval
            .maps
            .iter()
            .zip(&eps)
            .zip(&titles)
            .map(|((m, e), t)| crate::sim::render::Panel {
                map: m,
                trace: e.trace.as_deref(),
                title: t,
            })
            .collect();
        crate::sim::render::write_svg(&self.dir.join("best.svg"), &panels)?;
        crate::sim::render::write_png(&self.dir.join("best.png"), &panels)?;
        Ok(eps)
    }
}

/// A panel title: the map and what happened on it.
pub fn episode_title(m: &Map, e: &Episode) -> String {
    let outcome = match e.time_to_goal {
        Some(t) => format!("goal at {t:.1} s"),
        None => format!("{:.2} m short", e.final_distance),
    };
    format!("{}: {outcome}, {} collisions", m.name, e.collisions)
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_errors_name_the_key_and_position() {
        let src = "name = \"x\"\npopulation = 1\n";
        let err = Experiment::parse(src, Path::new("exp.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("exp.toml:2:1"), "{err}");
        assert!(err.contains("`population`: needs at least 2"), "{err}");
        let src = "name = \"x\"\npopulaton = 30\n";
        let err = Experiment::parse(src, Path::new("exp.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("exp.toml:2:1") && err.contains("unknown field `populaton`"),
            "{err}"
        );
        let src = "fitness = \"f9\"\n";
        let err = Experiment::parse(src, Path::new("exp.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("exp.toml:1:11") && err.contains("f9"), "{err}");
    }

    #[test]
    fn default_round_trips_through_toml() {
        let d = Experiment::default();
        let text = toml::to_string_pretty(&d).unwrap();
        let back = Experiment::parse(&text, Path::new("d.toml")).unwrap();
        assert_eq!(back, d);
    }
}
