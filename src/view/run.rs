//! Pages of one controller: a tree's episodes on an evaluator's maps (`gpc view TREE --map`),
//! and a run directory's best with the run's own maps and settings, its fitness curve
//! (`stats.csv`), the best of each generation (`history.jsonl`) and the search-quality curve
//! (`quality.csv`) (`gpc view RUN_DIR`).

use super::budget;
use super::data::{num, ControllerRecord, EpisodeData, EpisodeRecord, Laser, MapRecord};
use super::page::{Kind, Page};
use super::record::{finish, ControllerView, Recorder, Recording};
use super::sections::{HistoryRecord, QualityRecord, RunRecord, StatsRecord};
use super::ViewError;
use crate::evolve::{episode_title, quality, Experiment, History, RunDir, SimEvaluator};
use crate::expr::Expr;
use crate::files::tree_file;
use crate::sim::{Episode, Map, TraceRow};
use crate::tree::Tree;
use std::path::{Path, PathBuf};

/// A tree's episodes as the viewer replays them.
pub struct Recorded {
    pub view: ControllerView,
    pub maps: Vec<Map>,
    pub episodes: Vec<Episode>,
    pub recordings: Vec<Recording>,
    /// Control period (s).
    pub dt: f64,
    /// Whether the experiment's own engine drove the same trajectories (it must: the engines
    /// agree bit for bit); checked by running it too.
    pub engine_agrees: bool,
}

/// Runs `tree` on the evaluator's maps with the recording interpreter, and once more with the
/// evaluator's engine to check that the trajectories are the same. The page's bounds are
/// checked first (`budget`); `hint` says how to shorten the episodes past them.
pub fn record_tree(
    eval: &SimEvaluator,
    name: &str,
    tree: &Tree,
    hint: &str,
) -> Result<Recorded, ViewError> {
    let e = Expr::from_tree(eval.grammar(), tree);
    let view = ControllerView::of_expr(name, &e);
    let stride = budget::plan_episodes(
        eval.maps().len(),
        eval.episode(),
        view.conditionals.len(),
        hint,
    )?;
    let mut rec = Recorder::interpreting(&e).thinning_scans(stride);
    let episodes = eval.replay(&mut rec);
    let mut recordings = rec.into_recordings();
    for ((m, ep), r) in eval.maps().iter().zip(&episodes).zip(&mut recordings) {
        finish(m, ep, r);
    }
    let engine = eval.episodes(tree, true);
    let engine_agrees = engine
        .iter()
        .zip(&episodes)
        .all(|(a, b)| same_path(a.trace.as_deref(), b.trace.as_deref()));
    Ok(Recorded {
        view,
        maps: eval.maps().to_vec(),
        episodes,
        recordings,
        dt: eval.episode().dt,
        engine_agrees,
    })
}

/// Whether two traces drive the same poses and wheel commands, bit for bit.
pub fn same_path(a: Option<&[TraceRow]>, b: Option<&[TraceRow]>) -> bool {
    let key = |r: &TraceRow| [r.x, r.y, r.theta, r.wheel_l, r.wheel_r].map(f64::to_bits);
    match (a, b) {
        (Some(a), Some(b)) => a.len() == b.len() && a.iter().zip(b).all(|(p, q)| key(p) == key(q)),
        _ => false,
    }
}

/// A page of the recorded episodes (one tab per map).
pub fn episodes_page(title: &str, r: &Recorded) -> Page {
    let mut page = Page::new(Kind::Episodes, title);
    add_recorded(&mut page, r);
    page
}

fn add_recorded(page: &mut Page, r: &Recorded) {
    let c = page.controllers.len();
    page.controllers.push(ControllerRecord::of(&r.view));
    for ((m, ep), rec) in r.maps.iter().zip(&r.episodes).zip(&r.recordings) {
        page.maps.push(MapRecord::of(m));
        page.episodes.push(EpisodeRecord::of(&EpisodeData {
            title: m.name.clone(),
            map: page.maps.len() - 1,
            controller: c,
            dt: r.dt,
            episode: ep,
            recording: Some(rec),
            laser: Laser::Embedded,
            conditionals: r.view.conditionals.len(),
        }));
    }
    let titles: Vec<String> = r
        .maps
        .iter()
        .zip(&r.episodes)
        .map(|(m, e)| episode_title(m, e))
        .collect();
    page.notes.push(titles.join("; "));
    page.notes.push(if r.engine_agrees {
        format!(
            "Replayed with the reference interpreter (to record branches), {:.1} s control \
             period; the experiment's engine drives the same trajectories bit for bit.",
            r.dt
        )
    } else {
        "WARNING: the experiment's engine drove other trajectories than the interpreter \
         shown here: the engines disagree, which is a bug."
            .to_string()
    });
}

/// The page of the run in `dir`: its best tree on the run's maps with the run's settings (on
/// `maps` instead, relative to the working directory, when given, and episodes of `time`
/// seconds when given), the fitness curve, the history and the search-quality curve.
pub fn run_page(dir: &Path, maps: &[PathBuf], time: Option<f64>) -> Result<Page, ViewError> {
    let run = RunDir::new(dir);
    if !RunDir::is_run(dir) {
        return Err(ViewError::Run {
            path: dir.display().to_string(),
            message: "not a run directory (no config.toml)".into(),
        });
    }
    let mut exp = Experiment::load(&run.config()).map_err(crate::evolve::EvolveError::from)?;
    let base = if maps.is_empty() {
        dir.to_path_buf()
    } else {
        exp.origin = None;
        exp.maps = maps.to_vec();
        PathBuf::new()
    };
    if let Some(t) = time {
        exp.t_sim = t;
    }
    let (g, tf) = tree_file::load_with_grammar(&run.best_tree(), Some(&run.grammar()))?;
    let eval = SimEvaluator::new(g, &exp, &base)?;
    let hint = if time.is_some() {
        "give a shorter --time"
    } else {
        "view the run with --time T for shorter episodes"
    };
    let rec = record_tree(
        &eval,
        &run.best_tree().display().to_string(),
        &tf.tree,
        hint,
    )?;
    let name = dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let mut page = Page::new(Kind::Run, format!("gpc run {name}: best controller"));
    add_recorded(&mut page, &rec);
    let found = tf
        .meta
        .generation
        .map_or(String::new(), |g| format!(", found in generation {g}"));
    let fitness = tf.meta.fitness.map_or("-".into(), crate::syntax::fmt_num);
    page.notes.insert(
        0,
        format!("best fitness {fitness}{found}; {}", run.root().display()),
    );
    let history = read_history(&run.history())?;
    page.run = Some(RunRecord {
        fitness: exp.fitness.name(),
        history,
        maximise: exp.fitness.maximise(),
        name,
        quality: read_quality(&run.quality_csv())?,
        stats: read_stats(&run.stats_csv())?,
    });
    Ok(page)
}

/// The fitness columns of `stats.csv`: generation, best, mean, best_so_far.
fn read_stats(path: &Path) -> Result<StatsRecord, ViewError> {
    let text = std::fs::read_to_string(path).map_err(|source| ViewError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let want = ["generation", "best", "mean", "best_so_far"];
    let mut cols = Vec::new();
    for w in want {
        let at = header
            .iter()
            .position(|h| *h == w)
            .ok_or_else(|| ViewError::File {
                path: path.display().to_string(),
                line: 1,
                col: 1,
                message: format!("no `{w}` column"),
            })?;
        cols.push(at);
    }
    let mut out: [Vec<Option<f64>>; 4] = Default::default();
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        for (k, &c) in cols.iter().enumerate() {
            let cell = cells.get(c).copied().unwrap_or("");
            let x: f64 = cell.trim().parse().map_err(|_| ViewError::File {
                path: path.display().to_string(),
                line: i + 2,
                col: cells[..c.min(cells.len())]
                    .iter()
                    .map(|s| s.len() + 1)
                    .sum::<usize>()
                    + 1,
                message: format!("`{cell}` is not a number ({})", want[k]),
            })?;
            out[k].push(num(x, 12));
        }
    }
    let [generation, best, mean, best_so_far] = out;
    Ok(StatsRecord {
        best,
        best_so_far,
        generation,
        mean,
    })
}

/// The run's history, empty for a run written before `history.jsonl` existed.
fn read_history(path: &Path) -> Result<Vec<HistoryRecord>, ViewError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => {
            return Err(ViewError::Io {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    let entries = History::parse(&text, path).map_err(ViewError::Located)?;
    Ok(entries.into_iter().map(HistoryRecord::of).collect())
}

/// The run's search-quality curve, empty for a run without `quality.csv`.
fn read_quality(path: &Path) -> Result<Vec<QualityRecord>, ViewError> {
    let rows = quality::read(path).map_err(ViewError::Quality)?;
    Ok(rows
        .unwrap_or_default()
        .into_iter()
        .map(QualityRecord::of)
        .collect())
}
