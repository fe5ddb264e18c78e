//! The run directory and the files in it. A run directory is self-contained (its own copies
//! of the grammar, the included tree and the maps), so it can be shown, reported and resumed
//! from anywhere.

use std::path::{Path, PathBuf};

/// A run directory: where each of its files lives.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunDir {
    root: PathBuf,
}

/// The file whose presence marks a folder as a gpc run.
const MARKER: &str = "config.toml";

impl RunDir {
    pub fn new(root: impl Into<PathBuf>) -> RunDir {
        RunDir { root: root.into() }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Whether `dir` holds a run (its effective experiment).
    pub fn is_run(dir: &Path) -> bool {
        dir.join(MARKER).is_file()
    }

    /// Whether `dir` holds only what a run writes before its `config.toml` (the copies of
    /// the grammar, included tree and maps, and gpc's temporaries): a run killed in its first
    /// moments, which `--out` may take again and `--resume` cannot continue.
    pub fn is_unstarted(dir: &Path) -> bool {
        // Whether every entry of `d` (none: vacuously) is one `allowed` takes.
        fn only(d: &Path, allowed: &dyn Fn(&str, bool) -> bool) -> bool {
            std::fs::read_dir(d).is_ok_and(|entries| {
                entries.into_iter().all(|e| {
                    e.is_ok_and(|e| {
                        let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
                        allowed(&e.file_name().to_string_lossy(), is_dir)
                    })
                })
            })
        }
        let temporary = |n: &str| n.starts_with('.') && n.contains(".tmp");
        let maps = dir.join("maps");
        let occupied = std::fs::read_dir(dir).is_ok_and(|mut e| e.next().is_some());
        occupied
            && !Self::is_run(dir)
            && only(dir, &|n, is_dir| match (n, is_dir) {
                ("grammar.cfg" | "include.tree", false) => true,
                ("maps", true) => only(&maps, &|m, d| !d && (m.ends_with(".toml") || temporary(m))),
                (n, false) => temporary(n),
                _ => false,
            })
    }

    /// The effective experiment (paths relative to the run directory).
    pub fn config(&self) -> PathBuf {
        self.root.join(MARKER)
    }
    pub fn grammar(&self) -> PathBuf {
        self.root.join("grammar.cfg")
    }
    /// The template's included tree, when the grammar has one.
    pub fn include(&self) -> PathBuf {
        self.root.join("include.tree")
    }
    pub fn maps(&self) -> PathBuf {
        self.root.join("maps")
    }
    pub fn best_tree(&self) -> PathBuf {
        self.root.join("best.tree")
    }
    pub fn stats_csv(&self) -> PathBuf {
        self.root.join("stats.csv")
    }
    /// The best controller of each generation, one JSON line each (`evolve::history`).
    pub fn history(&self) -> PathBuf {
        self.root.join("history.jsonl")
    }
    /// Novelty selection's archive of behaviours (`gp::novelty::archive_csv`).
    pub fn archive_csv(&self) -> PathBuf {
        self.root.join("archive.csv")
    }
    /// The search-quality curve (`evolve::quality`).
    pub fn quality_csv(&self) -> PathBuf {
        self.root.join("quality.csv")
    }
    pub fn checkpoint(&self) -> PathBuf {
        self.root.join("checkpoint.json")
    }
    pub fn fitness_svg(&self) -> PathBuf {
        self.root.join("fitness.svg")
    }
    pub fn fitness_png(&self) -> PathBuf {
        self.root.join("fitness.png")
    }
    /// Trajectories of the best controller on the training maps.
    pub fn best_svg(&self) -> PathBuf {
        self.root.join("best.svg")
    }
    pub fn best_png(&self) -> PathBuf {
        self.root.join("best.png")
    }
    /// The final controller's bench tables on the validation and test suites.
    pub fn bench_txt(&self) -> PathBuf {
        self.root.join("bench.txt")
    }
    /// The same results with every episode, as `gpc bench --json` writes them.
    pub fn bench_json(&self) -> PathBuf {
        self.root.join("bench.json")
    }
}
