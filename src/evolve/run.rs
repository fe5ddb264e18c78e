//! A run: an experiment evolving in its run directory, one generation per [`Run::step`],
//! with every file rewritten atomically after each generation (best.tree, stats.csv, the
//! fitness plot, history.jsonl, the checkpoint), and resumed exactly from its checkpoint.

use super::checkpoint::Checkpoint;
use super::distrib::Farm;
use super::error::EvolveError;
use super::evaluator::{load_experiment_map, load_suite, suite_spec, SimEvaluator};
use super::experiment::{relative_to, ConfigError, Experiment};
use super::history::History;
use super::run_dir::RunDir;
use crate::files::tree_file::{self, TreeMeta};
use crate::files::write_atomic;
use crate::gp::ga::Individual;
use crate::gp::ga::{EliteRescore, Evaluator};
use crate::gp::islands::Islands;
use crate::gp::stats::GenStats;
use crate::grammar::{Grammar, Language, Selection, Template, MAX_TREE_HEIGHT};
use crate::render::{self, Panel};
use crate::sim::{Episode, Map};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

mod finish;

/// What to do when the run directory exists already.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Existing {
    /// Refuse: a run is continued with `--resume`, and gpc never overwrites files it did not
    /// write.
    #[default]
    Refuse,
    /// Replace the run's files (`--force`).
    Overwrite,
}

/// A run in its directory.
pub struct Run {
    dir: RunDir,
    exp: Experiment,
    grammar: Arc<Grammar>,
    eval: SimEvaluator,
    /// Other processes that simulate the episodes, if the run is distributed.
    farm: Option<Box<dyn Farm>>,
    ga: Islands,
    stats: Vec<GenStats>,
    /// Each generation's best, for viewers only: the GA never reads it back.
    history: History,
    started: Instant,
    elapsed_before: f64,
    /// The final controller chosen on the validation suites ([`Run::finish`]).
    chosen: Option<Individual>,
}

impl Run {
    /// Starts a run of `exp` in `dir`; relative paths in `exp` are taken from `base`.
    pub fn start(
        exp: Experiment,
        base: &Path,
        dir: PathBuf,
        existing: Existing,
    ) -> Result<Run, EvolveError> {
        Self::start_with(exp, base, dir, existing, None)
    }

    /// [`Run::start`], with the episodes simulated by `farm` if given: once the run directory
    /// is written, the farm's workers read it; the results are those of the one-process run.
    pub fn start_with(
        exp: Experiment,
        base: &Path,
        dir: PathBuf,
        existing: Existing,
        farm: Option<Box<dyn Farm>>,
    ) -> Result<Run, EvolveError> {
        exp.validate().map_err(|e| exp.locate(e))?;
        check_out_dir(&dir, existing)?;
        let gpath = exp.grammar_path(base)?;
        let include = exp.include.as_deref().map(|p| relative_to(base, p));
        let grammar = load_grammar(&exp, &gpath, include.as_deref())?;
        template_of(&exp, &grammar)?;
        let maps = exp
            .maps
            .iter()
            .map(|m| load_experiment_map(&exp, m, base))
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(table) = &exp.robot {
            // Here, while the experiment knows its file, so that the error has its line.
            for m in &maps {
                super::evaluator::override_robot(&mut m.clone(), table)
                    .map_err(|e| exp.locate(e))?;
            }
        }
        check_bench_suites(&exp, base)?;
        let run_dir = RunDir::new(&dir);
        let mut exp = exp;
        for suites in [
            &mut exp.train_suites,
            &mut exp.validation_suites,
            &mut exp.test_suites,
        ] {
            // Folders and lists travel as absolute paths, so the run loads from anywhere.
            for s in suites.iter_mut() {
                *s = suite_spec(s, base);
            }
        }
        let effective = copy_inputs(&exp, &run_dir, &gpath, &grammar, &maps)?;
        Self::begin(effective, run_dir, None, farm)
    }

    /// Checks that `exp` can run (relative paths from `base`): its values, grammar, selection,
    /// template, maps and robot override, without writing anything.
    pub fn check(exp: &Experiment, base: &Path) -> Result<(), EvolveError> {
        exp.validate().map_err(|e| exp.locate(e))?;
        let gpath = exp.grammar_path(base)?;
        let include = exp.include.as_deref().map(|p| relative_to(base, p));
        let grammar = Arc::new(load_grammar(exp, &gpath, include.as_deref())?);
        language_of(exp, grammar.clone())?;
        template_of(exp, &grammar)?;
        SimEvaluator::new(grammar, exp, base)?;
        check_bench_suites(exp, base)?;
        Ok(())
    }

    /// Continues the run in `dir` from its last checkpoint, up to `generations` if given. A
    /// run killed before its first checkpoint starts again from its seed, which gives the same
    /// result.
    pub fn resume(dir: &Path, generations: Option<u64>) -> Result<Run, EvolveError> {
        Self::resume_with(dir, generations, None)
    }

    /// [`Run::resume`], with the episodes simulated by `farm` if given (any number of
    /// workers: they hold nothing from one generation to the next).
    pub fn resume_with(
        dir: &Path,
        generations: Option<u64>,
        farm: Option<Box<dyn Farm>>,
    ) -> Result<Run, EvolveError> {
        let run_dir = RunDir::new(dir);
        let cfg_path = run_dir.config();
        if RunDir::is_unstarted(dir) {
            return Err(EvolveError::OutDir {
                path: dir.display().to_string(),
                message: "the run was stopped before it wrote config.toml, so there is nothing \
                          to resume: start it again with the same command and --out pointing \
                          here (it takes this folder back)"
                    .into(),
            });
        }
        let mut exp = Experiment::load(&cfg_path)?;
        crate::files::atomic::remove_stale_temporaries(dir).map_err(super::error::io_err(dir))?;
        if let Some(n) = generations {
            exp.generations = n;
            exp.validate().map_err(|e| exp.locate(e))?;
            write_atomic(&cfg_path, exp.to_toml().as_bytes())
                .map_err(super::error::io_err(&cfg_path))?;
        }
        let cp_path = run_dir.checkpoint();
        let cp = if cp_path.exists() {
            Some(Checkpoint::load(&cp_path)?)
        } else {
            None
        };
        Self::begin(exp, run_dir, cp, farm)
    }

    /// Builds the language, evaluator and GA from an effective config in `dir`; a fresh GA
    /// unless a checkpoint is given.
    fn begin(
        exp: Experiment,
        dir: RunDir,
        checkpoint: Option<Checkpoint>,
        mut farm: Option<Box<dyn Farm>>,
    ) -> Result<Run, EvolveError> {
        let root = dir.root().to_path_buf();
        let gpath = root.join(exp.grammar.as_deref().unwrap_or(Path::new("grammar.cfg")));
        let include = exp.include.as_deref().map(|p| root.join(p));
        let grammar = Arc::new(Grammar::load_with(&gpath, include.as_deref())?);
        let lang = Arc::new(language_of(&exp, grammar.clone())?);
        let template = template_of(&exp, &grammar)?;
        let eval = SimEvaluator::new(grammar.clone(), &exp, &root)?;
        if let Some(f) = farm.as_mut() {
            f.attach(&root, exp.template.as_deref())
                .map_err(|error| farm_error(error, &dir, None))?;
        }
        let ev: &dyn Evaluator = match &farm {
            Some(f) => f.as_ref(),
            None => &eval,
        };
        let cfg = exp.ga_config();
        let resumed = checkpoint.is_some();
        let saved = checkpoint.as_ref().map(|cp| cp.generation());
        let (ga, stats, elapsed_before) = match checkpoint {
            None => {
                let isl = exp.islands.clone();
                let ga = Islands::new(lang, template, cfg, isl, exp.seed, ev)?;
                (ga, Vec::new(), 0.0)
            }
            Some(cp) => {
                let snapshots = cp.snapshots(&grammar, &dir.checkpoint())?;
                let mut ga = Islands::restore(lang, template, cfg, exp.islands.clone(), snapshots)?;
                if exp.rescore_elite != EliteRescore::Never {
                    ga.rescore_all(ev);
                }
                (ga, cp.stats, cp.elapsed)
            }
        };
        farm_ok(farm.as_deref(), &dir, saved)?;
        // A resumed run keeps the history up to its checkpoint; a fresh one starts it anew.
        let history = History::load_through(&dir.history(), resumed.then(|| ga.generation()));
        let mut run = Run {
            dir,
            exp,
            grammar,
            eval,
            farm,
            ga,
            stats,
            history,
            started: Instant::now(),
            elapsed_before,
            chosen: None,
        };
        if run.stats.is_empty() {
            let s = run.ga.stats(run.elapsed());
            run.stats.push(s);
            run.record_history();
            run.save()?;
        }
        Ok(run)
    }

    fn elapsed(&self) -> f64 {
        self.elapsed_before + self.started.elapsed().as_secs_f64()
    }

    pub fn dir(&self) -> &RunDir {
        &self.dir
    }

    /// The effective experiment.
    pub fn experiment(&self) -> &Experiment {
        &self.exp
    }

    /// The GA: its islands (one, unless the experiment asks for more).
    pub fn ga(&self) -> &Islands {
        &self.ga
    }

    pub fn evaluator(&self) -> &SimEvaluator {
        &self.eval
    }

    pub fn done(&self) -> bool {
        self.ga.generation() >= self.exp.generations
    }

    /// The processes that simulate the episodes, if the run is distributed.
    pub fn farm(&self) -> Option<&dyn Farm> {
        self.farm.as_deref()
    }

    /// Runs one generation and writes the run's files. If the farm fails, nothing is
    /// written: the files and the checkpoint stay those of the last generation.
    pub fn step(&mut self) -> Result<&GenStats, EvolveError> {
        let ev: &dyn Evaluator = match &self.farm {
            Some(f) => f.as_ref(),
            None => &self.eval,
        };
        self.ga.step(ev);
        farm_ok(
            self.farm.as_deref(),
            &self.dir,
            Some(self.ga.generation() - 1),
        )?;
        let s = self.ga.stats(self.elapsed());
        self.stats.push(s);
        self.record_history();
        self.save()?;
        Ok(self.stats.last().expect("just pushed"))
    }

    /// The generation in which the best-so-far was first scored.
    pub fn best_generation(&self) -> u64 {
        self.ga.best().scored_at
    }

    /// Notes the current generation's best in the history.
    fn record_history(&mut self) {
        let best = self.ga.current_best();
        self.history
            .record(&self.grammar, self.ga.generation(), best);
    }

    /// Writes best.tree, stats.csv, the fitness plot, the history and the checkpoint (each
    /// atomically; the checkpoint last, so that a resume cuts the history back to it).
    pub fn save(&self) -> Result<(), EvolveError> {
        self.save_best()?;
        self.save_stats()?;
        let h = self.dir.history();
        self.history.write(&h).map_err(super::error::io_err(&h))?;
        if let Some(archive_add) = self.exp.selection.archive_add() {
            let archives: Vec<&[_]> = self.ga.islands().iter().map(|g| g.archive()).collect();
            let p = self.dir.archive_csv();
            let csv = crate::gp::novelty::archive_csv(&archives, archive_add);
            write_atomic(&p, csv.as_bytes()).map_err(super::error::io_err(&p))?;
        }
        let checkpoint = Checkpoint::new(
            &self.ga.snapshot(),
            &self.stats,
            self.elapsed(),
            &self.grammar,
            self.exp.template.as_deref(),
        );
        let p = self.dir.checkpoint();
        write_atomic(&p, checkpoint.to_json().as_bytes()).map_err(super::error::io_err(&p))
    }

    /// The final controller: the one chosen on the validation suites, else the GA's best.
    pub fn best(&self) -> &Individual {
        self.chosen.as_ref().unwrap_or(self.ga.best())
    }

    fn save_best(&self) -> Result<(), EvolveError> {
        let g = &self.grammar;
        let best = self.best();
        let meta = TreeMeta {
            fitness: Some(best.fitness),
            generation: Some(best.scored_at),
            seed: Some(self.exp.seed),
            template: self.exp.template.clone(),
            ..TreeMeta::new(g)
        };
        let path = self.dir.best_tree();
        tree_file::save(&path, g, &best.tree, &meta).map_err(super::error::io_err(&path))
    }

    fn save_stats(&self) -> Result<(), EvolveError> {
        let mut csv = String::from(GenStats::CSV_HEADER);
        csv.push('\n');
        for s in &self.stats {
            csv.push_str(&s.csv_row());
            csv.push('\n');
        }
        let files: [(PathBuf, Vec<u8>); 3] = [
            (self.dir.stats_csv(), csv.into_bytes()),
            (
                self.dir.fitness_svg(),
                render::fitness_svg(&self.stats, &self.exp.name, self.exp.fitness).into_bytes(),
            ),
            (
                self.dir.fitness_png(),
                render::fitness_png(&self.stats, &self.exp.name, self.exp.fitness),
            ),
        ];
        for (p, bytes) in files {
            write_atomic(&p, &bytes).map_err(super::error::io_err(&p))?;
        }
        Ok(())
    }

    /// Trajectory pictures of the best controller on every map: best.svg and best.png.
    pub fn pictures(&self) -> Result<Vec<Episode>, EvolveError> {
        let eps = self.eval.episodes(&self.best().tree, true);
        let maps = self.eval.maps();
        write_pictures(maps, &eps, &self.dir.best_svg(), &self.dir.best_png())?;
        Ok(eps)
    }
}

/// The evaluator of the run in `dir`, built from its effective experiment as the run builds
/// its own: what every rank of a distributed run simulates with.
pub fn run_evaluator(dir: &RunDir) -> Result<SimEvaluator, EvolveError> {
    let exp = Experiment::load(&dir.config())?;
    let root = dir.root();
    let gpath = root.join(exp.grammar.as_deref().unwrap_or(Path::new("grammar.cfg")));
    let include = exp.include.as_deref().map(|p| root.join(p));
    let grammar = Arc::new(Grammar::load_with(&gpath, include.as_deref())?);
    SimEvaluator::new(grammar, &exp, root)
}

fn farm_error(error: super::distrib::FarmError, dir: &RunDir, saved: Option<u64>) -> EvolveError {
    EvolveError::Farm {
        error,
        dir: dir.root().display().to_string(),
        saved,
    }
}

/// An error if the farm has failed; `saved` is the generation the run's files hold (none
/// before the first checkpoint).
fn farm_ok(farm: Option<&dyn Farm>, dir: &RunDir, saved: Option<u64>) -> Result<(), EvolveError> {
    match farm.and_then(|f| f.failure()) {
        None => Ok(()),
        Some(error) => Err(farm_error(error, dir, saved)),
    }
}

/// Trajectory pictures of episodes on their maps, titled with each outcome.
pub fn write_pictures(
    maps: &[Map],
    eps: &[Episode],
    svg: &Path,
    png: &Path,
) -> Result<(), EvolveError> {
    let titles: Vec<String> = maps
        .iter()
        .zip(eps)
        .map(|(m, e)| episode_title(m, e))
        .collect();
    let panels: Vec<Panel> = maps
        .iter()
        .zip(eps)
        .zip(&titles)
        .map(|((m, e), t)| Panel {
            map: m,
            trace: e.trace.as_deref(),
            title: t,
        })
        .collect();
    render::write_svg(svg, &panels)?;
    render::write_png(png, &panels)?;
    Ok(())
}

/// A panel title: the map and what happened on it.
pub fn episode_title(m: &Map, e: &Episode) -> String {
    let outcome = match e.time_to_goal {
        Some(t) => format!("goal at {t:.1} s"),
        None => format!("{:.2} m short", e.final_distance),
    };
    format!("{}: {outcome}, {} collisions", m.name, e.collisions)
}

/// The experiment's grammar; a grammar or included tree that cannot be read is an error at the
/// experiment's line naming it, a bad grammar one at its own place.
fn load_grammar(
    exp: &Experiment,
    gpath: &Path,
    include: Option<&Path>,
) -> Result<Grammar, EvolveError> {
    use crate::grammar::GrammarError;
    Grammar::load_with(gpath, include).map_err(|e| match e {
        GrammarError::Source(s) if !matches!(s, crate::syntax::SourceError::Encoding(_)) => {
            let key = match include {
                Some(i) if s.to_string().contains(&i.display().to_string()) => "include",
                _ => "grammar",
            };
            let value = match key {
                "include" => exp.include.as_deref(),
                _ => exp.grammar.as_deref(),
            };
            let value = value.map_or(String::new(), |p| p.display().to_string());
            EvolveError::Config(exp.locate_value(key, &value, s.to_string()))
        }
        e => EvolveError::Grammar(e),
    })
}

/// The experiment's template in `grammar`, if it names one; an unknown name is an error at the
/// experiment's `template` key.
/// The experiment's language; a subset or input the grammar lacks is an error at its key.
fn language_of(exp: &Experiment, grammar: Arc<Grammar>) -> Result<Language, EvolveError> {
    let known = grammar.subsets();
    if let Some(s) = exp.subsets.iter().find(|s| !known.contains(s)) {
        return Err(exp
            .locate(ConfigError::new(
                "subsets",
                format!(
                    "subset {s} is not in {} (it has {known:?})",
                    grammar.path.display()
                ),
            ))
            .into());
    }
    let unknown = exp
        .inputs
        .iter()
        .flatten()
        .find(|n| grammar.input(n).is_none());
    if let Some(n) = unknown {
        return Err(exp
            .locate_value(
                "inputs",
                n,
                format!(
                    "`inputs`: {} declares no input `{n}`",
                    grammar.path.display()
                ),
            )
            .into());
    }
    let sel = Selection {
        subsets: exp.subsets.clone(),
        inputs: exp.inputs.clone(),
    };
    Ok(Language::new(grammar, &sel)?)
}

fn template_of(exp: &Experiment, grammar: &Grammar) -> Result<Option<Template>, ConfigError> {
    let Some(name) = &exp.template else {
        return Ok(None);
    };
    match grammar.template(name) {
        Some(t) => match &t.unavailable {
            None => {
                check_room_below(exp, grammar, t)?;
                Ok(Some(t.clone()))
            }
            Some(d) => Err(exp.locate(ConfigError::new(
                "template",
                format!("template `{name}` cannot be used:\nerror: {d}"),
            ))),
        },
        None => {
            let known: Vec<&str> = grammar.templates.iter().map(|t| t.name.as_str()).collect();
            Err(exp.locate(ConfigError::new(
                "template",
                format!(
                    "{} has no template `{name}` (it has {})",
                    grammar.path.display(),
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
            )))
        }
    }
}

/// Refuses a `max_depth` that would let the subtrees evolved in the template's holes make
/// trees past [`MAX_TREE_HEIGHT`], which gpc could write but not read back.
fn check_room_below(exp: &Experiment, g: &Grammar, t: &Template) -> Result<(), ConfigError> {
    let Some(hole) = t.depths(g).deepest_hole else {
        return Ok(());
    };
    if hole + exp.max_depth <= MAX_TREE_HEIGHT {
        return Ok(());
    }
    Err(exp.locate(ConfigError::new(
        "max_depth",
        format!(
            "{} below the holes of template `{}`, the deepest of them {hole} steps down, makes \
             trees up to {} deep; a tree gpc writes may be at most {MAX_TREE_HEIGHT} deep, so \
             max_depth may be at most {} with this template",
            exp.max_depth,
            t.name,
            hole + exp.max_depth,
            MAX_TREE_HEIGHT.saturating_sub(hole)
        ),
    )))
}

/// Refuses to write into a folder that holds a run or other files, unless told to.
fn check_out_dir(dir: &Path, existing: Existing) -> Result<(), EvolveError> {
    let occupied = match std::fs::read_dir(dir) {
        Ok(mut entries) => entries.next().is_some(),
        Err(_) => false,
    };
    if !occupied || existing == Existing::Overwrite {
        return Ok(());
    }
    if RunDir::is_unstarted(dir) {
        // A run killed before it wrote its config: its copies are made again from scratch.
        for e in std::fs::read_dir(dir).map_err(super::error::io_err(dir))? {
            let p = e.map_err(super::error::io_err(dir))?.path();
            let gone = if p.is_dir() {
                std::fs::remove_dir_all(&p)
            } else {
                std::fs::remove_file(&p)
            };
            gone.map_err(super::error::io_err(&p))?;
        }
        return Ok(());
    }
    let what = if RunDir::is_run(dir) {
        "holds a run already: continue it with `gpc evolve --resume`, or replace it with --force"
    } else {
        "is not empty: give a new or empty folder with --out (or --force to write into it)"
    };
    Err(EvolveError::OutDir {
        path: dir.display().to_string(),
        message: what.to_string(),
    })
}

/// Copies the grammar, the included tree and the maps into the run directory and writes the
/// effective experiment, whose paths point at the copies.
fn copy_inputs(
    exp: &Experiment,
    dir: &RunDir,
    gpath: &Path,
    grammar: &Grammar,
    maps: &[Map],
) -> Result<Experiment, EvolveError> {
    // The copied grammar must load from the run directory, so an included tree travels with
    // it, whether or not this run evolves the template. The copy reads every include from
    // that one file (as `--include` does), so templates including different trees could not
    // load from it: that is refused here, before anything is written.
    let mut included: Vec<&Path> = Vec::new();
    for p in grammar.templates.iter().flat_map(|t| &t.includes) {
        if !included.contains(&p.as_path()) {
            included.push(p);
        }
    }
    if included.len() > 1 {
        let files: Vec<String> = included.iter().map(|p| p.display().to_string()).collect();
        return Err(EvolveError::Includes {
            grammar: gpath.display().to_string(),
            files: files.join(", "),
        });
    }
    let root = dir.root();
    std::fs::create_dir_all(root).map_err(super::error::io_err(root))?;
    let gsrc = crate::syntax::read_text(gpath)?;
    let gcopy = dir.grammar();
    write_atomic(&gcopy, gsrc.as_bytes()).map_err(super::error::io_err(&gcopy))?;
    let mut effective = exp.clone();
    effective.origin = None;
    effective.grammar = Some("grammar.cfg".into());
    if let Some(inc) = included.first() {
        let text = crate::syntax::read_text(inc)?;
        let p = dir.include();
        write_atomic(&p, text.as_bytes()).map_err(super::error::io_err(&p))?;
        effective.include = Some("include.tree".into());
    }
    let map_dir = dir.maps();
    std::fs::create_dir_all(&map_dir).map_err(super::error::io_err(&map_dir))?;
    effective.maps.clear();
    for (i, m) in maps.iter().enumerate() {
        let name = format!("{i}-{}.toml", sanitize(&m.name));
        m.save_toml(&map_dir.join(&name))?;
        effective.maps.push(PathBuf::from("maps").join(name));
    }
    let cfg = dir.config();
    write_atomic(&cfg, effective.to_toml().as_bytes()).map_err(super::error::io_err(&cfg))?;
    Ok(effective)
}

/// Loads the validation and test suites once before a run, so a bad name fails at its key
/// now rather than after the last generation.
fn check_bench_suites(exp: &Experiment, base: &Path) -> Result<(), EvolveError> {
    for (key, specs) in [
        ("validation_suites", &exp.validation_suites),
        ("test_suites", &exp.test_suites),
    ] {
        for spec in specs {
            load_suite(spec, base).map_err(|m| exp.locate_value(key, spec, m))?;
        }
    }
    Ok(())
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
