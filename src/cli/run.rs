//! `gpc evolve`, `gpc sim` and `gpc report`: running controllers and evolutions.

use super::lang::{load_tree, GrammarArg};
use anyhow::{bail, Context, Result};
use gpc::engine::Engine;
use gpc::evolve::{self, episode_title, Experiment, Run, SimEvaluator};
use gpc::fitness::FitnessFn;
use gpc::grammar::{Language, Selection};
use gpc::sim::render::{self, Panel};
use gpc::sim::{Episode, Map};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

static STOP: AtomicBool = AtomicBool::new(false);

#[derive(clap::Args, Debug)]
pub struct EvolveArgs {
    /// The grammar file (overrides the experiment's `grammar`).
    pub grammar: Option<PathBuf>,
    /// An experiment file (TOML); flags override its values.
    #[arg(long, short = 'c')]
    pub config: Option<PathBuf>,
    /// Continue the run in this directory from its last checkpoint.
    #[arg(long, conflicts_with_all = ["config", "grammar"])]
    pub resume: Option<PathBuf>,
    /// The run directory (default runs/NAME-TIMESTAMP).
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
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
    pub fitness: Option<String>,
    /// Seconds per episode.
    #[arg(long)]
    pub t_sim: Option<f64>,
    /// P_mut: probability that an offspring is mutated.
    #[arg(long)]
    pub p_mut: Option<f64>,
    /// P_cross: probability that two parents are crossed rather than copied.
    #[arg(long)]
    pub p_cross: Option<f64>,
    /// Production subsets, e.g. 1,2.
    #[arg(long, value_delimiter = ',')]
    pub subsets: Vec<u32>,
    /// Evolve only the holes of this template of the grammar.
    #[arg(long)]
    pub template: Option<String>,
    /// A .tree file to use for the template's include(...).
    #[arg(long)]
    pub include: Option<PathBuf>,
    /// interp, jit, or auto (the JIT only for programs that run long enough to repay it).
    #[arg(long)]
    pub engine: Option<String>,
}

/// Builds the experiment: embedded default < config file < flags.
fn experiment(a: &EvolveArgs) -> Result<(Experiment, PathBuf)> {
    let (mut exp, base) = match &a.config {
        Some(p) => (
            Experiment::load(p)?,
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        None => (Experiment::default(), PathBuf::new()),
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
    if exp.grammar.is_none() {
        bail!("no grammar: give one (`gpc evolve grammars/nav.cfg`) or set `grammar` in the experiment");
    }
    if let Some(s) = a.seed {
        exp.seed = s;
    }
    if let Some(s) = a.population {
        exp.population = s;
    }
    if let Some(n) = a.generations {
        exp.generations = n;
    }
    if !a.maps.is_empty() {
        exp.maps = a.maps.iter().map(cwd_rel).collect();
    }
    if let Some(f) = &a.fitness {
        exp.fitness =
            FitnessFn::from_name(f).with_context(|| format!("unknown fitness `{f}` (f1..f6)"))?;
    }
    if let Some(t) = a.t_sim {
        exp.t_sim = t;
    }
    if let Some(p) = a.p_mut {
        exp.p_mut = p;
    }
    if let Some(p) = a.p_cross {
        exp.p_cross = p;
    }
    if !a.subsets.is_empty() {
        exp.subsets = a.subsets.clone();
    }
    if let Some(t) = &a.template {
        exp.template = Some(t.clone());
    }
    if let Some(i) = &a.include {
        exp.include = Some(cwd_rel(i));
    }
    if let Some(e) = &a.engine {
        exp.engine = Engine::from_name(e)
            .with_context(|| format!("unknown engine `{e}` (interp, jit or auto)"))?;
    }
    exp.validate()
        .map_err(|(k, m)| anyhow::anyhow!("`{k}`: {m}"))?;
    Ok((exp, base))
}

/// `YYYYMMDD-HHMMSS` in UTC.
fn timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's civil-from-days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

pub fn evolve(a: EvolveArgs) -> Result<()> {
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global()
            .context("cannot set the thread count")?;
    }
    let mut run = match &a.resume {
        Some(dir) => Run::resume(dir, a.generations)?,
        None => {
            let (exp, base) = experiment(&a)?;
            let dir = a.out.clone().unwrap_or_else(|| {
                PathBuf::from("runs").join(format!("{}-{}", exp.name, timestamp()))
            });
            Run::start(exp, &base, dir)?
        }
    };
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    let total = run.exp.generations;
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:30}] gen {pos}/{len}  {msg}  {elapsed_precise} ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b.set_prefix(run.exp.name.clone());
        b.set_position(run.ga.generation.min(total));
        b
    };
    let started = std::time::Instant::now();
    let evals0 = run.ga.evaluations;
    while !run.done() {
        if STOP.load(Ordering::SeqCst) {
            bar.abandon();
            eprintln!(
                "stopped after generation {}; continue with: gpc evolve --resume {}",
                run.ga.generation,
                run.dir.display()
            );
            return Ok(());
        }
        let s = run.step()?.clone();
        let rate = (run.ga.evaluations - evals0) as f64 / started.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!(
            "best {:.4}  mean {:.4}  {:.0} evals/s",
            s.best_so_far, s.mean, rate
        ));
        bar.set_position(s.generation);
    }
    bar.finish();
    let eps = run.pictures()?;
    if !a.quiet {
        println!(
            "best fitness {} (generation {}) in {}",
            run.ga.best.fitness,
            run.best_generation(),
            run.dir.join("best.tree").display()
        );
        for (m, e) in run.eval.maps.iter().zip(&eps) {
            println!("  {}", episode_title(m, e));
        }
        println!(
            "pictures: {}, {}; statistics: {}",
            run.dir.join("best.svg").display(),
            run.dir.join("fitness.svg").display(),
            run.dir.join("stats.csv").display()
        );
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// The tree file.
    pub file: PathBuf,
    #[command(flatten)]
    pub grammar: GrammarArg,
    /// Map files, one episode each.
    #[arg(long = "map", required = true, num_args = 1..)]
    pub maps: Vec<PathBuf>,
    /// Episode length in seconds.
    #[arg(long, default_value_t = 30.0)]
    pub time: f64,
    /// Print results as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write a per-step CSV (time, pose, wheels, laser minimum, goal distance); with several
    /// maps, one file per map with the map's index before the extension.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// interp, jit, or auto (the JIT only for programs that run long enough to repay it).
    #[arg(long, default_value = "jit")]
    pub engine: String,
}

/// Runs a tree file on maps; returns the maps and episodes (traces included when asked).
pub fn run_tree(
    file: &Path,
    grammar: &GrammarArg,
    maps: &[PathBuf],
    time: f64,
    engine: &str,
    trace: bool,
) -> Result<(Vec<Map>, Vec<Episode>)> {
    if !(time > 0.0 && time.is_finite()) {
        bail!("--time must be a positive number of seconds");
    }
    let engine = Engine::from_name(engine)
        .with_context(|| format!("unknown engine `{engine}` (interp, jit or auto)"))?;
    let (g, tf) = load_tree(file, grammar)?;
    let maps: Vec<Map> = maps
        .iter()
        .map(|p| evolve::load_map(p))
        .collect::<Result<_, _>>()?;
    let lang = Arc::new(Language::new(g, &Selection::default())?);
    let eval = SimEvaluator::new(
        lang,
        maps.clone(),
        time,
        0.1,
        engine,
        evolve::Proximity::Laser,
    );
    let eps = eval.episodes(&tf.tree, trace);
    Ok((maps, eps))
}

pub fn sim(a: SimArgs) -> Result<()> {
    let (maps, eps) = run_tree(
        &a.file,
        &a.grammar,
        &a.maps,
        a.time,
        &a.engine,
        a.trace.is_some(),
    )?;
    if let Some(t) = &a.trace {
        for (i, e) in eps.iter().enumerate() {
            let path = if eps.len() == 1 {
                t.clone()
            } else {
                let stem = t
                    .file_stem()
                    .map_or("trace".into(), |s| s.to_string_lossy().into_owned());
                t.with_file_name(format!("{stem}-{i}.csv"))
            };
            gpc::sim::write_trace_csv(&path, e.trace.as_deref().unwrap_or(&[]))?;
        }
    }
    if a.json {
        let rows: Vec<serde_json::Value> = maps
            .iter()
            .zip(&eps)
            .map(|(m, e)| {
                let mut e = e.clone();
                e.trace = None;
                serde_json::json!({ "map": m.name, "episode": e })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!(
            "{:<16} {:>7} {:>7} {:>8} {:>7} {:>5} {:>6} {:>5} {:>5} {:>5} {:>7} {:>8}",
            "map",
            "reached",
            "time",
            "distance",
            "D_max",
            "coll",
            "contact",
            "<0.2",
            "<0.3",
            "<0.45",
            "path",
            "clearance"
        );
        for (m, e) in maps.iter().zip(&eps) {
            println!(
                "{:<16} {:>7} {:>7} {:>8.3} {:>7.3} {:>5} {:>6} {:>5} {:>5} {:>5} {:>7.2} {:>8.3}",
                m.name,
                if e.reached { "yes" } else { "no" },
                e.time_to_goal.map_or("-".into(), |t| format!("{t:.1}")),
                e.final_distance,
                e.d_max,
                e.collisions,
                e.contact_steps,
                e.laser_under_020,
                e.laser_under_030,
                e.laser_under_045,
                e.path_length,
                e.min_clearance
            );
        }
    }
    Ok(())
}

/// `gpc show --map`: trajectory pictures of a tree.
pub fn pictures(
    file: &Path,
    grammar: &GrammarArg,
    maps: &[PathBuf],
    time: f64,
    svg: Option<&Path>,
    png: Option<&Path>,
) -> Result<()> {
    let (maps, eps) = run_tree(file, grammar, maps, time, "jit", true)?;
    let titles: Vec<String> = maps
        .iter()
        .zip(&eps)
        .map(|(m, e)| episode_title(m, e))
        .collect();
    let panels: Vec<Panel> = maps
        .iter()
        .zip(&eps)
        .zip(&titles)
        .map(|((m, e), t)| Panel {
            map: m,
            trace: e.trace.as_deref(),
            title: t,
        })
        .collect();
    if let Some(p) = svg {
        render::write_svg(p, &panels)?;
    }
    if let Some(p) = png {
        render::write_png(p, &panels)?;
    }
    for t in &titles {
        println!("{t}");
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Run directories; several are compared side by side.
    #[arg(required = true, num_args = 1..)]
    pub runs: Vec<PathBuf>,
}

pub fn report(a: ReportArgs) -> Result<()> {
    println!(
        "{:<28} {:>3} {:>12} {:>5} {:>5}  per map: reached / time / collisions",
        "run", "eq", "best", "found", "gens"
    );
    for dir in &a.runs {
        let exp = Experiment::load(&dir.join("config.toml"))?;
        let grammar = GrammarArg {
            grammar: Some(dir.join("grammar.cfg")),
        };
        let maps: Vec<PathBuf> = exp.maps.iter().map(|m| dir.join(m)).collect();
        let best = dir.join("best.tree");
        let (g, tf) = load_tree(&best, &grammar)?;
        let _ = g;
        let stats = std::fs::read_to_string(dir.join("stats.csv")).unwrap_or_default();
        let gens = stats.lines().count().saturating_sub(2);
        let (maps, eps) = run_tree(&best, &grammar, &maps, exp.t_sim, "jit", false)?;
        let per: Vec<String> = maps
            .iter()
            .zip(&eps)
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
        println!(
            "{:<28} {:>3} {:>12.5} {:>5} {:>5}  {}",
            dir.file_name()
                .map_or("?".into(), |n| n.to_string_lossy().into_owned()),
            exp.fitness.name(),
            tf.meta.fitness.unwrap_or(f64::NAN),
            tf.meta.generation.map_or("-".into(), |g| g.to_string()),
            gens,
            per.join("; ")
        );
    }
    Ok(())
}
