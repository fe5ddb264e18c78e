//! The records of a run page's and a bench page's own sections (`run`, `bench`; the format
//! is described in `docs/viewer.md`), built by `run.rs` and `bench.rs`. As in `data.rs`,
//! fields are declared in the sorted order of their JSON keys.

use crate::evolve::quality::QualityRow;
use crate::evolve::HistoryEntry;
use serde::Serialize;

/// A run page's section (`run`): the run's fitness curve, the best of each generation and
/// the search-quality curve.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// The fitness function's name (`f1`..`f6`, `success`).
    pub fitness: &'static str,
    pub history: Vec<HistoryRecord>,
    /// Whether larger scores are better.
    pub maximise: bool,
    /// The run directory's name.
    pub name: String,
    /// The search-quality curve (`quality.csv`), empty for a run without one.
    pub quality: Vec<QualityRecord>,
    pub stats: StatsRecord,
}

/// One sampled generation's best on one validation suite (a row of `quality.csv`).
#[derive(Clone, Debug, Serialize)]
pub struct QualityRecord {
    /// Training episodes spent through this generation.
    pub episodes: u64,
    /// Trees simulated through this generation.
    pub evaluations: u64,
    pub generation: u64,
    pub maps: usize,
    pub successes: usize,
    pub suite: String,
}

impl QualityRecord {
    pub fn of(r: QualityRow) -> QualityRecord {
        QualityRecord {
            episodes: r.episodes,
            evaluations: r.evaluations,
            generation: r.generation,
            maps: r.maps,
            successes: r.successes,
            suite: r.suite,
        }
    }
}

/// The fitness columns of `stats.csv`, one entry per generation each.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StatsRecord {
    pub best: Vec<Option<f64>>,
    pub best_so_far: Vec<Option<f64>>,
    pub generation: Vec<Option<f64>>,
    pub mean: Vec<Option<f64>>,
}

/// One generation's best (a line of `history.jsonl`).
#[derive(Clone, Debug, Serialize)]
pub struct HistoryRecord {
    /// The score (NaN and infinities as the strings `"NaN"`, `"inf"`, `"-inf"`).
    #[serde(serialize_with = "crate::evolve::history::json_f64::serialize")]
    pub fitness: f64,
    pub generation: u64,
    /// Expression nodes.
    pub size: usize,
    /// The expression in one line, as a tree file's body.
    pub tree: String,
}

impl HistoryRecord {
    pub fn of(e: HistoryEntry) -> HistoryRecord {
        HistoryRecord {
            fitness: e.fitness,
            generation: e.generation,
            size: e.size,
            tree: e.tree,
        }
    }
}

/// A bench page's section (`bench`).
#[derive(Clone, Debug, Serialize)]
pub struct BenchRecord {
    pub suites: Vec<SuiteRecord>,
}

/// One suite: its settings and, per contender, the thumbnails.
#[derive(Clone, Debug, Serialize)]
pub struct SuiteRecord {
    pub contenders: Vec<ContenderRecord>,
    /// How many maps the suite has.
    pub maps: usize,
    pub name: String,
    /// What the thumbnails show and which are embedded in full.
    pub note: String,
    /// The suite's time limit per episode (s).
    pub time_limit: f64,
}

/// One contender on one suite.
#[derive(Clone, Debug, Serialize)]
pub struct ContenderRecord {
    /// One thumbnail per map, failures first.
    pub items: Vec<ThumbRecord>,
    pub name: String,
    /// The success, collision and timeout rates (and the BARN score) in words.
    pub summary: String,
}

/// One thumbnail: the episode's outcome and thinned trajectory, and the embedded episode if
/// any.
#[derive(Clone, Debug, Serialize)]
pub struct ThumbRecord {
    /// Index into the page's episodes (`null`: the trajectory only).
    pub episode: Option<usize>,
    /// `"collision"`, `"timeout"` or `"success"`.
    pub kind: &'static str,
    /// The caption.
    pub label: String,
    /// Index into the page's maps.
    pub map: usize,
    pub outcome: ThumbOutcome,
    /// At most 120 points, flat `[x0, y0, x1, y1, ...]` (3 decimals).
    pub path: Vec<Option<f64>>,
    /// Time taken (s): to the goal if reached, else the episode's length.
    pub time: f64,
}

/// A thumbnail's outcome, as much of an episode's outcome as the bench keeps.
#[derive(Clone, Debug, Serialize)]
pub struct ThumbOutcome {
    /// Always empty: the bench keeps no collision points.
    pub collision_points: Vec<[f64; 2]>,
    /// 1 if the robot collided, else 0.
    pub collisions: u32,
    /// Distance to the goal at the end (m, 4 decimals).
    pub final_distance: Option<f64>,
    pub reached: bool,
    /// Seconds to the goal (`null` if not reached).
    pub time_to_goal: Option<f64>,
}
