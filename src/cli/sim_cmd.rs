//! `gpc sim` and `gpc show --map`: a tree's episodes on maps, as a table, JSON, per-step
//! traces or pictures. Every episode is simulated by an evaluator built from an experiment, so
//! a run's trees are re-simulated with the run's own robot, control period and engine.

use super::common::{load_tree, outln, GrammarArg};
use anyhow::{bail, Result};
use gpc::engine::Engine;
use gpc::evolve::experiment::NoiseSpec;
use gpc::evolve::{episode_title, Experiment, RunDir, SimEvaluator};
use gpc::grammar::Grammar;
use gpc::render::{self, Panel};
use gpc::sim::{Episode, Map};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// The tree file.
    pub file: PathBuf,
    #[command(flatten)]
    pub grammar: GrammarArg,
    /// Map files, one episode each.
    #[arg(long = "map", required = true, num_args = 1..)]
    pub maps: Vec<PathBuf>,
    /// Episode length in seconds (default: the run's t_sim for a tree in a run directory,
    /// else 30).
    #[arg(long)]
    pub time: Option<f64>,
    /// Print results as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write a per-step CSV (time, pose, wheels, laser minimum, goal distance, contact), full
    /// precision, with `#` lines explaining each column; with several maps, one file per map
    /// with the map's index before the extension.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// interp, jit, or auto (default: the run's engine, else jit).
    #[arg(long)]
    pub engine: Option<Engine>,
    /// Simulate under noise (default: the run's, else none): a preset (none, mild, real) or a
    /// TOML file of a noise model (docs/semantics.md, "Noise"). The scan the controller reads
    /// and the wheels in the trace are the noisy ones (the commanded ones beside them, as cmd_l and
    /// cmd_r); the laser minimum is the exact one.
    #[arg(long, value_name = "PRESET|FILE")]
    pub noise: Option<String>,
    /// The seed of the noise (default: the run's seed, else 1); each map draws its own.
    #[arg(long, value_name = "SEED")]
    pub noise_seed: Option<u64>,
}

/// `exp` under the noise of `--noise` and `--noise-seed`, when given.
pub(super) fn with_noise(
    mut exp: Experiment,
    noise: Option<&str>,
    seed: Option<u64>,
) -> Result<Experiment> {
    if let Some(n) = noise {
        exp.noise = Some(NoiseSpec::Model(super::common::noise_model(n)?));
    }
    exp.seed = seed.unwrap_or(exp.seed);
    Ok(exp)
}

/// The experiment a tree is simulated under: its run's, when the tree lies in a run directory
/// (same robot, control period, proximity, engine), else the default; with `maps` (relative
/// to the working directory) and, if given, `time` and `engine`.
pub(super) fn scenario(
    tree: &Path,
    maps: &[PathBuf],
    time: Option<f64>,
    engine: Option<Engine>,
) -> Result<Experiment> {
    let dir = tree.parent().unwrap_or(Path::new("."));
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let mut exp = if RunDir::is_run(dir) {
        Experiment::load(&RunDir::new(dir).config())?
    } else {
        Experiment::default()
    };
    exp.origin = None;
    exp.maps = maps.to_vec();
    exp.t_sim = time.unwrap_or(exp.t_sim);
    exp.engine = engine.unwrap_or(exp.engine);
    exp.validate().map_err(|e| {
        let flag = match e.key.as_str() {
            "t_sim" | "dt" => " (--time)",
            _ => "",
        };
        anyhow::anyhow!("{e}{flag}")
    })?;
    Ok(exp)
}

/// Runs the tree file on the maps of `exp` (relative to `base`); the maps and the episodes
/// (traced when asked).
fn run_tree(
    g: Arc<Grammar>,
    tree: &gpc::tree::Tree,
    exp: &Experiment,
    base: &Path,
    trace: bool,
) -> Result<(Vec<Map>, Vec<Episode>)> {
    let eval = SimEvaluator::new(g, exp, base)?;
    let eps = eval.episodes(tree, trace);
    Ok((eval.maps().to_vec(), eps))
}

pub fn sim(a: SimArgs) -> Result<ExitCode> {
    let (g, tf) = load_tree(&a.file, &a.grammar)?;
    let exp = scenario(&a.file, &a.maps, a.time, a.engine)?;
    let exp = with_noise(exp, a.noise.as_deref(), a.noise_seed)?;
    let n = exp.maps.len();
    if let Some(t) = a
        .trace
        .as_deref()
        .filter(|t| n > 1 && gpc::files::atomic::is_stream(t))
    {
        bail!(
            "--trace {}: a device or FIFO takes one stream, but {n} maps make {n} trace files \
             (NAME-0.csv, NAME-1.csv, … beside it); give a file name, or one map",
            t.display()
        );
    }
    let (maps, eps) = run_tree(g, &tf.tree, &exp, Path::new(""), a.trace.is_some())?;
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
        outln!("{}", serde_json::to_string_pretty(&rows)?)?;
    } else {
        outln!("{}", episode_table(&maps, &eps))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `gpc sim`'s table: one row per map.
fn episode_table(maps: &[Map], eps: &[Episode]) -> String {
    let mut s = format!(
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
    for (m, e) in maps.iter().zip(eps) {
        s.push_str(&format!(
            "\n{:<16} {:>7} {:>7} {:>8.3} {:>7.3} {:>5} {:>6} {:>5} {:>5} {:>5} {:>7.2} {:>8.3}",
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
        ));
    }
    s
}

/// `gpc show --map`: trajectory pictures of a tree.
pub fn pictures(
    file: &Path,
    grammar: &GrammarArg,
    maps: &[PathBuf],
    time: Option<f64>,
    svg: Option<&Path>,
    png: Option<&Path>,
) -> Result<()> {
    let (g, tf) = load_tree(file, grammar)?;
    let exp = scenario(file, maps, time, None)?;
    let (maps, eps) = run_tree(g, &tf.tree, &exp, Path::new(""), true)?;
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
        outln!("{t}")?;
    }
    Ok(())
}
