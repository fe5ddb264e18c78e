//! `gpc evolve` and `gpc report`: an evolution in its run directory, with a progress bar, a
//! clean stop on Ctrl-C, SIGTERM or SIGHUP, and the report of a finished or stopped run.

use super::common::{load_tree, out, outln, GrammarArg};
use anyhow::{bail, Context, Result};
use gpc::engine::Engine;
use gpc::evolve::distrib::Farm;
use gpc::evolve::{episode_title, quality, Existing, Experiment, Run, RunDir, SimEvaluator};
use gpc::fitness::FitnessFn;
use gpc::gp::ga::Evaluator as _;
use gpc::sim::{Episode, Map};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// The exit status of a run stopped cleanly by Ctrl-C, SIGTERM or SIGHUP (128 + SIGINT, as
/// shells report Ctrl-C): the run stops at the end of its generation and resumes exactly.
pub const INTERRUPTED: u8 = 130;

#[derive(clap::Args, Debug)]
pub struct EvolveArgs {
    /// The grammar file (overrides the experiment's `grammar`). Without --config: the thesis's
    /// structure-free set-up on this grammar; without both, the embedded evolution recipe
    /// (examples/recipe.toml).
    pub grammar: Option<PathBuf>,
    /// An experiment file (TOML); flags override its values.
    #[arg(long, short = 'c')]
    pub config: Option<PathBuf>,
    /// Continue the run in this directory from its last checkpoint.
    #[arg(long, conflicts_with_all = ["config", "grammar", "force"])]
    pub resume: Option<PathBuf>,
    /// The run directory (default runs/NAME-TIMESTAMP); it must be new or empty.
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// Write into --out even if it holds a run or other files.
    #[arg(long)]
    pub force: bool,
    /// Check the experiment (values, grammar, template, maps) and stop without evolving.
    #[arg(long, conflicts_with = "resume")]
    pub dry_run: bool,
    /// The seed of every random choice (same seed, same run).
    #[arg(long)]
    pub seed: Option<u64>,
    /// S: population size.
    #[arg(long)]
    pub population: Option<usize>,
    /// N_gen: generations after the initial one (with --resume: the new total).
    #[arg(long)]
    pub generations: Option<u64>,
    /// Evaluation threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar or summary.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Map files, replacing the experiment's.
    #[arg(long, num_args = 1..)]
    pub maps: Vec<PathBuf>,
    /// Fitness function: f1..f6 (thesis eqs. 1–6).
    #[arg(long)]
    pub fitness: Option<FitnessFn>,
    /// Seconds per episode.
    #[arg(long)]
    pub t_sim: Option<f64>,
    /// P_mut: probability that an offspring is mutated.
    #[arg(long)]
    pub p_mut: Option<f64>,
    /// P_cross: probability that two parents are crossed rather than copied.
    #[arg(long)]
    pub p_cross: Option<f64>,
    /// Gaussian mutation of evolved constants with this sigma (a share of each constant's
    /// range), for half the mutations of trees that have them: `[constant_mutation]`.
    #[arg(long, value_name = "SIGMA")]
    pub constant_mutation: Option<f64>,
    /// Production subsets, e.g. 1,2.
    #[arg(long, value_delimiter = ',')]
    pub subsets: Vec<u32>,
    /// Evolve only the holes of this template of the grammar.
    #[arg(long)]
    pub template: Option<String>,
    /// A .tree file to read in place of every include(...) of the grammar's templates (its k-th
    /// evolved part for include(FILE, k)).
    #[arg(long)]
    pub include: Option<PathBuf>,
    /// interp, jit, or auto (the JIT only for programs that run long enough to repay it).
    #[arg(long)]
    pub engine: Option<Engine>,
    /// Farm the episodes out to the other ranks of an MPI job (`mpirun -n N gpc evolve ...
    /// --mpi`; implied when mpirun starts several processes): rank 0 runs the GA and alone
    /// writes files; the results are those of the one-process run. Needs a gpc built with
    /// `--features mpi` (docs/cluster.md).
    #[arg(long)]
    pub mpi: bool,
    /// With MPI: seconds rank 0 waits for a word from a worker that holds work before it
    /// ends the run, naming the worker.
    #[arg(long, default_value_t = 60.0)]
    pub mpi_timeout: f64,
}

/// Builds the experiment: embedded default < config file < flags. Returns it with the folder
/// its relative paths are taken from. The embedded default is the recipe when neither a
/// config nor a grammar is given, and the thesis's structure-free set-up on a given grammar.
fn experiment(a: &EvolveArgs) -> Result<(Experiment, PathBuf)> {
    let (mut exp, base) = match (&a.config, &a.grammar) {
        (Some(p), _) => (
            Experiment::load(p)?,
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        (None, None) => Experiment::recipe()?,
        (None, Some(_)) => (Experiment::default(), PathBuf::new()),
    };
    let cwd_rel = |p: &PathBuf| -> PathBuf {
        // Flags are relative to the working directory; the experiment's base is its folder.
        if base.as_os_str().is_empty() || p.is_absolute() {
            p.clone()
        } else {
            std::env::current_dir()
                .map(|d| d.join(p))
                .unwrap_or_else(|_| p.clone())
        }
    };
    if let Some(g) = &a.grammar {
        exp.grammar = Some(cwd_rel(g));
    }
    if !a.maps.is_empty() {
        exp.maps = a.maps.iter().map(cwd_rel).collect();
    }
    if let Some(i) = &a.include {
        exp.include = Some(cwd_rel(i));
    }
    if !a.subsets.is_empty() {
        exp.subsets = a.subsets.clone();
    }
    exp.seed = a.seed.unwrap_or(exp.seed);
    exp.population = a.population.unwrap_or(exp.population);
    exp.generations = a.generations.unwrap_or(exp.generations);
    exp.fitness = a.fitness.unwrap_or(exp.fitness);
    exp.t_sim = a.t_sim.unwrap_or(exp.t_sim);
    exp.p_mut = a.p_mut.unwrap_or(exp.p_mut);
    exp.p_cross = a.p_cross.unwrap_or(exp.p_cross);
    if let Some(sigma) = a.constant_mutation {
        let share = exp.constant_mutation.map_or(0.5, |c| c.share);
        exp.constant_mutation = Some(gpc::gp::ConstantMutation { sigma, share });
    }
    exp.engine = a.engine.unwrap_or(exp.engine);
    exp.template = a.template.clone().or(exp.template);
    exp.validate().map_err(|e| exp.locate(e))?;
    Ok((exp, base))
}

/// `YYYYMMDD-HHMMSS` in UTC (jiff's formatting: no calendar arithmetic written here).
fn timestamp() -> String {
    jiff::Timestamp::now().strftime("%Y%m%d-%H%M%S").to_string()
}

fn progress_bar(run: &Run, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let total = run.experiment().generations;
    let b = indicatif::ProgressBar::new(total);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:30}] gen {pos}/{len}  {msg}  {elapsed_precise} ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    b.set_prefix(run.experiment().name.clone());
    b.set_position(run.ga().generation().min(total));
    b
}

pub fn evolve(a: EvolveArgs) -> Result<ExitCode> {
    // Before any work, so that Ctrl-C during generation 0 stops cleanly too.
    ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst))
        .context("cannot install the Ctrl-C handler")?;
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global()
            .context("cannot set the thread count")?;
    }
    let job = super::mpi::join(a.mpi, a.mpi_timeout)?;
    super::mpi::run_in(job, |farm| evolve_run(&a, farm))
}

/// The run of `gpc evolve` on rank 0 (or alone), its episodes simulated by `farm` if given.
fn evolve_run(a: &EvolveArgs, farm: Option<Box<dyn Farm>>) -> Result<ExitCode> {
    let mut run = match &a.resume {
        Some(dir) => Run::resume_with(dir, a.generations, farm)?,
        None => {
            let (exp, base) = experiment(a)?;
            if a.dry_run {
                Run::check(&exp, &base)?;
                if !a.quiet {
                    outln!("{}: the experiment is ready to run", exp.name)?;
                }
                return Ok(ExitCode::SUCCESS);
            }
            let dir = a.out.clone().unwrap_or_else(|| {
                PathBuf::from("runs").join(format!("{}-{}", exp.name, timestamp()))
            });
            let existing = if a.force {
                Existing::Overwrite
            } else {
                Existing::Refuse
            };
            Run::start_with(exp, &base, dir, existing, farm)?
        }
    };
    let bar = progress_bar(&run, a.quiet);
    let started = std::time::Instant::now();
    let steps0 = run.ga().steps();
    while !run.done() {
        if STOP.load(Ordering::SeqCst) {
            bar.abandon();
            gpc::note!(
                "stopped after generation {}; continue with: gpc evolve --resume {}",
                run.ga().generation(),
                run.dir().root().display()
            );
            return Ok(ExitCode::from(INTERRUPTED));
        }
        let s = run.step()?.clone();
        let rate = (s.steps - steps0) as f64 / started.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!(
            "best {:.4}  mean {:.4}  {:.0}k steps/s",
            s.best_so_far,
            s.mean,
            rate / 1000.0
        ));
        bar.set_position(s.generation);
    }
    bar.finish();
    if let (Some(f), false) = (run.farm(), a.quiet) {
        gpc::note!("farm: {}", f.stats());
    }
    let quiet = a.quiet;
    let bench = run.finish(&|m: &str| {
        if !quiet {
            gpc::note!("{m}");
        }
    })?;
    let eps = run.pictures()?;
    if !a.quiet {
        let dir = run.dir();
        outln!(
            "best fitness {} (generation {}) in {}",
            run.best().fitness,
            run.best().scored_at,
            dir.best_tree().display()
        )?;
        if let Some(text) = &bench {
            out!("{text}")?;
        }
        for (m, e) in run.evaluator().maps().iter().zip(&eps) {
            outln!("  {}", episode_title(m, e))?;
        }
        outln!(
            "pictures: {}, {}; statistics: {}",
            dir.best_svg().display(),
            dir.fitness_svg().display(),
            dir.stats_csv().display()
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Run directories; several are compared side by side.
    #[arg(required = true, num_args = 1..)]
    pub runs: Vec<PathBuf>,
    /// Draw the runs' search-quality curves (their quality.csv) to this SVG: runs whose
    /// experiments differ only in the seed are one method, drawn as its median over them
    /// and the band from the lowest to the highest.
    #[arg(long, value_name = "FILE.svg")]
    pub quality_plot: Option<PathBuf>,
}

/// One run's best controller re-simulated exactly as the run trained it.
pub struct Rerun {
    pub exp: Experiment,
    pub tree: gpc::files::TreeFile,
    pub maps: Vec<Map>,
    pub episodes: Vec<Episode>,
    /// The fitness of the re-simulated episodes, scored in the generation the tree was found.
    pub rescored: f64,
}

pub fn rerun_best(dir: &Path) -> Result<Rerun> {
    let run = RunDir::new(dir);
    if !RunDir::is_run(dir) {
        bail!("{}: not a run directory (no config.toml)", dir.display());
    }
    let exp = Experiment::load(&run.config())?;
    let grammar = GrammarArg {
        grammar: Some(run.grammar()),
    };
    let (g, tree) = load_tree(&run.best_tree(), &grammar)?;
    let eval = SimEvaluator::new(g, &exp, dir)?;
    let episodes = eval.episodes(&tree.tree, false);
    let summaries: Vec<_> = episodes
        .iter()
        .zip(eval.maps())
        .map(|(e, m)| eval.summarize(e, m))
        .collect();
    let generation = tree.meta.generation.unwrap_or(0);
    let rescored = if eval.varies_by_generation() {
        // Scored on that generation's draw of training maps, not on the display maps.
        exp.fitness
            .score(&eval.evaluate(&tree.tree, generation), generation)
    } else {
        exp.fitness.score(&summaries, generation)
    };
    Ok(Rerun {
        maps: eval.maps().to_vec(),
        exp,
        tree,
        episodes,
        rescored,
    })
}

pub fn report(a: ReportArgs) -> Result<ExitCode> {
    outln!(
        "{:<28} {:>3} {:>12} {:>12} {:>5} {:>5}  per map: reached / time / collisions",
        "run",
        "eq",
        "best",
        "re-simulated",
        "found",
        "gens"
    )?;
    for dir in &a.runs {
        let r = rerun_best(dir)?;
        let stats = std::fs::read_to_string(RunDir::new(dir).stats_csv()).unwrap_or_default();
        let gens = stats.lines().count().saturating_sub(2);
        let per: Vec<String> = r
            .maps
            .iter()
            .zip(&r.episodes)
            .map(|(m, e)| {
                format!(
                    "{}: {} / {} / {}",
                    m.name,
                    if e.reached { "yes" } else { "no" },
                    e.time_to_goal.map_or("-".into(), |t| format!("{t:.1}s")),
                    e.collisions
                )
            })
            .collect();
        let best = r.tree.meta.fitness.unwrap_or(f64::NAN);
        outln!(
            "{:<28} {:>3} {:>12.5} {:>12.5} {:>5} {:>5}  {}",
            dir.file_name()
                .map_or("?".into(), |n| n.to_string_lossy().into_owned()),
            r.exp.fitness.name(),
            best,
            r.rescored,
            r.tree.meta.generation.map_or("-".into(), |g| g.to_string()),
            gens,
            per.join("; ")
        )?;
        if let Ok(text) = std::fs::read_to_string(RunDir::new(dir).bench_txt()) {
            out!("{text}")?;
        }
        if let Some(rows) = read_quality(dir)? {
            let line: Vec<String> = quality::pooled(&rows)
                .iter()
                .map(|p| {
                    let (g, e, r) = (p.generation, p.episodes, p.rate);
                    format!("gen {g} ({e} episodes): {:.0}%", 100.0 * r)
                })
                .collect();
            outln!("search quality (validation success): {}", line.join(", "))?;
        }
        if best.to_bits() != r.rescored.to_bits() && !(best.is_nan() && r.rescored.is_nan()) {
            gpc::note!(
                "warning: {}: re-simulating the best tree scores {} instead of {best} (was the \
                 run's grammar, maps or config edited?)",
                dir.display(),
                r.rescored
            );
        }
    }
    if let Some(path) = &a.quality_plot {
        write_quality_plot(&a.runs, path)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A run's quality.csv, `None` when it has none.
fn read_quality(dir: &Path) -> Result<Option<Vec<quality::QualityRow>>> {
    quality::read(&RunDir::new(dir).quality_csv()).map_err(anyhow::Error::msg)
}

/// Groups the runs into methods (experiments equal but for the seed) and draws their curves.
fn write_quality_plot(runs: &[PathBuf], path: &Path) -> Result<()> {
    /// Runs of one experiment but for the seed.
    struct Method {
        experiment: Experiment,
        label: String,
        runs: Vec<Vec<quality::Pooled>>,
    }
    let mut methods: Vec<Method> = Vec::new();
    for dir in runs {
        let Some(rows) = read_quality(dir)? else {
            bail!(
                "{}: no quality.csv (run it with quality_every and validation suites)",
                dir.display()
            );
        };
        let mut exp = Experiment::load(&RunDir::new(dir).config())?;
        exp.seed = 0;
        exp.origin = None;
        let name = dir
            .file_name()
            .map_or("run".into(), |n| n.to_string_lossy().into_owned());
        let label = strip_seed(&name).to_string();
        let points = quality::pooled(&rows);
        match methods.iter_mut().find(|m| m.experiment == exp) {
            Some(m) => m.runs.push(points),
            None => methods.push(Method {
                experiment: exp,
                label,
                runs: vec![points],
            }),
        }
    }
    let curves: Vec<_> = methods
        .iter()
        .map(|m| quality::method_curve(&m.label, &m.runs))
        .collect();
    let svg = gpc::render::quality_svg(&curves, "search quality: validation success");
    gpc::files::write_atomic(path, svg.as_bytes())
        .map_err(|e| anyhow::Error::new(e).context(path.display().to_string()))?;
    gpc::note!("wrote {} ({} methods)", path.display(), curves.len());
    Ok(())
}

/// A run's name without a trailing seed (`lexicase-s3`, `lexicase-seed3`: `lexicase`).
fn strip_seed(name: &str) -> &str {
    let body = name.trim_end_matches(|c: char| c.is_ascii_digit());
    if body.len() == name.len() {
        return name;
    }
    body.strip_suffix("-seed")
        .or_else(|| body.strip_suffix("-s"))
        .or_else(|| body.strip_suffix("_s"))
        .unwrap_or(name)
}
